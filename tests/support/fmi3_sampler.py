"""Sampler3.fmu: an FMI 3.0 co-simulation test FMU with a clocked partition beside unclocked variables (a constant
periodic input clock `tick` of 0.1 s, clocked input u and outputs y = u at the last tick, ticks; unclocked input w
and output z = 2 w; a step reaching the parameter t_event asks for event handling, counted in `events`;
fmi3UpdateDiscreteStates from the parameter t_stop on asks to terminate), built with the generator and runtime of tests/support/fmi3_fmus.py from
tests/support/fmus/fmi3_sampler/sampler.c (gcc, linux64)."""
from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

from tests.support.fmi3_fmus import SOURCES, STANDARD_HEADERS, Fmi3Model, Var, model_description, model_headers

HERE = Path(__file__).resolve().parent / "fmus" / "fmi3_sampler"
SAMPLER = Fmi3Model(
    "Sampler3", "sampler.c", "y = u at each tick of the 0.1 s clock `tick` (u clocked by it); z = 2 w (unclocked)", (
        Var("tick", "Clock", "input", "periodic input clock (0.1 s)", interval_variability="constant", interval=0.1,
            shift=0.0, variability="discrete"),
        Var("u", "Float64", "input", "sampled input [1]", start=0.0, clock="tick", variability="discrete"),
        Var("y", "Float64", "output", "u at the last tick [1]", clock="tick", variability="discrete"),
        Var("ticks", "Int32", "output", "ticks so far [1]", clock="tick"),
        Var("w", "Float64", "input", "unclocked input [1]", start=0.0),
        Var("z", "Float64", "output", "z = 2 w [1]"),
        Var("t_event", "Float64", "parameter", "the step reaching it asks for event handling [s]", start=1e300,
            unit="s"),
        Var("t_stop", "Float64", "parameter", "fmi3UpdateDiscreteStates from then on asks to terminate [s]",
            start=1e300, unit="s"),
        Var("events", "Int32", "output", "event handlings asked for by steps so far [1]")),
    has_event_mode=True, stop_time=1.0, step_size=0.1)


def build_sampler_fmu(out_dir: Path, variable_steps: bool = True) -> Path:
    """out_dir/Sampler3.fmu; variable_steps False: it declares canHandleVariableCommunicationStepSize="false" (the
    binary is the same)."""
    work = Path(out_dir) / "Sampler3.build"
    work.mkdir(parents=True, exist_ok=True)
    variables, start = model_headers(SAMPLER)
    (work / "model_vars.h").write_text(variables)
    (work / "model_start.h").write_text(start)
    description = model_description(SAMPLER)
    if not variable_steps:
        assert 'canHandleVariableCommunicationStepSize="true"' in description
        description = description.replace('canHandleVariableCommunicationStepSize="true"',
                                          'canHandleVariableCommunicationStepSize="false"')
    (work / "modelDescription.xml").write_text(description)
    library = work / "Sampler3.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-Wno-unused-function",
                    "-fvisibility=hidden", "-I", str(work), "-I", str(SOURCES), "-I", str(STANDARD_HEADERS),
                    "-o", str(library), str(SOURCES / "fmi3_runtime.c"), str(HERE / "sampler.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    path = Path(out_dir) / "Sampler3.fmu"
    with zipfile.ZipFile(path, "w") as fmu:
        fmu.write(work / "modelDescription.xml", "modelDescription.xml")
        fmu.write(library, "binaries/x86_64-linux/Sampler3.so")
        fmu.write(HERE / "sampler.c", "sources/sampler.c")
    return path
