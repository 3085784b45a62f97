"""Every exception of the package survives pickling (a process pool's and dask's way of sending a job's error to
the parent): the same type, message and attributes. An exception whose __init__ takes other arguments than its
args cannot be rebuilt by BaseException's pickling, and the parent then saw BrokenProcessPool (exit 1) instead of
the worker's SweepInterrupted (seen: `paper` interrupted while a sweep scenario ran in a worker)."""
import importlib
import inspect
import io
import pickle
import pkgutil

import numpy as np
import pytest

import cosim
from cosim.checks.runner import CheckRunError
from cosim.errors import TerminateRequest
from cosim.master.execution import PartialResultError, RunTimeout
from cosim.master.time_grid import TooManySteps
from cosim.platform.interrupts import Interrupted
from cosim.platform.tool_files import OutputWriteError
from cosim.sweep.engine import SweepInterrupted

EXAMPLES = [CheckRunError("no FMU", True), TerminateRequest("plant", 1.0, 0.5, "done"),
            PartialResultError("NaN", np.arange(3.0)), RunTimeout("late", np.arange(2.0)), TooManySteps("many", 1e12),
            Interrupted(2, np.arange(1.0), 1.5), OutputWriteError("/dev/full", OSError(28, "No space left on device")),
            SweepInterrupted(15, 3, 10, "/tmp/out")]


def own_init_exceptions() -> set[type]:
    """Every exception class of the package whose __init__ (its own or a package ancestor's) is not BaseException's."""
    found = set()
    for info in pkgutil.walk_packages(cosim.__path__, "cosim."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if inspect.isclass(value) and issubclass(value, BaseException) and value.__module__ == module.__name__ \
                    and any("__init__" in vars(k) for k in value.__mro__ if k.__module__.startswith("cosim")):
                found.add(value)
    return found


def same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b if not isinstance(a, BaseException) else str(a) == str(b)


def plain_dumps(value) -> bytes:
    """pickle.dumps without the reducers others registered with copyreg: importing dask.distributed installs tblib's
    for every exception class, which rebuilds any exception (this check then passed whatever ran before it)."""
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer)
    pickler.dispatch_table = {}
    pickler.dump(value)
    return buffer.getvalue()


def assert_round_trip(error: BaseException) -> None:
    again = pickle.loads(plain_dumps(error))
    assert type(again) is type(error) and str(again) == str(error)
    assert len(again.args) == len(error.args) and all(same(a, b) for a, b in zip(again.args, error.args))
    assert vars(again).keys() == vars(error).keys()
    assert all(same(vars(again)[k], v) for k, v in vars(error).items()), (vars(again), vars(error))


def test_every_exception_with_its_own_init_has_an_example():
    assert own_init_exceptions() <= {type(e) for e in EXAMPLES}


@pytest.mark.parametrize("error", EXAMPLES, ids=lambda e: type(e).__name__)
def test_pickled_and_back(error):
    error.note = "rows kept" if isinstance(error, Interrupted) else getattr(error, "note", None)
    assert_round_trip(error)


class Plain(RuntimeError):
    """As the package's exceptions were: an __init__ of other arguments, no PicklableError."""

    def __init__(self, component: str, t: float):
        super().__init__(f"{component} at {t}")
        self.component = component


def test_the_check_fails_without_the_mixin():
    with pytest.raises(TypeError):
        assert_round_trip(Plain("plant", 1.0))


def test_the_check_fails_without_the_mixin_after_dask_was_imported():
    import distributed  # noqa: F401 - installs tblib's exception reducers in this process

    with pytest.raises(TypeError):
        assert_round_trip(Plain("plant", 1.0))
