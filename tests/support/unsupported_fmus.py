"""FMUs of the kinds this master does not run, written here as the standards describe them: an FMI 3.0
scheduled-execution FMU and an FMI 3.0 model-exchange FMU with a clock (FMI 3.0 co-simulation and model exchange
without clocks run: cosim.master.fmi.fmi3_cs, fmi3_me), an FMI 1.0 co-simulation FMU and an
FMI 2.0 FMU with neither interface (FMI 2.0 model-exchange FMUs run: cosim.master.fmi.fmi2_me). Each carries a binary
(placeholder bytes) for the platform name its standard uses, so only the kind can be what refuses it."""
from __future__ import annotations

import zipfile
from pathlib import Path

import fmpy

_FMI2_PLATFORM = fmpy.platform  # e.g. linux64: FMI 1.0 and 2.0 name platforms this way
_FMI3_PLATFORM = fmpy.platform_tuple  # e.g. x86_64-linux
_SUFFIX = fmpy.sharedLibraryExtension

DESCRIPTIONS = {
    "fmi3_se": ("Three", _FMI3_PLATFORM, """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Three" instantiationToken="{3a0b5c1e-0000-4000-8000-000000000003}">
  <ScheduledExecution modelIdentifier="Three"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
"""),
    "fmi3_me_clocked": ("ThreeClocked", _FMI3_PLATFORM, """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ThreeClocked"
    instantiationToken="{3a0b5c1e-0000-4000-8000-000000000004}">
  <ModelExchange modelIdentifier="ThreeClocked"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="1" causality="input" intervalVariability="constant" intervalDecimal="0.1"/>
    <Float64 name="y" valueReference="2" causality="output" variability="discrete" clocks="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
"""),
    "fmi1_cs": ("One", _FMI2_PLATFORM, """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="1.0" modelName="One" modelIdentifier="One"
    guid="{1a0b5c1e-0000-4000-8000-000000000001}" numberOfContinuousStates="0" numberOfEventIndicators="0">
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <Implementation>
    <CoSimulation_StandAlone>
      <Capabilities canHandleVariableCommunicationStepSize="true"/>
    </CoSimulation_StandAlone>
  </Implementation>
</fmiModelDescription>
"""),
    "fmi2_none": ("None2", _FMI2_PLATFORM, """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="None2" guid="{2a0b5c1e-0000-4000-8000-000000000002}"
    numberOfEventIndicators="0">
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""),
}


def write_unsupported_fmu(kind: str, folder) -> Path:
    """The FMU of `kind` (a key of DESCRIPTIONS) written into `folder`; returns its path."""
    identifier, platform, xml = DESCRIPTIONS[kind]
    path = Path(folder) / f"{identifier}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.writestr(f"binaries/{platform}/{identifier}{_SUFFIX}", b"not a library: never loaded")
    return path
