"""A third-party FMU (plain `pythonfmu build`) with 1100 outputs whose generated names hold `,`, `"`, CR, LF, `|`,
`$...$` mathtext, a leading `_` and non-ASCII, and a parameter that starts at NaN: `simulate` writes a CSV that
Python's csv module reads back with the FMU's names (checked against fmpy's model description, not our reader),
an .npz that reads back, `plot` draws it (mathtext is not parsed, `_` entries stay in the legend), `info` prints
no control character and `info --json` is strict JSON (NaN as null)."""
import csv
import json
import random

import numpy as np
import pytest
from fmpy import read_model_description

from tests.support.cli_run import cli
from tests.support.plain_fmus import build_plain_fmu

PIECES = [",", '"', "\r", "\n", "\r\n", "|", "$\\alpha$", "$\\frac{$", "é", "漢", " ", ";", "\\", "\t"]
N_OUTPUTS = 1100


def hostile_names(n: int, seed: int) -> list[str]:
    rng = random.Random(seed)
    names = []
    for i in range(n):
        middle = "".join(rng.choice(PIECES) + rng.choice("xy") for _ in range(rng.randint(1, 3)))
        names.append(("_" if i % 5 == 0 else "") + f"y{i}{middle}")
    return names


SCRIPT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

NAMES = {names!r}


class HostileNames(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t = 0.0
        self.p = float("nan")
        self.register_variable(Real("p", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        for i, name in enumerate(NAMES):
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        getter=lambda i=i: i + self.t))

    def do_step(self, current_time, step_size):
        self.t = current_time + step_size
        return True
'''


@pytest.fixture(scope="module")
def hostile_fmu(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile_names")
    tokens = [n.translate(TOKENS) for n in hostile_names(N_OUTPUTS, 25)]
    fmu = build_plain_fmu(folder, "hostile_names_fmu", SCRIPT.format(names=tokens))
    return hand_edit_model_description(fmu)


TOKENS = str.maketrans({"\n": "@LF@", "\r": "@CR@", "\t": "@TAB@"})
CHARACTER_REFERENCES = {b"@LF@": b"&#10;", b"@CR@": b"&#13;", b"@TAB@": b"&#9;"}


def hand_edit_model_description(fmu):
    """What pythonfmu cannot write: line breaks and tabs inside names as XML character references (a raw one in
    an attribute is read as a space), and start="NaN" (pythonfmu writes 'nan', which is no xs:double)."""
    import zipfile

    with zipfile.ZipFile(fmu) as archive:
        members = {info: archive.read(info) for info in archive.infolist()}
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for info, data in members.items():
            if info.filename == "modelDescription.xml":
                assert data.count(b'start="nan"') == 1
                data = data.replace(b'start="nan"', b'start="NaN"')
                for token, reference in CHARACTER_REFERENCES.items():
                    data = data.replace(token, reference)
            archive.writestr(info, data)
    return fmu


def test_the_fmu_declares_the_hostile_names(hostile_fmu):
    names = [v.name for v in read_model_description(str(hostile_fmu)).modelVariables if v.causality == "output"]
    assert names == hostile_names(N_OUTPUTS, 25)
    assert sum("," in n or "\n" in n or "\r" in n for n in names) > N_OUTPUTS // 3


@pytest.fixture(scope="module")
def results(hostile_fmu, tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile_results")
    out = {}
    for suffix in (".csv", ".npz"):
        done = cli("simulate", hostile_fmu, "--stop-time", "0.04", "--step", "0.01", "--out", folder / f"r{suffix}",
                   "--quiet")
        assert done.returncode == 0, done.stderr
        out[suffix] = folder / f"r{suffix}"
    return out


def expected_columns(fmu) -> list[str]:
    md = read_model_description(str(fmu))
    return ["time"] + [f"{md.coSimulation.modelIdentifier}.{v.name}" for v in md.modelVariables
                       if v.causality == "output"]


def test_csv_header_reads_back_as_the_fmus_names(hostile_fmu, results):
    with open(results[".csv"], newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == expected_columns(hostile_fmu)
    assert len(rows) == 1 + 5 and all(len(r) == len(rows[0]) for r in rows)
    assert [float(c) for c in rows[-1][1:4]] == pytest.approx([0.04, 1.04, 2.04])


def test_npz_with_1100_fields_reads_back(hostile_fmu, results):
    with np.load(results[".npz"], allow_pickle=False, max_header_size=10 ** 8) as data:
        result = data["result"]
    assert list(result.dtype.names) == expected_columns(hostile_fmu)
    done = cli("plot", results[".npz"], "--out", results[".npz"].with_suffix(".png"))
    assert done.returncode == 2 and "1100 lines to draw; a figure takes at most 200" in done.stderr, done.stderr
    from cosim.formats.plotting import plot_result

    some = result[list(result.dtype.names[:151])]  # time and 150 hostile names: within a figure's 200 lines
    plot_result(some, {}, results[".npz"].with_suffix(".png"), [])
    assert results[".npz"].with_suffix(".png").stat().st_size > 0


def test_plot_draws_mathtext_names_literally_and_keeps_underscore_entries(hostile_fmu, results):
    from cosim.formats.plotting import plot_result
    from cosim.formats.results import read_npz

    result, _ = read_npz(results[".npz"])
    names = [n for n in result.dtype.names[1:]][:12]
    figure = plot_result(result, {}, None, names)
    figure.savefig(results[".npz"].with_name("few.png"))  # mathtext from a name would raise here
    legend = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    assert len(legend) == len(names)  # no entry starting with `_` left out
    assert any(n.split(".", 1)[1].startswith("_") for n in names)

    from matplotlib.figure import Figure  # contrast: matplotlib itself drops `_` labels and parses `$`
    ax = Figure().subplots()
    ax.plot([0, 1], label="_hidden")
    ax.plot([0, 1], label="shown")
    assert [t.get_text() for t in ax.legend().get_texts()] == ["shown"]
    ax.set_title("$\\frac{$")
    with pytest.raises(ValueError):
        ax.figure.savefig(results[".npz"].with_name("broken.png"))


def test_info_prints_no_control_character_and_strict_json(hostile_fmu):
    done = cli("info", hostile_fmu)
    assert done.returncode == 0, done.stderr
    for line in done.stdout.splitlines():
        assert all(c.isprintable() or c == " " for c in line), repr(line)
    assert len(done.stdout.split("\n")) == len(done.stdout.splitlines()) + 1  # no CR or LS inside a line
    done = cli("info", hostile_fmu, "--json")
    assert done.returncode == 0, done.stderr

    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")

    data = json.loads(done.stdout, parse_constant=refuse)
    p = next(v for v in data["variables"] if v["name"] == "p")
    assert p["start"] is None  # NaN written as null
    assert [v["name"] for v in data["variables"] if v["causality"] == "output"] == hostile_names(N_OUTPUTS, 25)


def test_no_cli_module_prints_raw_error_text():
    """The class: every command's error line to the terminal goes through one_line (escaped), none prints raw
    text of an error."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "cosim" / "cli"
    raw = [f"{p.name}: {line.strip()}" for p in root.rglob("*.py") for line in p.read_text().splitlines()
           if "print(" in line and ".split())" in line]
    assert raw == [], raw
