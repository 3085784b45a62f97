"""FMI 3.0 Model Exchange-only twins of the small C test FMUs of tests/support/me_fmus.py: the same model files
(tests/support/fmus/me_models/<kind>.c) and Python descriptions, under the FMI 3.0 runtime me_runtime3.c, so each
follows the closed form its FMI 2.0 twin follows (same model identifier and component names; another
instantiationToken). `build_me_fmu3(kind, out_dir)` writes, into out_dir/fmi3/, the FMI 3.0
modelDescription.xml (Float64 variables, value references as in FMI 2.0, the independent variable `time`, one Float64
local per event indicator, `derivative=` by value reference, ModelStructure Output / ContinuousStateDerivative /
InitialUnknown / EventIndicator), compiles with gcc for x86_64-linux and zips the FMU.
"""
from __future__ import annotations

import subprocess
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from tests.support.me_fmus import MODELS, SOURCES, STANDARD_HEADERS, MeModel, Var, _causality, model_header

KINDS = tuple(MODELS)


def identifier(model: MeModel) -> str:
    return model.identifier


def token(model: MeModel) -> str:
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"phd-cosim/tests/me_models3/{model.identifier}")) + "}"


def _vr(model: MeModel, name: str) -> int:
    return model.index(name) - 1


def _float64(model: MeModel, v: Var) -> str:
    variability = "fixed" if v.kind == "p" else "discrete" if v.discrete else "continuous"
    attributes = [("name", v.name), ("valueReference", str(_vr(model, v.name))), ("causality", _causality(v)),
                  ("variability", variability)]
    if v.kind == "p":
        attributes.append(("initial", "exact"))
    elif v.kind != "i":
        attributes.append(("initial", "calculated"))
    if v.description:
        attributes.append(("description", v.description))
    if v.start is not None:
        attributes.append(("start", repr(float(v.start))))
    if v.derivative_of:
        attributes.append(("derivative", str(_vr(model, v.derivative_of))))
    if v.nominal is not None:
        attributes.append(("nominal", repr(float(v.nominal))))
    return "    <Float64 " + " ".join(f"{k}={quoteattr(x)}" for k, x in attributes) + "/>"


def _unknowns(model: MeModel, tag: str, names, deps) -> list[str]:
    rows = []
    for name in sorted(names, key=model.index):
        vrs = " ".join(str(i) for i in sorted(_vr(model, d) for d in deps[name]))
        rows.append(f'    <{tag} valueReference="{_vr(model, name)}" dependencies="{vrs}"/>')
    return rows


def model_description(model: MeModel) -> str:
    """modelDescription.xml (FMI 3.0) of the ME-only FMU of `model`."""
    vs = model.variables
    n = len(vs)
    outputs = [v.name for v in vs if _causality(v) == "output"]
    derivatives = [v.name for v in vs if v.kind == "d"]
    initial = [v.name for v in vs if v.kind in "sdo"]
    indicators = [f'    <Float64 name="z{i}" valueReference="{n + 1 + i}" causality="local" variability="continuous" '
                  f'initial="calculated" description="event indicator {i}"/>' for i in range(model.nz)]
    structure = [*_unknowns(model, "Output", outputs, model.deps),
                 *_unknowns(model, "ContinuousStateDerivative", derivatives, model.deps),
                 *_unknowns(model, "InitialUnknown", initial, model.init_deps),
                 *(f'    <EventIndicator valueReference="{n + 1 + i}"/>' for i in range(model.nz))]
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{identifier(model)}" instantiationToken="{token(model)}"
  description={quoteattr(model.description)} generationTool="phd-cosim tests (me_fmus3.py)"
  variableNamingConvention="structured">
  <ModelExchange modelIdentifier="{identifier(model)}" canGetAndSetFMUState="true" canSerializeFMUState="true"
    needsCompletedIntegratorStep="true"/>
  <DefaultExperiment startTime="0.0" stopTime="{model.stop_time!r}" tolerance="1e-06"/>
  <ModelVariables>
    <Float64 name="time" valueReference="{n}" causality="independent" variability="continuous"
      description="Simulation time [s]"/>
{chr(10).join(_float64(model, v) for v in vs)}
{chr(10).join(indicators)}
  </ModelVariables>
  <ModelStructure>
{chr(10).join(structure)}
  </ModelStructure>
</fmiModelDescription>
"""


def build_me_fmu3(kind: str, out_dir: Path) -> Path:
    """Build the FMI 3.0 ME-only FMU `kind` (one of KINDS) into out_dir/fmi3/<Identifier>.fmu (beside its FMI 2.0
    twin's folder: the same name) with gcc for linux64."""
    if kind not in MODELS:
        raise ValueError(f"FMI 3.0 me test FMU kind {kind!r} is not one of {', '.join(KINDS)}")
    model = MODELS[kind]
    name = identifier(model)
    out_dir = Path(out_dir) / "fmi3"
    work = out_dir / f"{name}.build"
    work.mkdir(parents=True, exist_ok=True)
    header = model_header(model).replace(model.guid, token(model))
    (work / "model_vars.h").write_text(header)
    (work / "modelDescription.xml").write_text(model_description(model))
    library = work / f"{name}.so"
    command = ["gcc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-fvisibility=hidden", "-I", str(work),
               "-I", str(SOURCES), "-I", str(STANDARD_HEADERS), "-o", str(library), str(SOURCES / "me_runtime3.c"),
               str(SOURCES / model.source), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"FMI 3.0 me test FMU {kind!r} did not compile: {' '.join(command)}\n{done.stderr}")
    path = Path(out_dir) / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as fmu:
        fmu.write(work / "modelDescription.xml", "modelDescription.xml")
        fmu.write(library, f"binaries/x86_64-linux/{name}.so")
        for source in ("me_model.h", "me_runtime3.c", model.source):
            fmu.write(SOURCES / source, f"sources/{source}")
        fmu.write(work / "model_vars.h", "sources/model_vars.h")
    return path
