"""Build the FMI 3.0 co-simulation twins of the native FMUs from the same C model code (one model.c per model).

The FMI 3.0 model description is generated from the FMI 2.0 twin's (native_build.native_model_description, itself
the Python FMU's), so the variables stay one list: same names, value references, units, ranges, start values and
model structure. The plumbing is fmu_src/native/common/fmi3_functions.c instead of fmi2_functions.c; the model's
config.h and model.c are the FMI 2.0 twin's, compiled with the same flags (native_build.CFLAGS).

Kinds:
- `plain`: FMI 3.0 co-simulation without clocks (hasEventMode = false): fmi3DoStep is the FMI 2.0 doStep.
- a description with the FMI 2.0 twin's ModelExchange interface (the plant: plants/ArmPlant/model_exchange.py adds
  it to the FMI 2.0 description) gets FMI 3.0's ModelExchange beside its CoSimulation: the same states and `der(...)`
  variables (FMI 3.0's `derivative=` names the state's value reference), ModelStructure ContinuousStateDerivative
  and its InitialUnknowns; model.c's model-exchange code is compiled (config.h: MODEL_EXCHANGE) under
  fmi3_functions.c's FMI 3.0 model-exchange functions.
- `clocked` (the controller only): a periodic input clock `sample` (intervalVariability = fixed, its interval the
  parameter `sample_period` [s], its shift the parameter `sample_shift` [s]); the measurements and desired values
  are inputs clocked by it, `tau` an output clocked by it and the velocity low-pass state (`qd_filtered`,
  `qdd_filtered`) clocked states. Event Mode is required (hasEventMode = true).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import uuid
import zipfile
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree

from cosim.fmus.native_build import (COMMON, NativeBuildError, _add, _without_build_marks, compile_binary,
                                     compilers, native_model_description, variables_header)
from cosim.fmus.source_trees import FMU_SRC
from cosim.platform.model_description import model_description_xml
from cosim.platform.tool_files import atomic_path, temporary_folder

KINDS = ("plain", "clocked")
FMI2_ONLY = ("fmi2_functions.c",)  # the common sources an FMI 3.0 twin does not compile
CLOCKED_INPUTS = ("q_des", "qd_des", "q", "qd")
CLOCKED_OUTPUTS = ("tau",)
DEFAULT_SAMPLE_PERIOD = 0.001  # [s] the clock's interval by default: the project's macro step
TYPE_NAMES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def _extra_variables(first_vr: int) -> list[dict]:
    """The clocked controller's variables beyond the FMI 2.0 list (value references from first_vr on)."""
    rows = [
        dict(tag="Clock", name="sample", causality="input", variability="discrete", intervalVariability="fixed",
             intervalDecimal=repr(DEFAULT_SAMPLE_PERIOD), shiftDecimal="0.0",
             description="Sample clock of the controller: at each tick the torque is computed from the inputs of "
                         "that instant and held until the next tick"),
        dict(tag="Float64", name="sample_period", causality="parameter", variability="fixed", unit="s",
             start=repr(DEFAULT_SAMPLE_PERIOD), min="0.0",
             description="Interval of the clock sample [s] (> 0); the low-pass is discretised over it"),
        dict(tag="Float64", name="sample_shift", causality="parameter", variability="fixed", unit="s",
             start="0.0", min="0.0", description="Shift of the clock sample's first tick after the start time [s]"),
        dict(tag="Float64", name="qd_filtered", causality="local", variability="discrete", unit="rad/s",
             clocked=True, description="Clocked state: velocity low-pass output y (the value the next tick uses)"),
        dict(tag="Float64", name="qdd_filtered", causality="local", variability="discrete", unit="rad/s2",
             clocked=True, description="Clocked state: velocity low-pass derivative y' (the value the next tick uses)"),
    ]
    for offset, row in enumerate(rows):
        row["valueReference"] = str(first_vr + offset)
    return rows


def fmi3_model_description(fmi2_root: ElementTree.Element, kind: str, sources: list[str]) -> ElementTree.Element:
    """The FMI 3.0 model description of the twin whose FMI 2.0 description is fmi2_root (kind: plain or clocked)."""
    cs2 = fmi2_root.find("CoSimulation")
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": fmi2_root.get("modelName"), "instantiationToken": fmi2_root.get("guid"),
        "generationTool": fmi2_root.get("generationTool").replace("native twin", f"native FMI 3.0 {kind} twin"),
        "variableNamingConvention": fmi2_root.get("variableNamingConvention", "flat")})
    for key in ("description", "author", "version", "copyright", "license"):
        if fmi2_root.get(key) is not None:
            root.set(key, fmi2_root.get(key))
    clocked = kind == "clocked"
    me2 = fmi2_root.find("ModelExchange")
    if me2 is not None:  # FMI 3.0 spells the capabilities FMUState, Derivatives (plural), needsCompletedIntegratorStep
        ElementTree.SubElement(root, "ModelExchange", {
            "modelIdentifier": cs2.get("modelIdentifier"), "needsExecutionTool": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canGetAndSetFMUState": me2.get("canGetAndSetFMUstate", "false"),
            "canSerializeFMUState": me2.get("canSerializeFMUstate", "false"),
            "providesDirectionalDerivatives": me2.get("providesDirectionalDerivative", "false"),
            "needsCompletedIntegratorStep": "false" if me2.get("completedIntegratorStepNotNeeded") == "true"
            else "true"})
    ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": cs2.get("modelIdentifier"), "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true", "canHandleVariableCommunicationStepSize": "true",
        "canReturnEarlyAfterIntermediateUpdate": "false", "providesIntermediateUpdate": "false",
        "hasEventMode": "true" if clocked else "false",
        "providesEvaluateDiscreteStates": "true" if clocked else "false"})
    units = fmi2_root.find("UnitDefinitions")
    units = ElementTree.SubElement(root, "UnitDefinitions") if units is None else root.append(units) or units
    needed = {"s": {"s": "1"}, **({"rad/s2": {"rad": "1", "s": "-2"}} if clocked else {})}  # time, clocked state
    for name, base in needed.items():
        if not any(u.get("name") == name for u in units):
            ElementTree.SubElement(ElementTree.SubElement(units, "Unit", name=name), "BaseUnit", base)
    for simple in fmi2_root.iter("SimpleType"):  # FMI 2.0 <SimpleType><Real .../></> is FMI 3.0 <Float64Type .../>
        types = root.find("TypeDefinitions")
        if types is None:
            types = ElementTree.SubElement(root, "TypeDefinitions")
        typed = simple[0]
        ElementTree.SubElement(types, TYPE_NAMES[typed.tag] + "Type", {"name": simple.get("name"), **typed.attrib})
    for name in ("LogCategories", "DefaultExperiment"):
        element = fmi2_root.find(name)
        if element is not None:
            root.append(element)
    variables = ElementTree.SubElement(root, "ModelVariables")
    by_index: dict[int, str] = {}
    vrs = []
    clock_vr = None
    time_vr = max(int(v.get("valueReference")) for v in fmi2_root.find("ModelVariables")) + 1
    ElementTree.SubElement(variables, "Float64", name="time", valueReference=str(time_vr), causality="independent",
                           variability="continuous", unit="s", description="Simulation time")
    if clocked:
        extra = _extra_variables(time_vr + 1)
        clock_vr = extra[0]["valueReference"]
    vr_of_index = {i: v.get("valueReference") for i, v in enumerate(fmi2_root.find("ModelVariables"), start=1)}
    for index, scalar in enumerate(fmi2_root.find("ModelVariables"), start=1):
        typed = scalar[0]
        attributes = {k: v for k, v in scalar.attrib.items()}
        attributes.update(typed.attrib)
        if "derivative" in attributes:  # FMI 2.0: the state's index; FMI 3.0: its value reference
            attributes["derivative"] = vr_of_index[int(attributes["derivative"])]
        if typed.tag in ("Integer", "Boolean", "String") and attributes.get("variability") == "continuous":
            attributes["variability"] = "discrete"
        if clocked and scalar.get("name") in CLOCKED_INPUTS + CLOCKED_OUTPUTS:
            attributes["variability"] = "discrete"
            attributes["clocks"] = clock_vr
        if typed.tag == "Real" and "start" in attributes:
            attributes["start"] = repr(float(attributes["start"]))
        ElementTree.SubElement(variables, TYPE_NAMES[typed.tag], attributes)
        by_index[index] = scalar.get("valueReference")
        vrs.append(scalar)
    if clocked:
        for row in extra:
            row = dict(row)
            tag = row.pop("tag")
            if row.pop("clocked", False):
                row["clocks"] = clock_vr
            ElementTree.SubElement(variables, tag, row)
    structure = ElementTree.SubElement(root, "ModelStructure")
    fmi2_structure = fmi2_root.find("ModelStructure")

    def unknowns(group: str, tag: str, skip_clocked: bool = False) -> None:
        for unknown in fmi2_structure.find(group) if fmi2_structure.find(group) is not None else ():
            vr = by_index[int(unknown.get("index"))]
            name = next(v.get("name") for v in vrs if v.get("valueReference") == vr)
            if skip_clocked and clocked and name in CLOCKED_OUTPUTS:
                continue  # a clocked output is computed at the clock's ticks, not an initial unknown
            attributes = {"valueReference": vr}
            if clocked and name in CLOCKED_OUTPUTS:  # at a tick the torque is computed from the clocked inputs
                attributes["dependencies"] = " ".join(
                    v.get("valueReference") for v in vrs if v.get("name") in CLOCKED_INPUTS)
            elif unknown.get("dependencies") is not None:
                attributes["dependencies"] = " ".join(by_index[int(i)] for i in unknown.get("dependencies").split())
            if unknown.get("dependenciesKind") is not None:
                attributes["dependenciesKind"] = unknown.get("dependenciesKind")
            ElementTree.SubElement(structure, tag, attributes)

    unknowns("Outputs", "Output")
    unknowns("Derivatives", "ContinuousStateDerivative")
    if clocked:
        for row in extra:
            if row.get("clocked"):
                ElementTree.SubElement(structure, "ClockedState", valueReference=row["valueReference"])
    unknowns("InitialUnknowns", "InitialUnknown", skip_clocked=True)
    return root


def fmi3_header_lines(root: ElementTree.Element, kind: str) -> str:
    """The defines an FMI 3.0 build adds to model_variables.h: VR_time, and for the clocked kind MODEL_CLOCKED and
    the clock's variables."""
    lines = ["", "/* the FMI 3.0 twin's own variables (cosim/fmus/native_fmi3.py) */"]
    if kind == "clocked":
        lines.append("#define MODEL_CLOCKED 1")
    for variable in root.find("ModelVariables"):
        if variable.get("name") in ("time", "sample", "sample_period", "sample_shift", "qd_filtered",
                                    "qdd_filtered"):
            lines.append(f"#define VR_{variable.get('name')} {int(variable.get('valueReference'))}u")
            if variable.get("start") is not None:
                lines.append(f"#define START_{variable.get('name')} {variable.get('start')}")
    return "\n".join(lines) + "\n"


def build_description(identifier: str, c_files: list[str]) -> bytes:
    """sources/buildDescription.xml: how to compile the sources (FMI 3.0, section 2.5.1.1)."""
    root = ElementTree.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ElementTree.SubElement(root, "BuildConfiguration", modelIdentifier=identifier,
                                    description="compile with -ffp-contract=off and no fast-math (bit-equal to the "
                                                "FMI 2.0 twin)")
    files = ElementTree.SubElement(config, "SourceFileSet", language="C11", compiler="gcc",
                                   compilerOptions="-O2 -ffp-contract=off -fno-fast-math -std=c11")
    for name in c_files:
        ElementTree.SubElement(files, "SourceFile", name=name)
    ElementTree.SubElement(files, "IncludeDirectory", name=".")
    ElementTree.SubElement(config, "Library", name="m")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root)


def build_fmi3_fmu(python_fmu: Path, model_dir: Path, model_identifier: str, out_dir: str | os.PathLike,
                   kind: str = "plain",
                   add_interfaces: Callable[[ElementTree.Element], ElementTree.Element] | None = None) -> Path:
    """Write out_dir/<model_identifier>.fmu: the FMI 3.0 twin (kind plain or clocked) of python_fmu's model;
    add_interfaces (as for native_build.build_native_fmu) adds to the FMI 2.0 description what the twin has beyond
    co-simulation (the plant: model exchange), which the FMI 3.0 description then carries too."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} is not allowed; it must be one of {', '.join(KINDS)}")
    python_xml = model_description_xml(python_fmu)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not compilers():
        raise NativeBuildError("no C compiler found: install gcc (Debian: apt-get install gcc) to build "
                               f"{model_identifier}.fmu")
    with temporary_folder("native3") as staging:
        sources = Path(staging) / "sources"
        sources.mkdir()
        for source in sorted([*COMMON.iterdir(), *model_dir.iterdir()]):
            if source.suffix in (".c", ".h") and source.name not in FMI2_ONLY:
                shutil.copy(source, sources / source.name)
        names = sorted(p.name for p in sources.iterdir()) + ["model_variables.h"]
        digest = hashlib.sha256(_without_build_marks(python_xml) + model_identifier.encode() + kind.encode())
        for name in sorted(p.name for p in sources.iterdir()):
            digest.update((sources / name).read_bytes())
        guid = str(uuid.UUID(digest.hexdigest()[:32]))
        fmi2_root = native_model_description(python_xml, model_identifier, names, guid)
        if add_interfaces is not None:
            fmi2_root = add_interfaces(fmi2_root)
        root = fmi3_model_description(fmi2_root, kind, names)
        header = variables_header(fmi2_root)
        header = header.replace("\n#endif\n", fmi3_header_lines(root, kind) + "\n#endif\n")
        (sources / "model_variables.h").write_text(header)
        c_files = [n for n in names if n.endswith(".c")]
        binaries = Path(staging) / "binaries" / model_identifier
        libraries = {platform: compile_binary(sources, binaries, platform) for platform in compilers()}
        folders = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}  # FMI 3.0 platform tuples
        target = out / f"{model_identifier}.fmu"
        with atomic_path(target) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
            _add(fmu, "modelDescription.xml", b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root))
            _add(fmu, "sources/buildDescription.xml", build_description(model_identifier, c_files))
            for name in names:
                _add(fmu, f"sources/{name}", (sources / name).read_bytes())
            for platform, library in libraries.items():
                _add(fmu, f"binaries/{folders[platform]}/{library.name}", library.read_bytes(), 0o755)
    return target


def cached_fmi3_fmu(model_identifier: str, out_dir, python_fmu: Callable[[Path], Path], model_dir: Path,
                    kind: str, add_interfaces: Callable[[ElementTree.Element], ElementTree.Element] | None = None
                    ) -> Path:
    """out_dir/<model_identifier>.fmu from the user's build cache when sources and compilers are unchanged."""
    from cosim.fmus.build_cache import cached_fmu, source_digest, tool_identity

    if not compilers():
        raise NativeBuildError("no C compiler found: install gcc (Debian: apt-get install gcc) to build "
                               f"{model_identifier}.fmu")

    def build(folder: Path) -> Path:
        with temporary_folder("python") as python_folder:
            return build_fmi3_fmu(python_fmu(Path(python_folder)), model_dir, model_identifier, folder, kind,
                                  add_interfaces)

    key = source_digest()
    key.update(tool_identity({p: spec[0] for p, spec in compilers().items()}) + model_identifier.encode())
    return cached_fmu(f"{model_identifier}.fmu", key.digest(), out_dir, build)


def build_controller_fmi3(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write out_dir/PHDController_fmi3.fmu: the plain FMI 3.0 controller (no clocks), equal to the FMI 2.0 twin."""
    from cosim.fmus.build import build_controller

    return cached_fmi3_fmu("PHDController_fmi3", out_dir, build_controller, FMU_SRC / "native" / "PHDController",
                           "plain")


def build_controller_clocked(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write out_dir/PHDController_clocked.fmu: the controller as a clocked FMI 3.0 partition (clock `sample`)."""
    from cosim.fmus.build import build_controller

    return cached_fmi3_fmu("PHDController_clocked", out_dir, build_controller,
                           FMU_SRC / "native" / "PHDController", "clocked")


def build_plant_fmi3(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write out_dir/ArmPlant_fmi3.fmu: the plant as plain FMI 3.0 co-simulation, equal to the FMI 2.0 twin, and as
    FMI 3.0 model exchange (the FMI 2.0 twin's states and derivatives, plants/ArmPlant/model_exchange.py)."""
    from cosim.fmus.plant_build import ARM_PLANT, build_plant
    from plants.ArmPlant.model_exchange import add_model_exchange

    return cached_fmi3_fmu("ArmPlant_fmi3", out_dir, build_plant, ARM_PLANT / "native", "plain", add_model_exchange)
