"""No run records more than the table bound (cosim.master.table_bound): (steps // every + 1) rows x (columns + 1)
doubles x 8 bytes, checked before any step, for simulate's command line (exit 2, one line, nothing written) and the
API (cosim.master.execution.simulate, which sweeps' runs and cosim.simulate go through); PHD_COSIM_TABLE_MAX_MB
sets the bound, and a run that fits (a longer record interval) still runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, System
from cosim.master.table_bound import (DEFAULT_MAX_BYTES, VARIABLE, TableTooLarge, bounded_table,
                                      max_table_bytes)

ROOT = Path(__file__).resolve().parents[2]


def test_the_attack_run_is_refused_by_the_default_bound(monkeypatch):
    """10^7 steps of 10^-4 s recording 2000 outputs: (10^7 + 1) x 2001 x 8 bytes = 160080.016008 GB."""
    monkeypatch.delenv(VARIABLE, raising=False)
    assert max_table_bytes() <= DEFAULT_MAX_BYTES
    with pytest.raises(TableTooLarge) as refused:
        bounded_table(10 ** 7, 1, 2000, 1e-4, "M.fmu")
    line = str(refused.value)
    assert "\n" not in line and line.startswith("M.fmu: 10000000 macro steps recorded every step")
    assert f"10000001 rows x 2001 columns" in line and f"= {(10 ** 7 + 1) * 2001 * 8 / 1e6:.6g} MB" in line, line
    assert VARIABLE in line
    # the same run recorded every 10^4 steps: 1001 rows x 2001 x 8 = 16.024008 MB fits
    assert bounded_table(10 ** 7, 10 ** 4, 2000, 1e-4) == 1001 * 2001 * 8


def test_the_environment_sets_the_bound_and_a_bad_value_is_named(monkeypatch):
    monkeypatch.setenv(VARIABLE, "200000")  # 200 GB: the attack run fits
    assert bounded_table(10 ** 7, 1, 2000, 1e-4) == (10 ** 7 + 1) * 2001 * 8
    for bad in ("abc", "0", "-5", "inf", "nan"):
        monkeypatch.setenv(VARIABLE, bad)
        with pytest.raises(TableTooLarge, match=f"environment variable {VARIABLE}="):
            max_table_bytes()


def test_the_master_refuses_before_any_step_and_a_coarser_record_runs(gain_fmu, monkeypatch):
    """1 s at 0.01 s recording gain.y: 101 rows x 2 x 8 = 1616 bytes > 1000 (0.001 MB); every 10th: 11 x 2 x 8 =
    176 bytes, run, 11 rows."""
    monkeypatch.setenv(VARIABLE, "0.001")
    system = System(components=(Component("gain", gain_fmu.path, {"k": 2.0}),), record=("gain.y",))
    with pytest.raises(TableTooLarge, match=r"100 macro steps recorded every step is 101 rows x 2 columns .* = "
                                            r"0\.001616 MB; at most 0\.001 MB"):
        simulate(system, SimulationConfig(stop_time=1.0, step=0.01, progress=False))
    r = simulate(system, SimulationConfig(stop_time=1.0, step=0.01, record_every=10, progress=False))
    assert len(r) == 11


def _cli(*args, limit: str):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=60, env={**os.environ, "PYTHONPATH": str(ROOT), VARIABLE: limit})


def test_simulate_refuses_in_one_line_with_exit_2_and_writes_nothing(gain_fmu, tmp_path):
    out = tmp_path / "o.npz"
    done = _cli("simulate", gain_fmu.path, "--stop-time", "1", "--step", "0.01", "--out", out, limit="0.001")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "100 macro steps recorded every step is 101 rows" in lines[0] and "at most 0.001 MB" in lines[0], lines
    assert VARIABLE in lines[0] and not out.exists()
    done = _cli("simulate", gain_fmu.path, "--stop-time", "1", "--step", "0.01", "--output-interval", "0.5",
                "--out", out, limit="0.001")
    assert done.returncode == 0 and out.exists(), done.stderr
