"""When one run kills its dask worker (os._exit in doStep of a plain pythonfmu FMU built here), that run alone is a
failed row, whatever runs were queued beside it on the dying workers: a run dask blames is run again alone on the
cluster before it is failed. Repeated over TRIES sweeps with the killer at generated places among innocent runs
(dask blames every task assigned to a dying worker, so one try could pass by luck); the innocent rows are checked
against their closed form (y_final = the step target)."""
import random
import subprocess
import sys

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import load_scenario
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, System
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import read_results
from tests.sweep.test_a_crashing_run_becomes_one_failed_row import CRASHER

TRIES = 4  # each sweep starts a cluster and loses a worker (~40 s); the outsider saw the wrong blame in 3 of 16


@pytest.mark.slow
def test_only_the_run_that_kills_its_worker_is_a_failed_row_in_every_try(tmp_path):
    (tmp_path / "crasher.py").write_text(CRASHER)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(tmp_path / "crasher.py"), "-d",
                    str(tmp_path)], check=True, capture_output=True)
    write_ssp(System(components=(Component("c", tmp_path / "Crasher.fmu", {}),)), tmp_path / "crash.ssp",
              stop_time=0.005)
    import dask
    import distributed  # noqa: F401 - its defaults must be in dask's config before it is changed and restored

    chooser = random.Random(25)
    blamed = []
    for attempt in range(TRIES):
        runs = chooser.randint(5, 9)
        killer = chooser.randrange(runs)
        crash = [1.0 if i == killer else 0.0 for i in range(runs)]
        path = tmp_path / f"crash{attempt}.yaml"
        path.write_text(yaml.safe_dump({
            "name": "crash", "kind": "sweep", "system": "crash.ssp", "step": {"input": "c.u"},
            "observe": {"response": "c.y"}, "simulation": {"stop_time": 0.005, "step": 0.001},
            "batch_size": chooser.choice([1, 2, 3]),
            "parameters": {"zip": {"c.crash": crash, "step.target": list(range(1, runs + 1))}},
            "metrics": ["final_error"], "expressions": {"y_final": "final(c.y)"}, "retries": 1}))
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # KilledWorker after 2 deaths
            run_sweep(load_scenario(path), tmp_path / f"out{attempt}", workers=2, progress=False)
        table = read_results(tmp_path / f"out{attempt}")
        failed = [i for i, status in enumerate(table["status"]) if status != "ok"]
        if failed != [killer]:
            blamed.append((attempt, runs, killer, failed))
        innocent = [i for i in range(runs) if i != killer and i not in failed]
        assert table["y_final"][innocent].tolist() == [float(i + 1) for i in innocent]
    assert blamed == [], f"tries where other runs than the killer failed (try, runs, killer, failed): {blamed}"
