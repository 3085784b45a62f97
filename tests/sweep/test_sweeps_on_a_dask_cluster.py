"""Sweeps on a real dask cluster on loopback (a `dask scheduler` and `dask worker` processes started here, stopped
by PID): the table equals a serial in-process run bit for bit, a killed worker's runs are rerun elsewhere, a
failing run carries its error, --resume finishes an interrupted sweep, the client's memory stays flat."""
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import load_scenario
from cosim.formats.ssp import write_ssp
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import read_results
from cosim.master.system import Component, System

ROOT = Path(__file__).resolve().parents[2]
DETERMINISTIC = ("wall_time_s",)  # the one column that depends on the machine, not on the parameters

LOOP40 = {  # the hardware-like loop of pythonfmu FMUs, PHD and PD, 40 runs of 1 s
    "name": "loop40", "kind": "sweep", "system": "standard_loop", "fmus": "python",
    "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05},
                    "PD": {"law": 2, "k": 30.0, "b": 1.83}},
    "start_values": {"ctrl": {"wc": 120.0}, "plant": {"noise_std": 2e-5, "seed": 3, "enc_res": 4.79e-5}},
    "simulation": {"stop_time": 1.0, "step": 0.001},
    "settle": {"band": 0.05, "window": 0.3},
    "parameters": {"grid": {"controller": ["PHD", "PD"], "plant.J": [0.1, 0.187, 0.5, 1.0, 2.0]},
                   "lhs": {"count": 4, "seed": 11, "ranges": {"plant.sea_delay": [0.0, 0.004]}}},
    "metrics": ["stable", "overshoot_pct", "peak_time_s", "settling_time_s", "max_abs_torque", "energy_J"],
    "expressions": {"mean_tau": "mean(ctrl.tau)"},
}


def environment(tmp: Path) -> dict:
    """Subprocesses import this worktree's code and keep their FMU caches in the test's folder."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
            "TMPDIR": str(tmp), "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}


def stop(process: subprocess.Popen) -> None:
    """Stop a process group we started, by its leader's PID: SIGTERM, then SIGKILL."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(10)


def start_worker(scheduler_file: Path, tmp: Path, name: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                             str(scheduler_file), "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                             "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--name", name], env=environment(tmp), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=open(tmp / f"{name}.log", "w"))


def assert_loopback_only(processes) -> None:
    """Every listening TCP socket of these processes and their children is on 127.0.0.1 (`--no-dashboard` alone
    still left the HTTP servers of the scheduler and the workers on 0.0.0.0)."""
    import psutil

    listening = []
    for process in processes:
        parent = psutil.Process(process.pid)
        for p in [parent, *parent.children(recursive=True)]:
            listening += [(p.pid, c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="tcp")
                          if c.status == psutil.CONN_LISTEN]
    assert listening and all(ip == "127.0.0.1" for _, ip, _ in listening), listening


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(address, scheduler file, folder): a scheduler and two single-threaded workers on 127.0.0.1."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("dask")
    scheduler_file = tmp / "scheduler.json"
    processes = []
    try:
        processes.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(scheduler_file)],
            env=environment(tmp), start_new_session=True, stdout=subprocess.DEVNULL, stderr=open(tmp / "scheduler.log", "w")))
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        processes += [start_worker(scheduler_file, tmp, f"w{i}") for i in range(2)]
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        assert_loopback_only(processes)
        yield address, scheduler_file, tmp
    finally:
        for process in reversed(processes):
            stop(process)


def sweep_file(folder: Path, data: dict, name: str = "sweep.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


def cli(*args, tmp: Path, flush_seconds: str | None = None, **kwargs) -> subprocess.Popen:
    env = environment(tmp)
    if flush_seconds is not None:
        env["PHD_COSIM_SWEEP_FLUSH_SECONDS"] = flush_seconds
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def assert_same_table(a: dict, b: dict) -> None:
    assert list(a) == list(b)
    for name in a:
        if name in DETERMINISTIC:
            continue
        if a[name].dtype.kind == "f":
            assert np.array_equal(a[name], b[name], equal_nan=True), name  # bit for bit, NaN where NaN
            assert np.array_equal(a[name].view(np.int64), b[name].view(np.int64)), name
        else:
            assert a[name].tolist() == b[name].tolist(), name


@pytest.fixture(scope="module")
def loop40(tmp_path_factory):
    """The sweep file and its table from a serial run in this process (the reference)."""
    folder = tmp_path_factory.mktemp("loop40")
    path = sweep_file(folder, LOOP40)
    run_sweep(load_scenario(path), folder / "serial", serial=True, progress=False)
    return path, read_results(folder / "serial")


def test_a_cluster_sweep_equals_the_serial_run_bit_for_bit(cluster, loop40, tmp_path):
    address, _, tmp = cluster
    path, serial = loop40
    run = cli("sweep", path, "--out", tmp_path / "out", "--scheduler", address, tmp=tmp)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    table = read_results(tmp_path / "out")
    assert len(table["index"]) == 40 and table["index"].tolist() == list(range(40))
    assert set(table["status"]) == {"ok"}, table["error"]
    assert "on 2 workers" in out
    assert_same_table(table, serial)
    # the CSV holds the same numbers: shortest round-trip text
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert float(lines[7].split(",")[header.index("overshoot_pct")]) == serial["overshoot_pct"][6]
    # PD's overshoot grows with the inertia, PHD's much less (the paper's claim, as a sanity check of the rows)
    first = (serial["plant.sea_delay"] == serial["plant.sea_delay"][0])
    pd = serial["overshoot_pct"][first & (serial["controller"] == "PD")]
    assert pd[-1] > pd[1] + 20


@pytest.mark.gcc
def test_native_fmus_give_the_same_table_on_the_cluster_as_serially(cluster, tmp_path):
    address, _, tmp = cluster
    path = sweep_file(tmp_path, {**LOOP40, "fmus": "native"})
    run_sweep(load_scenario(path), tmp_path / "serial", serial=True, progress=False)
    run = cli("sweep", path, "--out", tmp_path / "out", "--scheduler", address, tmp=tmp)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert "of ArmPlant_native.fmu, PHDController_native.fmu on 2 workers" in out, out
    table = read_results(tmp_path / "out")
    assert set(table["status"]) == {"ok"}, table["error"]
    assert_same_table(table, read_results(tmp_path / "serial"))


def test_each_worker_process_extracts_each_fmu_once(cluster, loop40, tmp_path):
    from distributed import Client

    address, _, tmp = cluster

    def extracted():
        from cosim.master.fmi.files import _EXTRACTED
        return sorted(key[0] for key in _EXTRACTED)

    with Client(address) as client:
        before = client.run(extracted)
        run = cli("sweep", loop40[0], "--out", tmp_path / "out", "--scheduler", address, tmp=tmp)
        assert run.wait(300) == 0
        after = client.run(extracted)
    for worker, paths in after.items():
        new = set(paths) - set(before.get(worker, []))
        assert len(new) <= 2, paths  # 40 runs of two FMUs, each extracted once per worker process
    assert sum(len(set(p) - set(before.get(w, []))) for w, p in after.items()) >= 2


def test_a_killed_worker_has_its_runs_rerun_elsewhere(cluster, loop40, tmp_path):
    from distributed import Client

    address, scheduler_file, tmp = cluster
    extra = start_worker(scheduler_file, tmp, "doomed")
    try:
        with Client(address) as client:
            client.wait_for_workers(3, timeout=60)
            doomed = next(a for a, w in client.scheduler_info()["workers"].items() if w["name"] == "doomed")
            run = cli("sweep", loop40[0], "--out", tmp_path / "out", "--scheduler", address, tmp=tmp)
            deadline = time.monotonic() + 120
            while not client.processing().get(doomed) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert client.processing().get(doomed), "the doomed worker never got a task"
            os.killpg(extra.pid, signal.SIGKILL)  # the worker and its nanny, mid-task
            assert run.poll() is None, "the sweep ended before the worker was killed"
        out, err = run.communicate(timeout=300)
    finally:
        stop(extra)
    assert run.returncode == 0, err
    table = read_results(tmp_path / "out")
    assert table["index"].tolist() == list(range(40))
    assert set(table["status"]) == {"ok"}, table["error"]
    assert_same_table(table, loop40[1])


@pytest.fixture(scope="module")
def tiny_ssp(tmp_path_factory, status_fmu):
    """The C StatusFmu alone (y = u; fmi2Error from step fail_at on) as an SSP: a system that costs almost
    nothing to run."""
    folder = tmp_path_factory.mktemp("tiny")
    system = System(components=(Component("s", status_fmu.path, {"fail_at": 1000000, "status_at_fail": 3}),))
    write_ssp(system, folder / "tiny.ssp", name="tiny", stop_time=0.005)
    return folder


def tiny_sweep(folder: Path, parameters: dict, name: str = "tiny.yaml") -> Path:
    return sweep_file(folder, {
        "name": "tiny", "kind": "sweep", "system": "tiny.ssp", "step": {"input": "s.u"},
        "observe": {"response": "s.y"}, "simulation": {"stop_time": 0.005, "step": 0.001},
        "parameters": parameters, "metrics": ["final_error"], "expressions": {"y_final": "final(s.y)"}}, name)


def test_a_failing_run_records_its_error_and_the_sweep_goes_on(cluster, tiny_ssp, tmp_path):
    address, _, tmp = cluster
    path = tiny_sweep(tiny_ssp, {"zip": {"s.fail_at": [1000, 2, 1000, 1000], "step.target": [1.0, 2.0, 3.0, 4.0]}},
                      "failing.yaml")
    run = cli("sweep", path, "--out", tmp_path / "out", "--scheduler", address, tmp=tmp)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert "1 failed" in out
    table = read_results(tmp_path / "out")
    assert table["status"].tolist() == ["ok", "failed", "ok", "ok"]
    assert "fmi2DoStep" in table["error"][1] and "Error" in table["error"][1], table["error"][1]
    assert np.isnan(table["y_final"][1]) and table["error"][0] == ""
    assert table["y_final"][[0, 2, 3]].tolist() == [1.0, 3.0, 4.0]  # y = u: the step's target, exactly
    assert table["final_error"][[0, 2, 3]].tolist() == [0.0, 0.0, 0.0]
    csv = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert "fmi2DoStep" in csv[2] and ",failed," in csv[2]


def test_resume_finishes_an_interrupted_sweep_without_rerunning_done_runs(cluster, loop40, tmp_path):
    address, _, tmp = cluster
    out = tmp_path / "out"
    # a part file after every batch, so the signal lands after the first batch and before the last one
    run = cli("sweep", loop40[0], "--out", out, "--serial", tmp=tmp, flush_seconds="0")
    deadline = time.monotonic() + 120
    while not list((out / "parts").glob("part-*.npz")) and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.05)
    run.send_signal(signal.SIGINT)  # at a random point of a run, often inside the pythonfmu controller
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    done = sum(len(np.load(p)["index"]) for p in (out / "parts").glob("part-*.npz"))
    assert 0 < done < 40, done
    resumed = cli("sweep", loop40[0], "--out", out, "--resume", "--scheduler", address, tmp=tmp)
    text, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert f"{40 - done} run now, {done} already done" in text, text
    table = read_results(out)
    assert set(table["status"]) == {"ok"}, table["error"]  # the interrupted run was not recorded as failed
    assert_same_table(table, loop40[1])


def test_too_few_workers_on_a_reached_scheduler_is_said_so_and_nothing_is_written(cluster, tiny_ssp, tmp_path):
    address, _, tmp = cluster
    path = tiny_sweep(tiny_ssp, {"grid": {"step.target": [1.0, 2.0]}}, "five.yaml")
    env = {**environment(tmp), "PHD_COSIM_SWEEP_WAIT_SECONDS": "2"}
    run = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(tmp_path / "out"),
                            "--scheduler", address, "--workers", "5"], env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 1, err
    assert err.strip() == (f"phd-cosim sweep: --scheduler {address}: reached the dask scheduler, but 2 of the 5 "
                           "workers needed (--workers 5) joined within 2 s (PHD_COSIM_SWEEP_WAIT_SECONDS sets the "
                           "wait)"), err
    assert not (tmp_path / "out").exists()
    # the two it has are enough for --workers 2, through the variable instead of the option
    env["DASK_SCHEDULER_ADDRESS"] = address
    run = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(tmp_path / "out"),
                            "--workers", "2"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = run.communicate(timeout=120)
    assert run.returncode == 0 and "on 2 workers" in out, err
    assert read_results(tmp_path / "out")["y_final"].tolist() == [1.0, 2.0]


def test_a_worker_address_given_as_the_scheduler_is_told_apart_and_nothing_is_written(cluster, tiny_ssp, tmp_path):
    from distributed import Client

    address, _, tmp = cluster
    with Client(address, timeout="30s") as client:
        worker = sorted(client.scheduler_info()["workers"])[0]
    assert worker.startswith("tcp://127.0.0.1:") and worker != address
    path = tiny_sweep(tiny_ssp, {"grid": {"step.target": [1.0, 2.0]}}, "worker.yaml")
    run = cli("sweep", path, "--out", tmp_path / "out", "--scheduler", worker, tmp=tmp)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 1 and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"phd-cosim sweep: --scheduler {worker}: ") and "a dask worker's address" in err, err
    assert not (tmp_path / "out").exists()


def test_run_takes_a_sweep_file_and_runs_it_on_a_local_cluster(tiny_ssp, tmp_path):
    path = tiny_sweep(tiny_ssp, {"grid": {"step.target": [0.5, 1.5, 2.5]}}, "run.yaml")
    run = cli("run", path, "--out", tmp_path / "out", tmp=tmp_path)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert "on 2 workers" in out or "on 1 worker," in out, out
    assert read_results(tmp_path / "out")["y_final"].tolist() == [0.5, 1.5, 2.5]


def test_resume_refuses_a_folder_of_another_sweep(loop40, tiny_ssp, tmp_path):
    out = tmp_path / "out"
    path = tiny_sweep(tiny_ssp, {"grid": {"step.target": [1.0, 2.0]}}, "two.yaml")
    run = cli("sweep", path, "--out", out, "--serial", tmp=tmp_path)
    assert run.wait(120) == 0
    other = cli("sweep", loop40[0], "--out", out, "--resume", "--serial", tmp=tmp_path)
    _, err = other.communicate(timeout=120)
    assert other.returncode == 2 and "another sweep" in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.slow
def test_a_10k_run_sweep_keeps_the_client_memory_flat(cluster, tiny_ssp, tmp_path):
    import psutil

    address = cluster[0]
    spec = load_scenario(tiny_sweep(tiny_ssp, {"grid": {"step.target": {"linspace": {"from": 1.0, "to": 2.0,
                                                                                      "count": 10000}}}}))
    warm = load_scenario(tiny_sweep(tiny_ssp, {"grid": {"step.target": [1.0, 2.0, 3.0]}}, "warm.yaml"))
    run_sweep(warm, tmp_path / "warm", scheduler=address, progress=False)  # imports, client, first connection
    me = psutil.Process()
    baseline, peak, running = me.memory_info().rss, [0], [True]

    def sample():
        while running[0]:
            peak[0] = max(peak[0], me.memory_info().rss)
            time.sleep(0.05)

    sampler = threading.Thread(target=sample)
    sampler.start()
    try:
        summary = run_sweep(spec, tmp_path / "out", scheduler=address, progress=False)
    finally:
        running[0] = False
        sampler.join()
    growth = (peak[0] - baseline) / 2 ** 20
    assert growth < 50, f"client RSS grew {growth:.1f} MB"
    assert summary["runs"] == 10000 and summary["failed"] == 0
    assert len(list((tmp_path / "out" / "parts").glob("part-*.npz"))) >= 5  # streamed, not held to the end
    table = read_results(tmp_path / "out")
    assert np.array_equal(table["y_final"], np.linspace(1.0, 2.0, 10000))


def test_a_variable_the_fmu_does_not_have_is_refused_before_any_run(tiny_ssp, tmp_path):
    path = tiny_sweep(tiny_ssp, {"grid": {"s.fial_at": [1.0, 2.0]}}, "typo.yaml")
    run = cli("sweep", path, "--out", tmp_path / "out", "--serial", tmp=tmp_path)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 2, err
    assert err.strip() == (f"phd-cosim sweep: {path}: parameters.grid.s.fial_at: s has no variable 'fial_at'; "
                           "did you mean 'fail_at'?"), err
    assert not (tmp_path / "out").exists()  # refused before anything is extracted into --out
