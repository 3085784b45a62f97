"""The client fetches the rows of every task finished by the time it looks in one gather (from all their workers
at once), not one blocking round trip per task; a task that is not finished (cancelled, lost) is left to the
engine's per-task path, which finds it lost and submits it again. A gather that does not come back (a result
lost with its worker, to be computed again where no worker is left) is given up after the time limit."""
import asyncio
import time

import pytest

from cosim.sweep.engine import _fetch


@pytest.fixture
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,  # in this process, inproc:// only
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        yield client


def test_finished_tasks_come_back_in_one_gather(client):
    from distributed import wait

    futures = client.map(lambda x: {"x": x * 10}, range(5), pure=False)
    wait(futures, timeout=60)
    gathers = []
    original = client._gather
    client._gather = lambda fs, *a, **k: gathers.append(len(fs)) or original(fs, *a, **k)
    fetched = _fetch(client, futures, 30.0)
    assert fetched == {f.key: {"x": 10 * i} for i, f in enumerate(futures)}
    assert gathers == [5]  # one round trip for the five


def test_a_task_that_is_not_finished_is_left_to_the_per_task_path(client):
    from distributed import wait

    futures = client.map(lambda x: x, range(3), pure=False)
    wait(futures, timeout=60)
    assert len(_fetch(client, futures, 30.0)) == 3  # the same group fetches while every one is there
    client.cancel(futures[1:2])
    deadline = time.monotonic() + 60
    while futures[1].status != "cancelled" and time.monotonic() < deadline:
        time.sleep(0.01)
    fetched = _fetch(client, futures, 30.0)  # the cancelled one is left to the per-task path (found lost there)
    assert fetched == {futures[0].key: 0, futures[2].key: 2}


def test_a_single_finished_task_is_left_to_its_own_fetch(client):
    from distributed import wait

    futures = client.map(lambda x: x, range(2), pure=False)
    wait(futures, timeout=60)
    assert _fetch(client, futures[:1], 30.0) == {}


def test_a_gather_that_does_not_come_back_is_given_up_after_the_limit(client):
    from distributed import wait

    futures = client.map(lambda x: x, range(3), pure=False)
    wait(futures, timeout=60)

    async def never(*args, **kwargs):  # what a gather of a result lost with the last worker does
        await asyncio.sleep(3600)

    client._gather = never
    started = time.monotonic()
    assert _fetch(client, futures, 0.5) == {}
    assert time.monotonic() - started < 10
