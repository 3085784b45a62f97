"""Only the adapters (cosim/master/fmi/) name an FMI function, type or status (fmi2DoStep, fmi3GetFloat64,
fmi2Discard, ...) or import fmpy's FMI-version modules; the rest of the master goes through
cosim.master.fmu_interface. A source that names one makes the scan fire (so it is not vacuous)."""
from __future__ import annotations

import re
from pathlib import Path

MASTER = Path(__file__).resolve().parents[2] / "cosim" / "master"
FMI_NAME = re.compile(r"\bfmi[123][A-Z_]\w*|\bfmpy\.fmi[123]\b|\bfrom\s+fmpy\s+import\s+[^\n]*\bfmi[123]\b")


def fmi_mentions(source: str) -> list[str]:
    return FMI_NAME.findall(source)


def master_sources_outside_the_adapters() -> list[Path]:
    return sorted(p for p in MASTER.rglob("*.py") if (MASTER / "fmi") not in p.parents)


def test_no_module_of_the_master_but_the_adapters_names_fmi():
    sources = master_sources_outside_the_adapters()
    assert len(sources) >= 20 and MASTER / "compiled_loop.py" in sources and MASTER / "execution.py" in sources
    named = {str(p.relative_to(MASTER)): fmi_mentions(p.read_text()) for p in sources}
    assert {path: names for path, names in named.items() if names} == {}


def test_the_adapters_do_name_fmi_so_the_scan_can_fire():
    assert "fmi2DoStep" in fmi_mentions((MASTER / "fmi" / "fmi2_cs.py").read_text())
    assert "fmpy.fmi2" in fmi_mentions((MASTER / "fmi" / "fmi2_cs.py").read_text())


def test_the_scan_fires_on_each_kind_of_mention():
    assert fmi_mentions('raise SimulationError("fmi2DoStep returned Error")') == ["fmi2DoStep"]
    assert fmi_mentions("status = dll.fmi3DoStep(instance)") == ["fmi3DoStep"]
    assert fmi_mentions("from fmpy.fmi2 import fmi2Real") == ["fmpy.fmi2", "fmi2Real"]
    assert fmi_mentions("from fmpy import fmi2") == ["from fmpy import fmi2"]
    assert fmi_mentions("the FMI 2.0 adapter; a fmi2 tool; fmpy.model_description") == []
