"""cosim.sweep.local_cluster blocks SIGINT while the cluster starts, so that no worker process inherits a terminal
Ctrl-C; a SIGINT sent meanwhile is held back and arrives as that block ends. The cluster is closed then, its worker
processes gone, whoever called it (the benchmarks run it with Python's default handler: KeyboardInterrupt)."""
import contextlib

import psutil
import pytest

from cosim.sweep import local_cluster as module


def _children() -> set[int]:
    """This process's children but multiprocessing's resource tracker (started once, kept for the process)."""
    return {p.pid for p in psutil.Process().children(recursive=True)
            if "resource_tracker" not in " ".join(_cmdline(p))}


def _cmdline(process) -> list[str]:
    try:
        return process.cmdline()
    except psutil.Error:
        return []


def test_an_interrupt_arriving_as_the_start_ends_closes_the_cluster(monkeypatch):
    before = _children()
    started: set[int] = set()
    held_back = module.interrupts.children_start_deaf

    @contextlib.contextmanager
    def then_interrupted(signals):
        with held_back(signals):
            yield
        started.update(_children() - before)
        raise KeyboardInterrupt  # the SIGINT held back while the cluster started, delivered as the block ends

    monkeypatch.setattr(module.interrupts, "children_start_deaf", then_interrupted)
    try:
        with pytest.raises(KeyboardInterrupt):
            with module.local_cluster(1, dashboard=False):
                pytest.fail("the interrupt comes before the block")
        assert started, "no worker process had started: the check would pass vacuously"
        _, alive = psutil.wait_procs([psutil.Process(pid) for pid in started if psutil.pid_exists(pid)], timeout=30)
        assert not alive, f"worker processes left running: {[p.pid for p in alive]}"
    finally:
        for pid in started:  # a cluster left running (the failure above) is stopped by its PIDs
            with contextlib.suppress(psutil.Error):
                psutil.Process(pid).kill()
