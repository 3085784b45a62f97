"""`info`'s columns line up on a terminal: wide (CJK) characters take two columns, combining marks none, and
control characters in names are shown escaped (never sent raw to the terminal)."""
from cosim.formats.inspect_files import columns

# name -> the terminal columns it takes (Unicode East Asian Width: W = 2; U+0301 combining acute = 0)
NAMES = {"angle": 5, "角度速度": 8, "e\u0301tat": 4, "ｑ": 2}


def test_the_second_column_starts_at_the_same_terminal_column_on_every_line():
    header, *rows = columns(["variable", "type", "description"], [[n, "Real", "d"] for n in NAMES])
    widest = max(max(NAMES.values()), len("variable"))
    for (name, width), line in zip(NAMES.items(), rows):
        assert line.startswith("  " + name + " " * (widest - width) + " Real"), (name, line)
    assert header.startswith("  variable" + " " * (widest - len("variable")) + " type")


def test_counting_characters_instead_of_columns_would_misalign():
    """The must-fail side: padding by len() puts 'Real' of the CJK row 4 columns to the right of the others."""
    widest = max(len(n) for n in NAMES)
    assert len("角度速度".ljust(widest)) != NAMES["角度速度"] + (widest - len("角度速度"))


def test_control_characters_are_shown_escaped():
    _, row = columns(["variable", "type", "description"], [["a\nb\x1b[31m", "Real", "tab\there"]])
    assert "\n" not in row and "\x1b" not in row and "\t" not in row
    assert row.startswith("  a\\nb\\x1b[31m Real") and row.endswith("tab\\there")
