"""Run a sweep: serially in this process, or on dask.distributed (a LocalCluster on 127.0.0.1 with one
single-threaded worker process per core by default, or an existing cluster by address). Batches are submitted in
a bounded window and their rows streamed to the output folder as they finish."""
from __future__ import annotations

import contextlib
import signal
import sys
import time
import uuid
from collections import Counter
from pathlib import Path

import numpy as np

from cosim.platform import interrupts
from cosim.sweep.batch_transfer import run_packed, unpack
from cosim.sweep.batching import MeasuredRunTime, batch_size, batches, estimated_run_seconds
from cosim.sweep.cluster import (STALL_VARIABLE, ClusterInputError, SweepStalledError, check_workers, connect,
                                 scheduler_address, stall_seconds)
from cosim.sweep.plan import SweepPlan, make_plan
from cosim.sweep.runner import run_batch
from cosim.sweep.store import ResultStore

RETRIES = 3  # a task whose worker died (or that raised) is rerun up to this many times elsewhere
ALONE_RETRIES = 1  # a single run blamed for worker deaths is run again this many times, alone on the cluster,
# before it is a failed row: dask blames every task assigned to a dying worker (a worker holds more than the one it
# runs), so a run queued beside the crashing one is blamed too; run alone, only its own crash can kill a worker


class SweepInterrupted(interrupts.Interrupted):
    """SIGINT or SIGTERM ended the sweep at a run boundary: `kept` of `runs` rows are in `out`, for --resume
    (a front end's `note` says how to continue)."""

    def __init__(self, signum: int, kept: int, runs: int, out):
        super().__init__(signum)
        self.kept, self.runs, self.out = kept, runs, out

    def __str__(self) -> str:
        name = signal.Signals(self.signum).name
        return (f"interrupted by {name}: {self.kept} of {self.runs} rows are kept in {self.out}"
                + (f"; {self.note}" if self.note else ""))


def manifest_of(spec: dict, plan: SweepPlan, files: dict, runs: int, columns: dict) -> dict:
    """What identifies the sweep's results (cosim.sweep.identity: everything a run depends on, hashed) and the
    columns every part file must have, with the kind of each (numpy dtype.kind)."""
    from cosim.sweep.identity import identity_hash, sweep_identity

    identity = sweep_identity(spec, plan, files, columns)
    metrics = list(plan.metrics) + list(plan.expressions)
    kinds = {"index": "i", **{name: np.asarray(columns[name]).dtype.kind for name in plan.parameter_names},
             **{name: "f" for name in metrics}, "status": "U", "error": "U", "wall_time_s": "f"}
    return {"name": plan.name, "source": spec["source"], "spec_hash": identity_hash(identity), "identity": identity,
            "runs": runs, "fmus": sorted(Path(path).name for path in files.values()),
            "parameters": list(plan.parameter_names), "metrics": metrics,
            "columns": ["index", *plan.parameter_names, *metrics, "status", "error", "wall_time_s"], "kinds": kinds}


def run_sweep(spec: dict, out, scheduler: str | None = None, workers: int | None = None, resume: bool = False,
              serial: bool = False, progress: bool = True, dashboard: bool = False, fmus: dict | None = None) -> dict:
    """Every run of a checked sweep spec into `out` (results.csv, results.npz, sweep.json, parts/); returns
    {'runs', 'failed', 'ran', 'skipped', 'seconds', 'batch_size', 'workers', 'out', 'fmus'}. fmus: the standard
    loop's {'controller', 'plant'} FMUs if chosen and built already (see plan.loop_fmus). The folder is held for
    the sweep's life (cosim.platform.folder_lock): a second sweep given it is refused (FolderInUseError, a
    ValueError) before it touches anything there."""
    from cosim.platform.folder_lock import hold_output_folder

    if serial:
        _check_serial(scheduler, workers, dashboard)
    with hold_output_folder(out, "sweep"):
        return _run_sweep_held(spec, Path(out), scheduler, workers, resume, serial, progress, dashboard, fmus)


def _run_sweep_held(spec: dict, out: Path, scheduler, workers, resume: bool, serial: bool, progress: bool,
                    dashboard: bool, fmus) -> dict:
    started = time.perf_counter()
    # the cluster first: an address that is wrong or unusable is reported before anything is written to `out`.
    # SIGINT / SIGTERM only set a flag from here on (never an exception inside dask or an FMU): the runs in
    # progress end, the sweep stops at the next run boundary and raises SweepInterrupted with the rows kept.
    with interrupts.stop_on_signals(), \
            contextlib.nullcontext() if serial else _client(scheduler, workers, dashboard) as client:
        plan, files, columns = make_plan(spec, out / "fmu", fmus, reuse=resume)
        runs = len(next(iter(columns.values())))
        store = ResultStore(out, manifest_of(spec, plan, files, runs, columns), resume, columns)
        todo = ~store.done() if resume else np.ones(runs, dtype=bool)
        steps = round(plan.stop_time / plan.step)
        run_seconds = estimated_run_seconds(steps, len(plan.system.components))
        ran = int(todo.sum())
        with _bar(ran, progress) as bar:
            try:
                if serial:
                    used = 1
                    size = _run_serially(plan, files, columns, todo, (run_seconds, spec.get("batch_size")), store,
                                         bar)
                else:
                    used = max(1, len(client.scheduler_info(n_workers=-1)["workers"]))
                    size = _run_on_dask(client, plan, files, columns, todo, used,
                                        (run_seconds, spec.get("batch_size")), spec.get("retries", RETRIES), store,
                                        bar)
            finally:
                store.flush()  # whatever finished is kept for --resume
        signum = interrupts.received()
        if signum is not None:  # raised inside the cluster's block: it is closed on the way out
            raise SweepInterrupted(signum, int(store.done().sum()), runs, out)
    summary = store.finish()
    return {**summary, "ran": ran, "skipped": runs - ran, "seconds": time.perf_counter() - started,
            "batch_size": size, "workers": used, "out": str(out), "fmus": store.manifest["fmus"]}


def _check_serial(scheduler, workers, dashboard) -> None:
    """--serial runs in this process: a cluster option with it is a contradiction, refused (ClusterInputError)."""
    given = [name for name, value in (("--scheduler", scheduler), ("--workers", workers),
                                      ("--dashboard", dashboard or None)) if value is not None]
    if given:
        raise ClusterInputError(f"--serial runs the sweep in this process, without dask: it cannot be combined "
                                f"with {' or '.join(given)}")


def _run_serially(plan, files, columns, todo, sizing, store, bar) -> int:
    """Batches in this process, sized as the cluster's tasks are (sizing: estimated seconds per run, fixed batch
    size or None; the measured run time once runs have finished: a batch's set-up is then a small share of it);
    returns the median runs per batch. SIGINT / SIGTERM (a flag, see run_sweep) stop the run in progress at its next
    macro step (a signal landing inside a pythonfmu FMU would otherwise turn into that run's fmi2Fatal) and end the
    loop with the finished runs kept. A second Ctrl-C within a second stops at once."""
    estimate, fixed = sizing
    per_run = MeasuredRunTime(estimate)
    sizes: list[int] = []

    def next_size(left: int) -> int:
        sizes.append(batch_size(left, 1, float(per_run), fixed))
        return sizes[-1]

    for first, stop in batches(todo, next_size):
        batch = run_batch(plan, files, first, _slice(columns, first, stop),
                          should_stop=lambda: interrupts.received() is not None)
        if batch is not None:
            per_run.add(batch["wall_time_s"])
            store.add(batch)
            bar.update(len(batch["index"]))
        if interrupts.received() is not None:
            break
    return int(np.median(sizes)) if sizes else 0


def _slice(columns: dict, first: int, stop: int) -> dict:
    return {name: column[first:stop] for name, column in columns.items()}


def _run_on_dask(client, plan, files, columns, todo, workers, sizing, retries, store, bar) -> int:
    """Submit batches in a window of a few per worker, stream finished ones into the store. sizing: (estimated
    seconds per run, fixed batch size or None); without a fixed size each batch is sized from the runs not yet
    submitted and the measured seconds per run (see batching); returns the median runs per batch. A task returns
    its rows packed (batch_transfer: status codes, the failed rows' errors), and the tasks finished by the time the
    client looks are fetched in one gather (_fetch). A batch that fails as a whole (a worker
    died on every retry) is split into single runs, and a single run that still fails is run again alone: the window
    drains, it runs with nothing else in flight (so no other run's crash can be put on it), and only if it fails then
    too does it become a row with its error. The plan and the FMUs' bytes reach the workers as the results of two tasks
    of this sweep (workers on other machines get the FMUs this way), fetched by each worker when it first needs them
    (once or twice per worker over a 400-run sweep, counted in its transfer log): when every worker holding them
    dies, the scheduler computes them again from its own copy. Scattered data would be lost for good there, and
    scattering to every worker does not keep the copies: the active memory manager drops all but one. When no task
    finishes for stall_seconds() (and 10 times the longest task in flight), SweepStalledError ends the sweep."""
    from distributed import as_completed

    payload = {key: Path(path).read_bytes() for key, path in files.items()}
    inputs: dict = {}
    tag = uuid.uuid4().hex  # keys of this sweep only: no other sweep, nor a worker's memory of one, shares them

    def share() -> None:
        import dask

        for name, data in (("plan", plan), ("files", payload)):
            if name not in inputs or inputs[name].status in ("error", "cancelled"):
                with dask.config.set({"distributed.admin.large-graph-warning-threshold": "4GiB"}):  # sent once
                    inputs[name] = client.submit(_input_of_the_sweep, data, pure=False,
                                                 key=f"sweep-{name}-{tag}-{time.time_ns()}")

    share()
    window = max(4, 3 * len(client.scheduler_info()["workers"]))
    estimate, fixed = sizing
    per_run = MeasuredRunTime(estimate)
    sizes: list[int] = []
    floor = stall_seconds()

    def next_size(left: int) -> int:
        sizes.append(batch_size(left, workers, float(per_run), fixed))
        return sizes[-1]

    pending = iter(batches(todo, next_size))
    ranges, lost, alone = {}, {}, {}
    suspects: list[int] = []  # single runs blamed for a worker death once, waiting to run again
    suspect = [None]          # (first, stop) of the suspect running now (at most one at a time)

    def submit(first: int, stop: int, tries: int):
        future = client.submit(run_packed, inputs["plan"], inputs["files"], first, _slice(columns, first, stop),
                               retries=tries, pure=False, key=f"sweep-runs-{first}-{stop}-{time.time_ns()}")
        ranges[future.key] = (first, stop, tries)
        return future

    running = as_completed([submit(*r, retries) for r in _take(pending, window)], with_results=False)
    progress_at = time.monotonic()
    while not running.is_empty():
        if interrupts.received() is not None:  # the tasks in flight are dropped with the cluster (or cancelled)
            client.cancel(list(running.futures))
            break
        if not running.has_ready():
            longest = max(((stop - first) * float(per_run) for first, stop, _ in ranges.values()), default=0.0)
            limit = max(floor, 10 * longest)
            if time.monotonic() - progress_at > limit:
                raise _stalled(client, store, limit)
            _wait_for_one(running, 0.05)
            continue
        ready = running.next_batch(block=False)  # every task finished by now, their rows fetched together
        progress_at = time.monotonic()
        fetching = time.perf_counter()
        fetched = _fetch(client, ready, floor)
        _CLIENT["fetch"] += time.perf_counter() - fetching
        for future in ready:
            first, stop, tries = ranges.pop(future.key)
            status, result, error, again = future.status, None, None, False
            try:
                if status == "finished":  # status codes and the failed rows' errors (batch_transfer)
                    result = unpack(fetched[future.key] if future.key in fetched else future.result(floor))
                elif status == "error":
                    error = future.exception(floor)
            except Exception:  # noqa: BLE001 - cancelled, forgotten or its worker gone meanwhile: lost (a fetch
                # from a worker that died after the task finished waits for it to be computed again: bounded)
                status = "lost"
            if result is not None:
                storing = time.perf_counter()
                per_run.add(result["wall_time_s"])
                store.add(result)
                bar.update(stop - first)
                _CLIENT["store"] += time.perf_counter() - storing
                _CLIENT["pack"] += float(fetched[future.key].get("pack_s", 0.0)) if future.key in fetched else 0.0
                _CLIENT["runs"] += stop - first
            elif (status != "error" or _inputs_failed(inputs, error)) and lost.get((first, stop), 0) < 3:
                # lost with its inputs, or failed because they did (a worker died computing them): not its own fault
                lost[(first, stop)] = lost.get((first, stop), 0) + 1
                share()
                running.add(submit(first, stop, tries))
                again = True
            elif stop - first > 1:
                for i in range(first, stop):
                    running.add(submit(i, i + 1, 0))
            elif type(error).__name__ == "KilledWorker" and alone.get(first, 0) < ALONE_RETRIES:
                alone[first] = alone.get(first, 0) + 1  # it may only have queued behind the run that kills workers:
                suspects.append(first)                  # try again, one suspect at a time
            else:
                error = error or RuntimeError(f"the workers running it died on every attempt (task {status}): a crash "
                                              "in an FMU?")
                store.add(_failed_row(plan, columns, first, error))
                bar.update(1)
            future.release()
            if suspect[0] == (first, stop) and not again:
                suspect[0] = None
            if suspects and suspect[0] is None and not ranges:  # alone on the cluster: a death now is its own
                index = suspects.pop(0)
                suspect[0] = (index, index + 1)
                running.add(submit(index, index + 1, 0))
            if not suspects and suspect[0] is None:  # no new work while a suspect waits for, or runs in, isolation
                for r in _take(pending, window - len(ranges)):
                    running.add(submit(*r, retries))
    return int(np.median(sizes)) if sizes else 0


_CLIENT: Counter = Counter()  # what the trip of the cluster's rows cost [s]: the workers' packing (pack), the
# client's fetching (fetch: the gathers) and storing (store: unpack excluded, buffer, part files); "runs" counts


def transfer_spent(clear: bool = False) -> dict[str, float]:
    """What moving this process's cluster sweeps' rows cost [s] (see _CLIENT); clear: start counting again."""
    spent = dict(_CLIENT)
    if clear:
        _CLIENT.clear()
    return spent


def _wait_for_one(running, seconds: float) -> None:
    """Until a task of `running` (distributed.as_completed) finishes, at most `seconds` [s]: woken by its
    thread_condition, which it notifies after queueing a finished task (a 20 ms sleep made every sweep wait up to
    that long for its last task, 5 % of a 2000-run sweep on 2 workers); a sleep where it has none."""
    condition = getattr(running, "thread_condition", None)
    if condition is None:
        time.sleep(0.02)
        return
    with condition:
        if not running.has_ready():
            condition.wait(timeout=seconds)


def _fetch(client, ready: list, seconds: float) -> dict:
    """{key: result} of the finished tasks among `ready`, fetched in one gather (from every worker holding one at
    once: one blocking round trip per group, not per task, so the client keeps up with many workers). Empty if
    any of them cannot be fetched within `seconds` (lost meanwhile: a worker that died after its task finished
    leaves the result to be computed again, and with no worker left a plain gather would wait for ever): each is
    then fetched, or found lost, on its own. Client.gather takes no time limit: its coroutine runs under one
    (Client.sync's callback_timeout)."""
    finished = [future for future in ready if future.status == "finished"]
    if len(finished) < 2:
        return {}
    try:
        values = client.sync(client._gather, finished, callback_timeout=seconds)
    except Exception:  # noqa: BLE001 - cancelled, lost or timed out meanwhile
        return {}
    return dict(zip([future.key for future in finished], values))


def _inputs_failed(inputs: dict, error) -> bool:
    """Whether a task's error is its inputs' (the plan's or the FMUs' task failed, e.g. KilledWorker for a worker
    that died while computing them again), not its own run's."""
    if any(future.status in ("error", "cancelled") for future in inputs.values()):
        return True
    return any(str(future.key) in str(error) for future in inputs.values())


def _input_of_the_sweep(data):
    """The plan or the FMUs' bytes as a task's result: a task the scheduler can run again when it is lost."""
    return data


def _stalled(client, store, limit: float):
    """The one-line error of a cluster that finished no task for `limit` seconds, with the rows kept so far."""
    store.flush()
    kept, runs = int(store.done().sum()), store.manifest["runs"]
    try:
        connected = len(client.scheduler_info(n_workers=-1)["workers"])
    except Exception:  # noqa: BLE001 - the scheduler itself may be gone
        connected = "?"
    return SweepStalledError(f"the dask cluster finished no task for {limit:g} s ({connected} workers connected): "
                             f"{kept} of {runs} rows are kept in {store.out}; --resume continues the sweep "
                             f"({STALL_VARIABLE} sets the wait)")


def _take(iterator, count: int) -> list:
    taken = []
    for item in iterator:
        taken.append(item)
        if len(taken) == count:
            break
    return taken


def _failed_row(plan: SweepPlan, columns: dict, index: int, error) -> dict:
    """The row of a run whose task could not complete (its worker process died on it)."""
    row = {"index": np.array([index], dtype=np.int64)}
    row.update({name: column[index:index + 1] for name, column in columns.items()})
    for name in list(plan.metrics) + list(plan.expressions):
        row[name] = np.array([np.nan])
    text = " ".join(f"{type(error).__name__}: {error}".split())
    row.update(status=np.array(["failed"], dtype=object), error=np.array([text], dtype=object),
               wall_time_s=np.array([np.nan]))
    return row


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int | None, dashboard: bool):
    """A dask Client: to `scheduler` (or DASK_SCHEDULER_ADDRESS; see cluster.connect: every stage bounded in time,
    `workers` = the workers to wait for), else to a local cluster (cosim.sweep.local_cluster) of `workers`."""
    from distributed import Client

    from cosim.sweep.local_cluster import dashboard_note, local_cluster

    found = scheduler_address(scheduler)
    check_workers(workers, remote=found is not None, dashboard=dashboard)
    if found:
        with connect(*found, workers) as client:
            yield client
        return
    with local_cluster(workers, dashboard) as cluster, Client(cluster) as client:  # on the cluster's event loop
        if dashboard:
            note = dashboard_note()
            print(f"dask dashboard: {client.dashboard_link}" + (f" ({note})" if note else ""), file=sys.stderr)
        yield client


def _bar(total: int, progress: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="run", leave=False, disable=not (progress and sys.stderr.isatty()))
