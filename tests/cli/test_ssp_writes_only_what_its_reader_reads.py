"""`phd-cosim ssp` writes an SSP its own reader and fmpy's read, or refuses in one line (exit 2, naming the system
file, the component and what is allowed) before it writes anything: generated component names and String start
values holding control characters, lone surrogates, line breaks, '/', '\\', surrounding spaces, and start values
for a connected input. The SystemStructure.ssd parses with lxml. The signals file beside the SSP is never written
through a symbolic link, and a stale one from an earlier export is removed."""
import json
import random
import zipfile

import pytest
import yaml
from fmpy.ssp.ssd import read_ssd
from lxml import etree

from cosim.formats.ssp import read_ssp
from tests.support.cli_run import cli
from tests.support.plain_fmus import build_plain_fmu

SCRIPT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String


class SspNames(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.k, self.label = 0.0, 2.0, "x"
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(String("label", causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output, getter=lambda: self.k * self.u))

    def do_step(self, current_time, step_size):
        return True
'''

BAD_NAMES = ["a/b", "a\\b", " lead", "trail ", "ctl\x01x", "esc\x1b[31m", "line\nbreak", "cr\rx", "sur\udc80x",
             "bidi\u202ex", "nel\x85x"]
GOOD_NAMES = ["plain", "with, comma", "quote\"d", "é漢", "pipe|x", "$math$", "_under", "amp&lt<"]


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("ssp_names"), "ssp_names_fmu", SCRIPT)


def system_file(folder, fmu, first: str, label: str = "text", connect_start: bool = False, record=True):
    data = {"components": {first: {"fmu": str(fmu), "start": {"k": 3.0, "label": label}},
                           "second": {"fmu": str(fmu), "start": {"u": 1.0} if connect_start else {}}},
            "connections": [{"from": f"{first}.y", "to": "second.u"}],
            "experiment": {"stop_time": 0.1}}
    if record:  # the record and the step go to the signals file beside the SSP
        data["record"] = [f"{first}.y", "second.y"]
        data["experiment"]["step"] = 0.05
    path = folder / f"system{random.Random(ascii(first)).randrange(10 ** 6)}.yaml"
    # JSON is YAML: every character is written as an escape, so any name reaches the system file
    path.write_text(json.dumps(data, ensure_ascii=True))
    return path


def assert_readable(ssp, tmp_path, names):
    with zipfile.ZipFile(ssp) as archive:
        ssd = archive.read("SystemStructure.ssd")
        ssvs = [archive.read(n) for n in archive.namelist() if n.endswith(".ssv")]
    root = etree.fromstring(ssd, etree.XMLParser(recover=False))
    for ssv in ssvs:
        etree.fromstring(ssv, etree.XMLParser(recover=False))
    assert [c.get("name") for c in root.iter("{*}Component")] == names
    assert [c.name for c in read_ssd(str(ssp)).system.elements] == names  # fmpy's reader
    system = read_ssp(ssp, tmp_path / "fmus")  # ours
    assert [c.name for c in system.components] == names
    return system


@pytest.mark.parametrize("name", BAD_NAMES)
def test_a_name_the_reader_refuses_is_refused_before_writing(fmu, tmp_path, name):
    path = system_file(tmp_path, fmu, name)
    done = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stderr.count("\n") == 1 and str(path) in done.stderr, done.stderr
    assert all(c.isprintable() for c in done.stderr.rstrip("\n")), repr(done.stderr)
    assert not (tmp_path / "x.ssp").exists() and not (tmp_path / "x.signals.yaml").exists()


@pytest.mark.parametrize("name", GOOD_NAMES)
def test_a_name_the_reader_takes_round_trips(fmu, tmp_path, name):
    path = system_file(tmp_path, fmu, name, label="tab\tand\nline, \"quoted\" é")
    done = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert done.returncode == 0, done.stderr
    system = assert_readable(tmp_path / "x.ssp", tmp_path, [name, "second"])
    assert system.components[0].start_values == {"k": 3.0, "label": "tab\tand\nline, \"quoted\" é"}
    assert yaml.safe_load((tmp_path / "x.signals.yaml").read_text())["record"] == [f"{name}.y", "second.y"]


@pytest.mark.parametrize("label", ["bell\x07", "nul\x00x", "sur\ud800x", "\uffff"])
def test_a_string_value_xml_cannot_hold_is_refused(fmu, tmp_path, label):
    path = system_file(tmp_path, fmu, "first", label=label)
    done = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert done.returncode == 2 and "label" in done.stderr and "XML" in done.stderr, done.stderr
    assert done.stderr.count("\n") == 1 and not (tmp_path / "x.ssp").exists()


def test_a_start_value_for_a_connected_input_is_refused_as_the_reader_would(fmu, tmp_path):
    path = system_file(tmp_path, fmu, "first", connect_start=True)
    done = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert done.returncode == 2 and "second.u" in done.stderr and "connected" in done.stderr, done.stderr
    assert not (tmp_path / "x.ssp").exists()


def test_the_signals_file_is_never_written_through_a_symbolic_link(fmu, tmp_path):
    target = tmp_path / "elsewhere.txt"
    target.write_text("keep me\n")
    (tmp_path / "x.signals.yaml").symlink_to(target)
    done = cli("ssp", system_file(tmp_path, fmu, "first"), "--out", tmp_path / "x.ssp")
    assert done.returncode == 2 and "symbolic link" in done.stderr and done.stderr.count("\n") == 1, done.stderr
    assert target.read_text() == "keep me\n" and not (tmp_path / "x.ssp").exists()
    (tmp_path / "x.signals.yaml").unlink()  # contrast: without the link the same export writes the file
    done = cli("ssp", system_file(tmp_path, fmu, "first"), "--out", tmp_path / "x.ssp")
    assert done.returncode == 0 and (tmp_path / "x.signals.yaml").is_file() and target.read_text() == "keep me\n"


def test_a_stale_signals_file_of_an_earlier_export_is_removed(fmu, tmp_path):
    assert cli("ssp", system_file(tmp_path, fmu, "first"), "--out", tmp_path / "x.ssp").returncode == 0
    assert (tmp_path / "x.signals.yaml").is_file()
    other = tmp_path / "mine.signals.yaml"  # a file of the user's own is never removed
    other.write_text("signals: {}\n")
    done = cli("ssp", system_file(tmp_path, fmu, "first", record=False), "--out", tmp_path / "x.ssp")
    assert done.returncode == 0, done.stderr
    assert not (tmp_path / "x.signals.yaml").exists() and other.is_file()


@pytest.mark.parametrize("change,words", [
    ({"gain": float("inf")}, "gain = inf"), ({"offset": float("nan")}, "offset = nan"),
    ({"k": float("inf")}, "start value of k = inf"), ({"u": 1.0}, "driven by a connection"),
    ({"stop": float("inf")}, "stop time = inf")])
def test_write_ssp_from_python_refuses_what_the_reader_refuses(fmu, tmp_path, change, words):
    from cosim.formats.ssp import write_ssp
    from cosim.master.system import Component, Connection, System

    first = Component("first", fmu, {"k": change.get("k", 3.0)})
    second = Component("second", fmu, {"u": change["u"]} if "u" in change else {})
    link = Connection("first.y", "second.u", change.get("gain", 1.0), change.get("offset", 0.0))
    with pytest.raises(ValueError, match=words):
        write_ssp(System(components=(first, second), connections=(link,)), tmp_path / "x.ssp",
                  stop_time=change.get("stop", 1.0))
    assert not (tmp_path / "x.ssp").exists()
    write_ssp(System(components=(Component("first", fmu, {"k": 3.0}), Component("second", fmu)),
                     connections=(Connection("first.y", "second.u", 2.0, 0.5),)), tmp_path / "ok.ssp", stop_time=1.0)
    assert_readable(tmp_path / "ok.ssp", tmp_path, ["first", "second"])  # contrast: finite values are written
