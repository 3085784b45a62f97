"""FMI 2.0 (section 2.2.3): an Enumeration variable's min and max default to the smallest and largest item of its
type; a start value outside them is refused in one line, as for a declared range."""
import pytest
from fmpy.model_description import Item, ModelVariable, SimpleType

from cosim.master.start_values import StartValueError, coerce_start_value

MODE = SimpleType(name="Mode", type="Enumeration", items=[Item("Off", "1"), Item("Auto", "2"), Item("Manual", "5")])


def mode(**bounds) -> ModelVariable:
    return ModelVariable(name="mode", valueReference=1, type="Enumeration", causality="parameter",
                         variability="fixed", declaredType=MODE, **bounds)


@pytest.mark.parametrize("value", [1, 2, 5, 3])  # 3 is no item but lies within 1 .. 5, which FMI 2.0 allows
def test_values_between_the_first_and_last_item_are_taken(value):
    assert coerce_start_value("c", mode(), value) == value


@pytest.mark.parametrize("value", [0, 6, -1, 7])
def test_values_outside_the_items_are_refused_naming_the_range(value):
    with pytest.raises(StartValueError, match=rf"^c\.mode = {value} is outside its declared range 1 \.\. 5$"):
        coerce_start_value("c", mode(), value)


def test_a_declared_max_narrows_the_items_range():
    with pytest.raises(StartValueError, match=r"outside its declared range 1 \.\. 2$"):
        coerce_start_value("c", mode(max="2"), 5)
