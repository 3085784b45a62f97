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


def test_an_item_name_is_its_value_and_a_typo_gets_the_items_and_a_guess():
    """SSP files write Enumeration values by item name; `--set mode=Auto` may too."""
    assert coerce_start_value("c", mode(), "Auto") == 2
    with pytest.raises(StartValueError, match=r"^c\.mode = 'Autp' is not allowed; it is an Enumeration of the items "
                                              r"Off \(1\), Auto \(2\), Manual \(5\); did you mean 'Auto'\?$"):
        coerce_start_value("c", mode(), "Autp")


def test_set_text_goes_to_a_string_and_is_refused_by_a_number_by_name():
    from cosim.cli.set_option import parse_sets

    sets = parse_sets(["c.label=x<y&z", "c.k=abc"])["c"]
    label = ModelVariable(name="label", valueReference=2, type="String", causality="parameter", variability="fixed")
    k = ModelVariable(name="k", valueReference=3, type="Real", causality="parameter", variability="fixed")
    assert coerce_start_value("c", label, sets["label"]) == "x<y&z"
    with pytest.raises(StartValueError, match=r"^c\.k = 'abc' is not allowed; it is a Real and needs a finite number$"):
        coerce_start_value("c", k, sets["k"])
