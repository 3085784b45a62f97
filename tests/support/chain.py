"""The chain source -> gain -> gain of the algorithms' documented data flow: a plain pythonfmu source whose output
after the n-th step is x(t_n) = 1 + t_n**2 (exact in binary on a grid of quarter seconds) and two gains y = k*u with
direct feedthrough (tests/support/fmus/gain_fmu.py), k1 = 2 and k2 = 3."""
from __future__ import annotations

from pathlib import Path

from cosim.master.system import Component, Connection, System
from tests.support.fmi_host import Fmu
from tests.support.plain_fmus import build_plain_fmu

H, K1, K2 = 0.25, 2.0, 3.0
LINKS = [("src.x", "g1.u"), ("g1.y", "g2.u")]
VALUES = {"g1": {"k": K1}, "g2": {"k": K2}}

SOURCE = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class ChainSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 1.0
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        t = current_time + step_size
        self.x = 1.0 + t * t
        return True
"""


def x(n):
    """The source's output at t_n = n*H (n may be an array)."""
    return 1.0 + (n * H) ** 2


def chain_source(folder: Path) -> Fmu:
    return Fmu(build_plain_fmu(folder, "plain_chain_source", SOURCE))


def chain_fmus(source: Fmu, gain: Fmu) -> dict:
    return {"src": source, "g1": gain, "g2": gain}


def chain_system(source: Fmu, gain: Fmu) -> System:
    """The components declared downstream first: no order may come from the declaration."""
    fmus = chain_fmus(source, gain)
    return System(components=tuple(Component(n, fmus[n].path, VALUES.get(n, {})) for n in ("g2", "g1", "src")),
                  connections=tuple(Connection(a, b) for a, b in LINKS), record=("g1.y", "g2.y", "g1.u", "g2.u"))
