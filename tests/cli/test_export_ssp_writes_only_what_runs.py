"""`export-ssp` refuses every start value the FMUs refuse, so every SSP it writes simulates: each value's fate in
export-ssp is compared with fmpy's own run of the FMU alone (an independent host)."""
import pytest
from fmpy import simulate_fmu

from cosim.cli import main

VALUES = [("ctrl", "beta", 0.99), ("ctrl", "beta", 1.0), ("ctrl", "beta", -0.1), ("ctrl", "k", 0.0),
          ("ctrl", "k", -1.0), ("ctrl", "delta", 0.0), ("ctrl", "law", 3), ("ctrl", "law", 0), ("ctrl", "nu", -1e-9),
          ("plant", "J", 1e-6), ("plant", "J", 0.0), ("plant", "sea_zeta", 0.0), ("plant", "noise_std", -1.0)]


def fmpy_accepts(fmu, name: str, value) -> bool:
    try:
        simulate_fmu(str(fmu), stop_time=0.002, output_interval=0.001, start_values={name: value})
    except Exception:  # noqa: BLE001 - fmpy raises a bare Exception for any FMI error
        return False
    return True


@pytest.mark.parametrize("component,name,value", VALUES)
def test_export_ssp_writes_exactly_what_the_fmus_accept(controller_fmu, plant_fmu, tmp_path, capsys, component,
                                                         name, value):
    fmu = controller_fmu.path if component == "ctrl" else plant_fmu.path
    ssp = tmp_path / "x.ssp"
    code = main(["export-ssp", "--out", str(ssp), "--stop-time", "0.002", "--set", f"{component}.{name}={value}"])
    err = capsys.readouterr().err
    assert (code == 0) == fmpy_accepts(fmu, name, value), err
    if code == 0:
        assert main(["simulate", str(ssp), "--step", "0.001", "--quiet", "--out", str(tmp_path / "r.csv")]) == 0
    else:
        assert code == 2 and err.count("\n") == 1 and not ssp.exists(), err
