"""Hostile FMI 2.0 co-simulation FMUs in C, generated and compiled with gcc inside a test: a clock (output y = the
time the FMU has reached [s]; input u and parameter k unused) whose functions run the C code a test gives them
first (a logger call with a format and no arguments, chdir(), printf(), signal(SIGINT, SIG_IGN) ...). Any fmi2
function can be left out, the binary can be named differently from the modelIdentifier, and the model description
can declare anything.
"""
from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

HEADERS = Path(__file__).resolve().parents[2] / "fmu_src" / "native" / "common"  # the FMI 2.0 standard headers

_PROLOGUE = r"""
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi2Functions.h"
#define EXPORT __attribute__((visibility("default")))
typedef struct { double time, u, k; char name[256]; const fmi2CallbackFunctions *cb; } Instance;
/* LOG(format) calls the host's logger with `format` and no argument at all, as a hostile FMU may */
#define LOG(format) in->cb->logger(in->cb->componentEnvironment, in->name, fmi2OK, "logAll", format)
"""

# name -> (signature, body before the hook's code is run, body after it). `in` is the instance in every function.
_FUNCTIONS = {
    "fmi2GetTypesPlatform": ("const char *fmi2GetTypesPlatform(void)", "", 'return "default";'),
    "fmi2GetVersion": ("const char *fmi2GetVersion(void)", "", 'return "2.0";'),
    "fmi2SetDebugLogging": ("fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, "
                            "const fmi2String cat[])", "Instance *in = c; (void)in;", "return fmi2OK;"),
    "fmi2Instantiate": ("fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, "
                        "fmi2String resources, const fmi2CallbackFunctions *cb, fmi2Boolean visible, "
                        "fmi2Boolean logging)",
                        "Instance *in = calloc(1, sizeof(Instance)); if (!in) return NULL; "
                        "strncpy(in->name, name ? name : \"\", sizeof(in->name) - 1); in->cb = cb;",
                        "return in;"),
    "fmi2FreeInstance": ("void fmi2FreeInstance(fmi2Component c)", "Instance *in = c;", "free(in);"),
    "fmi2SetupExperiment": ("fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, "
                            "fmi2Real t0, fmi2Boolean sd, fmi2Real t1)", "Instance *in = c; in->time = t0;",
                            "return fmi2OK;"),
    "fmi2EnterInitializationMode": ("fmi2Status fmi2EnterInitializationMode(fmi2Component c)", "Instance *in = c;",
                                    "return fmi2OK;"),
    "fmi2ExitInitializationMode": ("fmi2Status fmi2ExitInitializationMode(fmi2Component c)", "Instance *in = c;",
                                   "return fmi2OK;"),
    "fmi2Terminate": ("fmi2Status fmi2Terminate(fmi2Component c)", "Instance *in = c;", "return fmi2OK;"),
    "fmi2Reset": ("fmi2Status fmi2Reset(fmi2Component c)", "Instance *in = c;", "return fmi2OK;"),
    "fmi2GetReal": ("fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])",
                    "Instance *in = c;",
                    "for (size_t i = 0; i < n; i++) { if (vr[i] == 0) v[i] = in->u; else if (vr[i] == 1) "
                    "v[i] = in->time; else if (vr[i] == 2) v[i] = in->k; else return fmi2Error; } return fmi2OK;"),
    "fmi2SetReal": ("fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, "
                    "const fmi2Real v[])", "Instance *in = c;",
                    "for (size_t i = 0; i < n; i++) { if (vr[i] == 0) in->u = v[i]; else if (vr[i] == 2) in->k = v[i]; "
                    "else return fmi2Error; } "
                    "return fmi2OK;"),
    "fmi2DoStep": ("fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)",
                   "Instance *in = c;", "in->time = t + h; return fmi2OK;"),
}
_REFUSING = {  # every other function of the standard: present, and refusing
    "fmi2GetInteger": "const fmi2ValueReference vr[], size_t n, fmi2Integer v[]",
    "fmi2SetInteger": "const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]",
    "fmi2GetBoolean": "const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]",
    "fmi2SetBoolean": "const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]",
    "fmi2GetString": "const fmi2ValueReference vr[], size_t n, fmi2String v[]",
    "fmi2SetString": "const fmi2ValueReference vr[], size_t n, const fmi2String v[]",
    "fmi2GetFMUstate": "fmi2FMUstate *s", "fmi2SetFMUstate": "fmi2FMUstate s", "fmi2FreeFMUstate": "fmi2FMUstate *s",
    "fmi2SerializedFMUstateSize": "fmi2FMUstate s, size_t *n",
    "fmi2SerializeFMUstate": "fmi2FMUstate s, fmi2Byte b[], size_t n",
    "fmi2DeSerializeFMUstate": "const fmi2Byte b[], size_t n, fmi2FMUstate *s",
    "fmi2GetDirectionalDerivative": "const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[], "
                                    "size_t nb, const fmi2Real dv[], fmi2Real df[]",
    "fmi2SetRealInputDerivatives": "const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], "
                                   "const fmi2Real v[]",
    "fmi2GetRealOutputDerivatives": "const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]",
    "fmi2CancelStep": "",
    "fmi2GetStatus": "const fmi2StatusKind s, fmi2Status *v",
    "fmi2GetRealStatus": "const fmi2StatusKind s, fmi2Real *v",
    "fmi2GetIntegerStatus": "const fmi2StatusKind s, fmi2Integer *v",
    "fmi2GetBooleanStatus": "const fmi2StatusKind s, fmi2Boolean *v",
    "fmi2GetStringStatus": "const fmi2StatusKind s, fmi2String *v",
}

MODEL_DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{model}" guid="{{hostile-{model}}}" generationTool="phd-cosim tests"
    variableNamingConvention="flat">
  <CoSimulation modelIdentifier="{identifier}" canNotUseMemoryManagementFunctions="true" {co_simulation}/>
  <DefaultExperiment startTime="0" stopTime="{stop_time}" stepSize="{step}"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"><Real/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>
"""


def c_source(hooks: dict[str, str], omit=()) -> str:
    """The C source: each fmi2 function runs hooks[its name] (C statements) after its own set-up, before it returns;
    the functions in `omit` are not defined at all."""
    parts = [_PROLOGUE]
    for name, (signature, before, after) in _FUNCTIONS.items():
        if name not in omit:
            parts.append(f"EXPORT {signature} {{ {before} {hooks.get(name, '')} {after} }}")
    for name, arguments in _REFUSING.items():
        if name not in omit:
            extra = f", {arguments}" if arguments else ""
            parts.append(f"EXPORT fmi2Status {name}(fmi2Component c{extra}) {{ return fmi2Error; }}")
    unknown = set(hooks) - set(_FUNCTIONS)
    assert not unknown, unknown
    return "\n".join(parts) + "\n"


def build_hostile_fmu(folder: Path, model: str, hooks: dict[str, str] | None = None, *, omit=(),
                      binary_name: str | None = None, identifier: str | None = None, co_simulation: str = "",
                      stop_time: float = 1.0, step: float = 0.1, extra_members: dict[str, bytes] | None = None) -> Path:
    """Compile a hostile clock FMU as folder/`model`.fmu. binary_name: the library's name in binaries/linux64
    (default `model`); identifier: the modelIdentifier the model description declares (default `model`);
    co_simulation: more attributes of its <CoSimulation> element; extra_members: more files in the archive."""
    folder.mkdir(parents=True, exist_ok=True)
    source = folder / f"{model}.c"
    source.write_text(c_source(hooks or {}, omit))
    library = folder / f"{model}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-I", str(HEADERS), "-o", str(library), str(source)],
                   check=True, capture_output=True)
    path = folder / f"{model}.fmu"
    description = MODEL_DESCRIPTION.format(model=model, identifier=identifier or model, co_simulation=co_simulation,
                                           stop_time=stop_time, step=step)
    with zipfile.ZipFile(path, "w") as fmu:
        fmu.writestr("modelDescription.xml", description)
        fmu.write(library, f"binaries/linux64/{binary_name or model}.so")
        for name, data in (extra_members or {}).items():
            fmu.writestr(name, data)
    return path


ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args, cwd=None, timeout: float = 120, **options) -> subprocess.CompletedProcess:
    """`python -m cosim.cli ARGS` of this worktree in a subprocess (an FMU that crashes the host crashes it, not the
    test), text output captured."""
    import os
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=timeout, **options)


def c_literal(text: str) -> str:
    """`text` as a C string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
