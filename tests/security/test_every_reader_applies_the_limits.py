"""Every command reads an FMU, a result or a system file through the same hardened reader: `info`, `plot`, `ssp`
and `simulate` refuse the same hostile file in one line (exit 2), with memory bounded, and a model description
costs at most what the XML limits allow (size, element count, depth, no DOCTYPE) before fmpy builds anything.

The hostile files are made here: a pythonfmu FMU whose modelDescription.xml is replaced by a deflate stream of
500 MiB of `<x/>` elements (131 M elements; parsed whole, it takes gigabytes), nested 70 deep, with a billion-laughs
DOCTYPE, or with more elements than a lowered limit; a .npz result whose array claims 2 GB; a system file whose
aliases expand to 10^12 values. Each has a contrast that passes: the untouched FMU, a limit raised above the file."""
from __future__ import annotations

import json
import zipfile
import zlib

import pytest

from conftest import assert_refused, run_cli
from test_archive_limits_stop_zip_bombs import MB, measured, raw_zip, stored, zero_deflate
from tests.support.plain_fmus import build_plain_fmu

GAIN = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class ReaderLimitsGain(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.y, self.k = 0.0, 0.0, 2.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))

    def do_step(self, t, dt):
        self.y = self.k * self.u
        return True
"""


@pytest.fixture(scope="module")
def gain(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("reader_limits"), "reader_limits_gain", GAIN)


def members_of(fmu) -> dict:
    with zipfile.ZipFile(fmu) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def with_description(gain, path, text: bytes):
    """The FMU `gain` with its modelDescription.xml replaced by `text`."""
    members = members_of(gain)
    members["modelDescription.xml"] = text
    raw_zip(path, stored(members))
    return path


def description(gain) -> bytes:
    return members_of(gain)["modelDescription.xml"]


def repeated_deflate(head: bytes, block: bytes, count: int, tail: bytes) -> tuple[bytes, int, int]:
    """(raw deflate stream of head + block * count + tail, its CRC-32, its size): built from one compressed copy
    of the block (a full flush makes each copy independent)."""
    def flushed(data: bytes) -> bytes:
        compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
        return compressor.compress(data) + compressor.flush(zlib.Z_FULL_FLUSH)

    crc = zlib.crc32(head)
    for _ in range(count):
        crc = zlib.crc32(block, crc)
    crc = zlib.crc32(tail, crc)
    stream = flushed(head) + flushed(block) * count + flushed(tail) + zlib.compressobj(9, zlib.DEFLATED, -15).flush()
    return stream, crc, len(head) + len(block) * count + len(tail)


def element_bomb(gain, path, megabytes=500):
    """The FMU with a modelDescription.xml of `megabytes` MiB, nearly all `<x/>` elements in a vendor annotation."""
    text = description(gain)
    cut = text.index(b"<ModelVariables>")
    head = text[:cut] + b'<VendorAnnotations><Tool name="bomb">'
    tail = b"</Tool></VendorAnnotations>" + text[cut:]
    stream, crc, size = repeated_deflate(head, b"<x/>" * (MB // 4), megabytes, tail)
    members = members_of(gain)
    del members["modelDescription.xml"]
    raw_zip(path, stored(members) + [("modelDescription.xml", stream, crc, size, 8)])
    return path


COMMANDS = {  # how each command is handed the FMU (system file and CSV written beside it)
    "info": lambda fmu: ["info", fmu],
    "info --json": lambda fmu: ["info", fmu, "--json"],
    "simulate": lambda fmu: ["simulate", fmu, "--stop-time", "0.1", "--step", "0.05", "--out", "r.csv", "--quiet"],
    "info system": lambda fmu: ["info", system_file(fmu)],
    "ssp": lambda fmu: ["ssp", system_file(fmu), "--out", fmu.parent / "out.ssp"],
    "plot --units-from": lambda fmu: ["plot", result_csv(fmu), "--units-from", fmu, "--out", fmu.parent / "f.png"],
}


def system_file(fmu):
    path = fmu.parent / f"{fmu.stem}.system.yaml"
    path.write_text(f"components:\n  g: {{fmu: {fmu.name}}}\n")
    return path


def result_csv(fmu):
    path = fmu.parent / "result.csv"
    path.write_text("time,g.y\n0.0,1.0\n0.1,2.0\n")
    return path


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_model_description_bomb_is_refused_by_every_command_before_it_is_inflated(gain, tmp_path, command):
    fmu = element_bomb(gain, tmp_path / "bomb.fmu")
    assert fmu.stat().st_size < 2 * MB
    result, err = measured(*COMMANDS[command](fmu), cwd=tmp_path)
    assert_refused(result["code"], err, "bomb.fmu", "'modelDescription.xml'", "PHD_COSIM_ARCHIVE_MAX_RATIO")
    assert result["growth_mb"] < 100


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_untouched_fmu_passes_every_command(gain, tmp_path, command):
    fmu = tmp_path / "good.fmu"
    fmu.write_bytes(gain.read_bytes())
    result, err = measured(*COMMANDS[command](fmu), cwd=tmp_path)
    assert result["code"] == 0, err


def test_past_the_ratio_limit_the_xml_size_limit_refuses_before_reading(gain, tmp_path):
    fmu = element_bomb(gain, tmp_path / "bomb.fmu")
    result, err = measured("info", fmu, cwd=tmp_path, env={"PHD_COSIM_ARCHIVE_MAX_RATIO": "100000"})
    assert_refused(result["code"], err, "bomb.fmu", "modelDescription.xml", "524.3 MB of XML", "100.0 MB",
                   "PHD_COSIM_XML_MAX_MB")
    assert result["growth_mb"] < 100


def test_past_every_size_limit_the_element_count_stops_the_parse_in_bounded_memory(gain, tmp_path):
    """131 M elements; the count stops at the default limit of 10^6, holding one path of the tree, not the tree."""
    fmu = element_bomb(gain, tmp_path / "bomb.fmu")
    result, err = measured("info", fmu, cwd=tmp_path, env={"PHD_COSIM_ARCHIVE_MAX_RATIO": "100000",
                                                           "PHD_COSIM_XML_MAX_MB": "1000"})
    assert_refused(result["code"], err, "bomb.fmu", "more than 1000000 XML elements", "PHD_COSIM_XML_MAX_ELEMENTS")
    assert result["growth_mb"] < 100


def annotated(gain, inner: bytes) -> bytes:
    text = description(gain)
    cut = text.index(b"<ModelVariables>")
    return text[:cut] + b'<VendorAnnotations><Tool name="t">' + inner + b"</Tool></VendorAnnotations>" + text[cut:]


@pytest.mark.parametrize("depth, refused", [(70, True), (40, False)])
def test_elements_nested_deeper_than_the_limit_are_refused(gain, tmp_path, capsys, depth, refused):
    fmu = with_description(gain, tmp_path / "deep.fmu", annotated(gain, b"<a>" * depth + b"</a>" * depth))
    code, err = run_cli(capsys, "info", fmu)
    if refused:
        assert_refused(code, err, "deep.fmu", "nested more than 64 levels")
    else:
        assert code == 0, err


def test_a_doctype_with_entities_is_refused_before_anything_expands_it(gain, tmp_path, capsys):
    laughs = b'<!DOCTYPE fmiModelDescription [<!ENTITY a "aaaaaaaaaa">' + b"".join(
        b'<!ENTITY %c "%s">' % (98 + i, (b"&%c;" % (97 + i)) * 10) for i in range(9)) + b"]>"
    text = description(gain)
    body = text[text.index(b"<fmiModelDescription"):]
    fmu = with_description(gain, tmp_path / "laughs.fmu", b'<?xml version="1.0"?>\n' + laughs + b"\n" +
                           body.replace(b'modelName="', b'modelName="&j;', 1))
    code, err = run_cli(capsys, "info", fmu)
    assert_refused(code, err, "laughs.fmu", "DOCTYPE")


@pytest.mark.parametrize("limit, refused", [("10", True), ("5000", False)])
def test_the_element_limit_is_raised_by_its_variable(gain, tmp_path, capsys, monkeypatch, limit, refused):
    fmu = tmp_path / "plain.fmu"
    fmu.write_bytes(gain.read_bytes())
    monkeypatch.setenv("PHD_COSIM_XML_MAX_ELEMENTS", limit)
    code, err = run_cli(capsys, "info", fmu)
    if refused:
        assert_refused(code, err, "plain.fmu", "more than 10 XML elements")
    else:
        assert code == 0, err


@pytest.mark.parametrize("value", ["0", "-3", "lots", "1_0", "\u0661\u0660"])
def test_a_bad_xml_limit_variable_is_refused_in_one_line(gain, tmp_path, capsys, monkeypatch, value):
    monkeypatch.setenv("PHD_COSIM_XML_MAX_ELEMENTS", value)
    code, err = run_cli(capsys, "info", gain)
    assert_refused(code, err, "PHD_COSIM_XML_MAX_ELEMENTS", repr(value))


def test_a_results_npz_bomb_is_refused_by_plot(tmp_path):
    stream, crc = zero_deflate(2100)
    npz = tmp_path / "bomb.npz"
    raw_zip(npz, [("result.npy", stream, crc, 2100 * MB, 8), ("metadata.npy", b"x", zlib.crc32(b"x"), 1, 0)])
    result, err = measured("plot", npz, "--out", tmp_path / "f.png", cwd=tmp_path)
    assert_refused(result["code"], err, "bomb.npz", "'result.npy'", "PHD_COSIM_ARCHIVE_MAX_RATIO")
    assert result["growth_mb"] < 100


def test_a_system_file_alias_bomb_is_refused_by_every_reader_of_system_files(gain, tmp_path, capsys):
    (tmp_path / "g.fmu").write_bytes(gain.read_bytes())
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"] + [
        f"a{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, "
        f"*a{i - 1}, *a{i - 1}]" for i in range(1, 12)]
    system = tmp_path / "bomb.yaml"
    system.write_text("\n".join(lines) + "\ncomponents: {g: {fmu: g.fmu}}\n")
    for args in (["info", system], ["simulate", system, "--out", tmp_path / "r.csv"],
                 ["ssp", system, "--out", tmp_path / "x.ssp"]):
        result, err = measured(*args, cwd=tmp_path)
        assert_refused(result["code"], err, "bomb.yaml", "aliases")
        assert result["growth_mb"] < 100


def test_a_system_file_reads_yaml_1_2_numbers_as_the_scenario_files_do(gain, tmp_path, capsys):
    """`1e-3` is a number (YAML 1.2; PyYAML's 1.1 makes it text), an alias of a legitimate value still works."""
    (tmp_path / "g.fmu").write_bytes(gain.read_bytes())
    system = tmp_path / "system.yaml"
    system.write_text("components:\n  g: {fmu: g.fmu, start: &s {k: 1e-3}}\n  h: {fmu: g.fmu, start: *s}\n")
    from cosim.cli import main

    assert main(["info", str(system), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["parameterSets"] == {"g": {"k": 0.001}, "h": {"k": 0.001}}
    assert isinstance(info["parameterSets"]["g"]["k"], float)
    system.write_text("components:\n  g: {fmu: g.fmu, start: {k: '1e-3'}}\n")  # quoted: text, refused for a Real
    code, err = run_cli(capsys, "simulate", system, "--stop-time", "0.1", "--step", "0.05", "--out", tmp_path / "r.csv")
    assert_refused(code, err, "g.k", "'1e-3'")


def test_an_integer_too_long_to_read_is_refused_at_its_line(gain, tmp_path, capsys):
    (tmp_path / "g.fmu").write_bytes(gain.read_bytes())
    system = tmp_path / "system.yaml"
    system.write_text("components:\n  g: {fmu: g.fmu, start: {k: " + "9" * 5000 + "}}\n")
    code, err = run_cli(capsys, "info", system)
    assert_refused(code, err, "system.yaml", "line 2", "5000 characters")


@pytest.mark.parametrize("cell, problem", [("x" * 200_000, "field larger than field limit"),
                                           ("1\x00", "u.csv"), (None, "not UTF-8")],
                         ids=["a 200 kB cell", "a NUL byte", "not UTF-8"])
def test_a_csv_table_the_csv_module_cannot_read_is_one_line(gain, tmp_path, capsys, cell, problem):
    (tmp_path / "g.fmu").write_bytes(gain.read_bytes())
    table = tmp_path / "u.csv"
    if cell is None:
        table.write_bytes(b"time,g.u\n0,\xff\xfe\n")
    else:
        table.write_text(f"time,g.u\n0,{cell}\n1,2\n")
    for args in (["simulate", tmp_path / "g.fmu", "--input", table, "--out", tmp_path / "r.csv"],
                 ["plot", table, "--out", tmp_path / "f.png"]):
        code, err = run_cli(capsys, *args)
        assert_refused(code, err, "u.csv", problem)
    signals = tmp_path / "s.signals.yaml"
    signals.write_text("signals:\n  g.u: {kind: table, csv: u.csv}\n")
    code, err = run_cli(capsys, "simulate", tmp_path / "g.fmu", "--signals", signals, "--out", tmp_path / "r.csv")
    assert_refused(code, err, "u.csv", problem)


def test_a_readable_csv_table_is_read(gain, tmp_path, capsys):
    (tmp_path / "g.fmu").write_bytes(gain.read_bytes())
    table = tmp_path / "u.csv"
    table.write_text("time,u\n0,1.5\n1,1.5\n")
    code, err = run_cli(capsys, "simulate", tmp_path / "g.fmu", "--input", table, "--stop-time", "0.1", "--step",
                        "0.05", "--out", tmp_path / "r.csv", "--quiet")
    assert code == 0, err
    rows = (tmp_path / "r.csv").read_text().splitlines()
    assert rows[-1].split(",")[-1] == "3.0"  # y = k u = 2 * 1.5
