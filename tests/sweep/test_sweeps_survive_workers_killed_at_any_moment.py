"""Workers killed by PID (from the test) at many moments of a sweep on a loopback dask cluster: before the sweep's
inputs (the plan, the FMUs' bytes) reach the workers, while they are sent, once they are held (killing every
worker that holds them: scattered data would be lost for good there), while results are gathered, and every
worker at once. Each outcome is either the complete table, equal to a serial run's, or a bounded, one-line
failure that keeps the rows done, followed by a --resume that completes the table. A cluster left without any
worker must end in that failure, within the stall time."""
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim.sweep.store import read_results
from tests.sweep.test_sweeps_on_a_dask_cluster import (LOOP40, assert_same_table, environment, loop40, start_worker,  # noqa: F401
                                           stop)

STALL = 10  # PHD_COSIM_SWEEP_STALL_SECONDS of these sweeps [s]
KEPT = re.compile(r"^phd-cosim sweep: the dask cluster finished no task for [0-9.]+ s \(\d+ workers connected\): "
                  r"(\d+) of 40 rows are kept in .+; --resume continues the sweep \(PHD_COSIM_SWEEP_STALL_SECONDS "
                  r"sets the wait\)$")


def start_scheduler(tmp: Path) -> tuple[subprocess.Popen, str, Path]:
    scheduler_file = tmp / "scheduler.json"
    process = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(scheduler_file)],
        env=environment(tmp), start_new_session=True, stdout=subprocess.DEVNULL,
        stderr=open(tmp / "scheduler.log", "w"))
    deadline = time.monotonic() + 60
    while not scheduler_file.is_file() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.1)
    address = json.loads(scheduler_file.read_text())["address"]
    assert address.startswith("tcp://127.0.0.1:"), address
    return process, address, scheduler_file


@pytest.fixture(scope="module")
def nanny_cluster(tmp_path_factory):
    """(address, folder): a scheduler and two workers under nannies (a worker killed by PID is restarted)."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("killed")
    processes = []
    try:
        scheduler, address, scheduler_file = start_scheduler(tmp)
        processes.append(scheduler)
        processes += [start_worker(scheduler_file, tmp, f"n{i}") for i in range(2)]
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, tmp
    finally:
        for process in reversed(processes):
            stop(process)


def sweep(path: Path, out: Path, address: str, tmp: Path, *extra) -> subprocess.Popen:
    env = {**environment(tmp), "PHD_COSIM_SWEEP_STALL_SECONDS": str(STALL), "PHD_COSIM_SWEEP_FLUSH_SECONDS": "0"}
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(out), "--scheduler",
                             address, "--quiet", *extra], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def finish(process: subprocess.Popen, seconds: float) -> tuple[int, str]:
    """(exit code, stderr) of a sweep within `seconds`, else the sweep hung: its group is killed, the test fails."""
    try:
        _, err = process.communicate(timeout=seconds)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        pytest.fail(f"the sweep was still waiting after {seconds} s")
    return process.returncode, err


def sweep_tasks(client) -> dict:
    """{key: (state, [workers holding it], worker processing it)} of the sweep's tasks on the scheduler."""
    def tasks(dask_scheduler):
        return {str(key): (ts.state, [ws.address for ws in ts.who_has or ()],
                           ts.processing_on.address if ts.processing_on else None)
                for key, ts in dask_scheduler.tasks.items() if str(key).startswith("sweep-")}
    return client.run_on_scheduler(tasks)


def kill_workers(client, addresses) -> list[int]:
    """SIGKILL the worker processes at these addresses by PID (their nannies start new ones)."""
    pids = client.run(os.getpid, on_error="ignore")  # a worker killed a moment ago does not answer
    killed = [pids[a] for a in addresses if a in pids]
    for pid in killed:
        os.kill(pid, signal.SIGKILL)
    return killed


def wait_for(condition, seconds: float = 120):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        found = condition()
        if found:
            return found
        time.sleep(0.02)
    return None


def inputs(tasks: dict) -> dict:
    return {k: v for k, v in tasks.items() if k.startswith(("sweep-plan-", "sweep-files-"))}


MOMENTS = {
    # the sweep's client has connected, its inputs are not submitted yet: kill one worker
    "before the inputs": lambda client, before, out: (
        _clients(client) > before and not inputs(sweep_tasks(client)) and list(client.scheduler_info()["workers"])[:1]),
    # the inputs are submitted: kill the workers they are computed on or held by
    "while the inputs are sent": lambda client, before, out: _holders(client, ("waiting", "processing", "memory")),
    # the inputs are held, before any batch is back: kill every worker holding them
    "once the inputs are held": lambda client, before, out: not _parts(out) and _holders(client, ("memory",)),
    # batches have come back: kill the workers holding the inputs
    "while results are gathered": lambda client, before, out: _parts(out) and _holders(client, ("memory",)),
    # batches have come back: kill every worker
    "every worker at once": lambda client, before, out: _parts(out) and list(client.scheduler_info()["workers"]),
    # a third worker joined, which does not come back: once the inputs are held, kill it and its nanny, and the
    # other workers that hold them (the moment at which a sweep once waited for ever, its inputs scattered)
    "once held, with a worker that does not come back": lambda client, before, out: _holders(client, ("memory",)),
}
DOOMED = "once held, with a worker that does not come back"


def _clients(client) -> int:
    return client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.clients))


def _parts(out: Path) -> list:
    return list((out / "parts").glob("part-*.npz")) if (out / "parts").is_dir() else []


def _holders(client, states) -> list:
    """The workers that hold the sweep's inputs or compute them, once an input is in one of `states`."""
    found, seen = set(), False
    for state, holders, processing in inputs(sweep_tasks(client)).values():
        seen |= state in states
        found |= set(holders) | ({processing} if processing else set())
    return sorted(found) if seen else []


@pytest.mark.slow
@pytest.mark.parametrize("moment", list(MOMENTS))
def test_workers_killed_at_a_moment_give_the_table_or_a_bounded_failure_that_resume_completes(
        nanny_cluster, loop40, tmp_path, moment):
    from distributed import Client

    address, tmp = nanny_cluster
    path, serial = loop40
    out = tmp_path / "out"
    doomed = start_worker(tmp / "scheduler.json", tmp, "doomed") if moment == DOOMED else None
    with Client(address, timeout="30s") as client:
        client.wait_for_workers(3 if doomed else 2, timeout=120)
        before = _clients(client)
        run = sweep(path, out, address, tmp)
        try:
            targets = wait_for(lambda: MOMENTS[moment](client, before, out))
            assert targets, f"the moment {moment!r} was never seen"
            if doomed:
                os.killpg(doomed.pid, signal.SIGKILL)  # the worker and its nanny, by the leader's PID
            killed = kill_workers(client, targets)
            assert killed or doomed, targets
            code, err = finish(run, 300)
        finally:
            if run.poll() is None:
                os.killpg(run.pid, signal.SIGKILL)
                run.wait()
            if doomed:
                stop(doomed)
    print(f"{moment}: killed {len(killed) + bool(doomed)} worker(s), the sweep exited {code}")
    if code != 0:  # the bounded failure: one line, the rows done kept
        line = err.strip()
        match = KEPT.match(line)
        assert code == 1 and match, err
        kept = len(read_results_of_parts(out))
        assert int(match.group(1)) == kept < 40, (line, kept)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=120)
        code, err = finish(sweep(path, out, address, tmp, "--resume"), 300)
    assert code == 0, err
    table = read_results(out)
    assert set(table["status"]) == {"ok"}, table["error"]
    assert_same_table(table, serial)


def read_results_of_parts(out: Path) -> list[int]:
    import numpy as np

    return [int(i) for part in sorted((out / "parts").glob("part-*.npz")) for i in np.load(part)["index"]]


def test_a_cluster_left_without_workers_fails_within_the_stall_time_and_resume_completes(loop40, tmp_path):
    """The case that must fail: the only worker and its nanny are killed mid-sweep, so no task can finish."""
    from distributed import Client

    path, serial = loop40
    out = tmp_path / "out"
    scheduler, address, scheduler_file = start_scheduler(tmp_path)
    processes = [scheduler]
    try:
        worker = start_worker(scheduler_file, tmp_path, "alone")
        processes.append(worker)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
            run = sweep(path, out, address, tmp_path)
            try:
                assert wait_for(lambda: list((out / "parts").glob("part-*.npz")) if out.exists() else None), \
                    "no batch came back"
                os.killpg(worker.pid, signal.SIGKILL)  # the worker and its nanny: nothing restarts it
                killed_at = time.monotonic()
                code, err = finish(run, 120)
                waited = time.monotonic() - killed_at
            finally:
                if run.poll() is None:
                    os.killpg(run.pid, signal.SIGKILL)
                    run.wait()
        match = KEPT.match(err.strip())
        assert code == 1 and match, err
        assert waited < STALL + 60, waited  # bounded: the stall time (counted from the last batch) and the exit
        kept = read_results_of_parts(out)
        assert int(match.group(1)) == len(kept) == len(set(kept)) and 0 < len(kept) < 40, (err, kept)
        processes.append(start_worker(scheduler_file, tmp_path, "again"))
        code, err = finish(sweep(path, out, address, tmp_path, "--resume"), 300)
        assert code == 0, err
        assert_same_table(read_results(out), serial)
    finally:
        for process in reversed(processes):
            stop(process)
