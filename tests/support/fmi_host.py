"""A minimal FMI 2.0 co-simulation host over fmpy's low-level API, for tests: instances with captured logs."""
from __future__ import annotations

import atexit
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from cosim.platform.fmpy_logging import logging_callbacks

__all__ = ["FMICallException", "Fmu", "Instance", "refused_at_initialization"]

_unzipped: dict[Path, str] = {}


@atexit.register
def _remove_unzipped() -> None:
    """The folders fmpy's extract made (in the system's temporary folder) go with the test process."""
    for folder in _unzipped.values():
        shutil.rmtree(folder, ignore_errors=True)


@dataclass
class Fmu:
    """An FMU file: its model description, unzipped once per test session."""

    path: Path

    def __post_init__(self):
        self.path = Path(self.path)
        self.md = read_model_description(str(self.path))
        if self.path not in _unzipped:
            _unzipped[self.path] = extract(str(self.path))
        self.unzipped = _unzipped[self.path]
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.type = {v.name: v.type for v in self.md.modelVariables}

    def instance(self, name: str = "instance") -> "Instance":
        return Instance(self, name)


@dataclass
class Instance:
    """One instantiated slave; `messages` collects (status, text) of every log call it made."""

    fmu: Fmu
    name: str
    messages: list = field(default_factory=list)

    def __post_init__(self):
        md = self.fmu.md
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.fmu.unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self.name)
        # fmpy's logger proxy is process-wide: share the project's router (cosim.master.fmi.fmi2_cs) instead of a second one.
        self.slave.instantiate(callbacks=logging_callbacks(self.name, self.messages), loggingOn=True)
        self.freed = False

    def set(self, **values) -> None:
        """Set variables by name (Real or Integer by the model description)."""
        for name, value in values.items():
            if self.fmu.type[name] == "Integer":
                self.slave.setInteger([self.fmu.vr[name]], [int(value)])
            else:
                self.slave.setReal([self.fmu.vr[name]], [float(value)])

    def get(self, name: str) -> float:
        if self.fmu.type[name] == "Integer":
            return self.slave.getInteger([self.fmu.vr[name]])[0]
        return self.slave.getReal([self.fmu.vr[name]])[0]

    def initialize(self, start_time: float = 0.0, **values) -> None:
        """setupExperiment, enterInitializationMode, set values, exitInitializationMode."""
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        self.set(**values)
        self.slave.exitInitializationMode()

    def step(self, t: float, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        if not self.freed:
            self.slave.freeInstance()
            self.freed = True

    def texts(self) -> str:
        return "\n".join(text for _, text in self.messages)


def refused_at_initialization(fmu: Fmu, values: dict) -> tuple[int, str]:
    """Set `values` in initialization mode; return the status exitInitializationMode failed with and the log text.

    The instance is freed afterwards (which must work after any failure)."""
    inst = fmu.instance("refused")
    try:
        inst.slave.setupExperiment(startTime=0.0)
        inst.slave.enterInitializationMode()
        inst.set(**values)
        try:
            inst.slave.exitInitializationMode()
        except FMICallException as error:
            return error.status, inst.texts()
        raise AssertionError(f"exitInitializationMode accepted {values}")
    finally:
        inst.free()
