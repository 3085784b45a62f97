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


def test_one_long_name_pads_no_other_row():
    """5000 short names and one of 20,000 characters: each row stays as wide as the short names need (the old
    layout padded all 5001 rows to 20,000 columns: 100 MB); the long name is whole once, on its own line."""
    from cosim.formats.inspect_files import COLUMN_MAX, columns

    long = "x" * 20_000
    rows = [[long, "0", "output"]] + [[f"y{i}", str(i + 1), "output"] for i in range(5000)]
    lines = columns(["variable", "vr", "causality"], rows, right={1})
    assert lines[1] == "  " + long  # whole, alone
    assert lines[2].startswith("  " + "x" * (len("variable") - 1) + "… ")  # cut to the widest other cell
    assert max(len(line) for line in lines[2:]) == len("  variable   vr  output") < COLUMN_MAX
    assert sum(map(len, lines)) < 20_000 + 5001 * 30
    short = columns(["variable", "vr", "causality"], [["a" * COLUMN_MAX, "0", "output"]], right={1})
    assert short[1].startswith("  " + "a" * COLUMN_MAX + " ")  # contrast: up to COLUMN_MAX a name widens its column
