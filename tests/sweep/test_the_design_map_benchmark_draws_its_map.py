"""benchmarks/bench_design_map.py: the 10^5-run design map's sweep file is a valid sweep of the plant's bandwidth,
delay and inertia with 1 s runs, the benchmark runs a small version of it on its own 2-worker cluster (stopped by
the script) and draws the map, and its 16-worker estimate follows its stated model."""
import importlib.util
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.sweep.store import read_results

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "bench_design_map.py"


def bench():
    spec = importlib.util.spec_from_file_location("bench_design_map", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_sweep_file_is_the_100k_run_map_of_1_s_runs():
    from cosim.sweep.parameters import parameter_columns

    module = bench()
    spec = module.design_map_spec(100_000, "auto")
    assert spec["kind"] == "sweep" and spec["simulation"]["stop_time"] == 1.0
    columns = parameter_columns(spec["parameters"])
    assert list(columns) == ["plant.J", "plant.sea_delay", "plant.sea_wn"]
    assert len(columns["plant.J"]) == 100_000
    assert [len(np.unique(columns[name])) for name in columns] == [50, 40, 50]
    assert np.isclose(columns["plant.sea_wn"].max(), 2 * np.pi * 60.0)  # Hz in the file, rad/s in the FMU
    assert module.grid_counts(100_000) == (50, 40, 50) and module.grid_counts(8) == (2, 2, 2)
    assert len(parameter_columns(module.design_map_spec(8, "auto")["parameters"])["plant.J"]) == 8


def test_the_16_worker_estimate_is_the_slower_of_the_workers_and_the_client():
    module = bench()
    # workers: 16 / 1 ms = 16000 runs/s; client: (1 - 0.2) / 100 us = 8000 runs/s -> client bound
    slow_client = module.estimate(80_000, 1e-3, 2.0, 100e-6, 0.2)
    assert slow_client["bound"] == "client" and slow_client["seconds"] == pytest.approx(2.0 + 10.0 + 0.1)
    fast_client = module.estimate(80_000, 1e-3, 2.0, 10e-6, 0.2)  # client 80000 runs/s: the workers bound it
    assert fast_client["bound"] == "workers" and fast_client["seconds"] == pytest.approx(2.0 + 5.0 + 0.1)


@pytest.mark.slow
def test_a_2x2x2_map_runs_on_its_own_cluster_and_is_drawn(tmp_path):
    import psutil

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "TMPDIR": str(tmp_path)}
    run = subprocess.Popen([sys.executable, str(SCRIPT), "--runs", "8", "--out", str(tmp_path / "map")], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = run.communicate(timeout=600)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait(10)
    assert run.returncode == 0, err
    table = read_results(tmp_path / "map")
    assert table["index"].tolist() == list(range(8)) and set(table["status"]) == {"ok"}, table["error"]
    assert sorted({float(v) for v in table["plant.J"]}) == [0.1, 2.0]  # the grid's ends, 2 x 2 x 2
    png = (tmp_path / "map" / "map.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
    assert "8 runs (2 x 2 x 2" in out and "16 workers" in out and "runs/s" in out, out
    pids = [int(p) for p in out.split("PIDs [")[1].split("]")[0].split(", ")]
    assert len(pids) == 2 and not [p for p in pids if psutil.pid_exists(p)]  # the script stopped its workers
