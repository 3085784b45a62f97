"""Input files are regular files (or pipes) read in bounded chunks: a link to /dev/zero, a folder or an endless
pipe is refused in one line saying what it is (it was "does not exist", or MemoryError after reading gigabytes);
YAML is bounded by PHD_COSIM_YAML_MAX_MB (16 MB), CSV by PHD_COSIM_CSV_MAX_MB (256 MB). An .npz whose header
declares more rows than its bytes hold, or whose metadata JSON nests 100,000 deep, is refused before numpy
allocates or the parser recurses (it was MemoryError / RecursionError, exit 1)."""
from __future__ import annotations

import io
import json
import os
import threading
import zipfile

import numpy as np
import pytest

from tests.support.bad_input import refused
from cosim.cli import main
from cosim.formats.results import read_npz, write_npz
from cosim.formats.yaml_files import load_yaml_file
from cosim.platform.bounded_read import read_bounded_bytes
from cosim.platform.csv_rows import read_csv_rows
from cosim.platform.json_text import json_depth, loads_json


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    path = tmp_path_factory.mktemp("loop") / "loop.ssp"
    assert main(["export-ssp", "--out", str(path), "--stop-time", "0.01"]) == 0
    return path


def _zero_link(folder, name):
    link = folder / name
    link.symlink_to("/dev/zero")
    return link


@pytest.mark.parametrize("command,name", [
    (["simulate", "{f}", "--out", "{t}/r.csv"], "z.yaml"), (["check", "{f}"], "z.yaml"),
    (["sweep", "{f}", "--out", "{t}/o", "--serial"], "z.yaml"), (["run", "{f}", "--out", "{t}/o"], "z.yaml"),
    (["plot", "{f}"], "z.npz"), (["plot", "{f}"], "z.csv"), (["info", "{f}"], "z.fmu"), (["info", "{f}"], "z.ssp"),
])
def test_a_link_to_a_device_is_refused_saying_what_it_is(tmp_path, capsys, command, name):
    link = _zero_link(tmp_path, name)
    argv = [a.format(f=link, t=tmp_path) for a in command]
    refused(capsys, argv, str(link), "character device (/dev/zero)")


@pytest.mark.parametrize("option", ["--signals", "--input"])
def test_signals_and_input_tables_from_a_device_are_refused(loop, tmp_path, capsys, option):
    link = _zero_link(tmp_path, "z.yaml" if option == "--signals" else "z.csv")
    for source in (link, "/dev/zero"):
        refused(capsys, ["simulate", loop, option, source, "--out", tmp_path / "r.csv"], str(source),
                "character device")


def test_a_folder_named_as_a_file_is_said_to_be_one(tmp_path, capsys):
    folder = tmp_path / "adir.fmu"
    folder.mkdir()
    refused(capsys, ["info", folder], str(folder), "is a folder")


def test_a_link_to_a_regular_file_is_still_read(tmp_path):
    target = tmp_path / "real.yaml"
    target.write_text("k: 1\n")
    (tmp_path / "link.yaml").symlink_to(target)
    assert load_yaml_file(tmp_path / "link.yaml") == {"k": 1}


def test_the_yaml_size_limit_refuses_a_larger_file_and_reads_a_smaller_one(tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_text("k: [" + "1, " * 1000 + "1]\n")  # 3006 bytes
    monkeypatch.setenv("PHD_COSIM_YAML_MAX_MB", "0.003")
    with pytest.raises(ValueError, match="more than 0.003 MB.*PHD_COSIM_YAML_MAX_MB"):
        load_yaml_file(path)
    monkeypatch.setenv("PHD_COSIM_YAML_MAX_MB", "0.004")
    assert len(load_yaml_file(path)["k"]) == 1001


def test_the_csv_size_limit_refuses_a_larger_file_and_reads_a_smaller_one(tmp_path, monkeypatch):
    path = tmp_path / "t.csv"
    path.write_text("time,x\n" + "0.0,1.0\n" * 500)  # 4007 bytes
    monkeypatch.setenv("PHD_COSIM_CSV_MAX_MB", "0.004")
    with pytest.raises(ValueError, match="PHD_COSIM_CSV_MAX_MB"):
        read_csv_rows(path)
    monkeypatch.setenv("PHD_COSIM_CSV_MAX_MB", "0.005")
    assert len(read_csv_rows(path)) == 501


def test_an_endless_pipe_stops_at_the_limit():
    read, write = os.pipe()
    stop = threading.Event()

    def feed():
        try:
            while not stop.is_set():
                os.write(write, b"a" * 4096)
        except OSError:  # the reader closed its end
            pass
        finally:
            os.close(write)

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    try:
        with pytest.raises(ValueError, match="more than 0.1 MB"):
            read_bounded_bytes(f"/dev/fd/{read}", 100_000, "pipe")
    finally:
        stop.set()
        os.close(read)
        writer.join(timeout=5)


def _npy(shape, dtype, data: bytes) -> bytes:
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, {"shape": shape, "fortran_order": False,
                                               "descr": np.lib.format.dtype_to_descr(np.dtype(dtype))})
    return out.getvalue() + data


def _npz(path, members: dict) -> None:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            z.writestr(f"{name}.npy", data)


DTYPE = [("time", "<f8"), ("a.x", "<f8")]
META = _npy((), "<U2", "{}".encode("utf-32-le"))


def test_an_npz_declaring_more_rows_than_it_holds_is_refused(tmp_path, capsys):
    path = tmp_path / "huge.npz"
    _npz(path, {"result": _npy((10 ** 10,), DTYPE, bytes(1000)), "metadata": META})
    with pytest.raises(ValueError, match=r"declares shape \(10000000000,\).*holds 1000 bytes"):
        read_npz(path)
    refused(capsys, ["plot", path, "--out", tmp_path / "p.png"], str(path), "declares shape")


def test_an_npz_whose_rows_fit_its_bytes_is_read(tmp_path):
    path = tmp_path / "fits.npz"
    _npz(path, {"result": _npy((2,), DTYPE, np.array([(0.0, 1.0), (1.0, 2.0)], DTYPE).tobytes()),
                "metadata": META})
    result, metadata = read_npz(path)
    assert list(result["a.x"]) == [1.0, 2.0] and metadata == {}


def test_npz_metadata_nested_too_deep_is_refused_and_normal_metadata_reads(tmp_path, capsys):
    result = np.zeros(3, DTYPE)
    deep = tmp_path / "meta.npz"
    text = "[" * 100_000 + "]" * 100_000
    with zipfile.ZipFile(deep, "w") as z:
        z.writestr("result.npy", _npy((3,), DTYPE, result.tobytes()))
        z.writestr("metadata.npy", _npy((), f"<U{len(text)}", text.encode("utf-32-le")))
    refused(capsys, ["plot", deep, "--out", tmp_path / "p.png"], str(deep), "nested more than 64 levels")
    normal = write_npz(result, tmp_path / "ok.npz", {"units": {"a.x": "m"}, "discrete": []})
    assert read_npz(normal)[1] == {"units": {"a.x": "m"}, "discrete": []}


def test_json_depth_counts_brackets_outside_strings():
    assert json_depth('{"a": [1, {"b": "[[[[{{"}]}') == 3
    assert json_depth("[]") == 1 and json_depth('"x"') == 0
    assert loads_json('["\\"[["]', "t") == ['"[[']
    with pytest.raises(ValueError, match="t: JSON nested more than 2"):
        loads_json(json.dumps([[[1]]]), "t", max_depth=2)


@pytest.mark.parametrize("fmu,words", [('""', "components.a.fmu: is empty"), ("adir.fmu", "adir.fmu is a folder"),
                                       ("/dev/null", "/dev/null is a character device")])
def test_a_system_files_fmu_that_is_no_file_says_what_it_is(tmp_path, capsys, fmu, words):
    (tmp_path / "adir.fmu").mkdir()
    system = tmp_path / "s.yaml"
    system.write_text(f"components:\n  a:\n    fmu: {fmu}\nexperiment: {{stop_time: 1.0, step: 0.1}}\n")
    refused(capsys, ["simulate", system, "--out", tmp_path / "r.csv"], str(system), words)
