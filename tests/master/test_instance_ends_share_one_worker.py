"""The end of a run's instances runs on one long-lived worker thread (not a thread per run), with the same bound
and the same stuck() report; a worker stuck in an FMU's end is replaced for later ends."""
from __future__ import annotations

import threading
import time

from cosim.master import instance_end


class Ending:
    """An instance whose free() records the thread it ran on, or blocks until `release` is set."""

    def __init__(self, name: str, release: threading.Event | None = None):
        self.name, self.release, self.freed, self.thread, self.ending = name, release, False, None, ""

    def free(self) -> None:
        self.thread = threading.current_thread()
        if self.release is not None:
            self.ending = "fmi2Terminate"
            self.release.wait(30)
        self.freed = True


def end_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "phd-cosim-end"]


def test_many_ends_run_on_one_thread_that_is_not_the_callers():
    before = len(end_threads())
    instances = [Ending(f"c{i}") for i in range(200)]
    for pair in zip(instances[::2], instances[1::2]):
        assert instance_end.end_instances(list(pair), seconds=5) == []
    assert all(i.freed for i in instances)
    assert len({i.thread for i in instances}) == 1
    assert instances[0].thread is not threading.current_thread()
    assert len(end_threads()) <= max(1, before)


def test_a_hung_end_is_reported_within_the_bound_and_later_ends_get_a_new_worker(monkeypatch):
    monkeypatch.setattr(instance_end, "_STUCK", [])  # the process's record: later commands in it would report it
    release = threading.Event()
    try:
        hung = Ending("hangs", release)
        started = time.perf_counter()
        said = instance_end.end_instances([hung], seconds=0.3)
        waited = time.perf_counter() - started
        assert said == ["component 'hangs' did not return from fmi2Terminate within 0.3 s "
                        f"({instance_end.ENV} sets the wait)"]
        assert said[0] in instance_end.stuck()
        assert 0.3 <= waited < 3.0
        later = Ending("later")
        assert instance_end.end_instances([later], seconds=5) == []  # not queued behind the stuck one
        assert later.freed and later.thread is not hung.thread
    finally:
        release.set()


def test_an_exception_in_one_end_does_not_stop_the_others_or_the_worker():
    class Raises(Ending):
        def free(self) -> None:
            super().free()
            raise RuntimeError("boom")

    first, second = Raises("a"), Ending("b")
    assert instance_end.end_instances([first, second], seconds=5) == []
    assert second.freed
    third = Ending("c")
    assert instance_end.end_instances([third], seconds=5) == [] and third.freed
    assert third.thread is second.thread


def test_the_native_twins_end_in_the_callers_thread_and_a_mix_on_the_worker():
    twins = [Ending("t1"), Ending("t2")]
    for twin in twins:
        twin.ends_promptly = True  # as FmuSlave says of this project's C twins
    assert instance_end.end_instances(twins, seconds=5) == []
    assert all(t.freed and t.thread is threading.current_thread() for t in twins)
    twin, other = Ending("t3"), Ending("other")
    twin.ends_promptly = True
    assert instance_end.end_instances([twin, other], seconds=5) == []
    assert twin.thread is other.thread is not threading.current_thread()  # one that may block: both bounded
