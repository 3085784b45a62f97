"""The plumbing's exception guards (fmu_src/fmi2_plumbing.py survives_exceptions): the per-step entry points get
fixed-argument guards (cheaper than (self, *args)); every guard still takes exactly pythonfmu's arguments and, when
an exception escapes, gives pythonfmu one more reference to the class, the slave and its log queue (no more)."""
import inspect
import sys

import pytest
from pythonfmu import Fmi2Slave

from fmu_src.fmi2_plumbing import ENTRY_POINTS, survives_exceptions


@survives_exceptions
class Toy(Fmi2Slave):
    def do_step(self, current_time, step_size):
        if step_size < 0.0:
            raise ValueError("negative step")
        return True

    def get_real(self, vrs):
        if vrs:
            raise TypeError("no Reals")
        return []


def parameters(function):
    return list(inspect.signature(function, follow_wrapped=False).parameters)


@pytest.mark.parametrize("name", ENTRY_POINTS)
def test_every_guard_takes_pythonfmus_arguments(name):
    guard = getattr(Toy, name)
    assert guard.__wrapped__ is not None  # guarded
    expected = parameters(getattr(Fmi2Slave, name))
    if parameters(guard) != ["self", "args"]:  # the fixed-argument guards: the same names as pythonfmu's
        assert parameters(guard) == expected


def test_the_per_step_guards_have_fixed_arguments():
    for name in ("do_step", "get_real", "set_real", "get_integer", "set_integer"):
        assert "args" not in parameters(getattr(Toy, name)), name
    assert parameters(Toy.terminate) == ["self", "args"]  # called once a run: the general guard


def references(slave):
    return sys.getrefcount(type(slave)), sys.getrefcount(slave), sys.getrefcount(slave.log_queue)


@pytest.mark.parametrize("call", [lambda s: s.do_step(0.0, -1.0), lambda s: s.get_real([3])])
def test_an_escaping_exception_adds_one_reference_each(call):
    slave = Toy(instance_name="toy")
    before = references(slave)
    with pytest.raises((ValueError, TypeError)):
        call(slave)
    assert [after - b for after, b in zip(references(slave), before)] == [1, 1, 1]


def test_calls_that_return_and_the_unguarded_method_add_none():
    """Must not count: a returning call, and the same exception raised by the method without its guard."""
    slave = Toy(instance_name="toy")
    before = references(slave)
    assert slave.do_step(0.0, 1e-3) is True and slave.get_real([]) == []
    with pytest.raises(ValueError):
        Toy.do_step.__wrapped__(slave, 0.0, -1.0)
    assert references(slave) == before
