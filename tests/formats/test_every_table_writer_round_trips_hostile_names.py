"""Every table the tool writes reads back with the names it was given, however many columns and whatever the
names hold (`,`, `"`, CR, LF, CRLF, surrounding spaces, `|`, `$`, non-ASCII): the result CSV (read by Python's
csv module, independent of our reader, and by read_csv), the result .npz (1000+ fields: past numpy's default
10,000-byte .npy header limit), a sweep's results.csv, the input table cosim.simulate writes for an array. The
naive forms (a header joined with ',', np.load with its default limit) are shown to fail on the same names."""
import csv
import io
import random

import numpy as np
import pytest

from cosim.api import _input_file
from cosim.formats.csv_lines import csv_line
from cosim.formats.results import read_csv, read_npz, write_csv, write_npz
from cosim.sweep.store import ResultStore

PIECES = [",", '"', "\r", "\n", "\r\n", " ", "|", "$\\alpha$", "_", "é", "漢", "'", ";", "\t", "#", "=", "\\"]


def hostile_names(n: int, seed: int) -> list[str]:
    """n distinct `component.variable` names, most holding a CSV delimiter, a quote or a line break."""
    rng = random.Random(seed)
    names = []
    for i in range(n):
        middle = "".join(rng.choice(PIECES) + rng.choice("xy") for _ in range(rng.randint(0, 4)))
        edge = rng.choice(["", " ", "  "])
        names.append(f"{edge}c{i % 7}.v{i}{middle}{edge}")
    return names


def table(names: list[str], rows: int = 3) -> np.ndarray:
    dtype = [("time", np.float64)] + [(n, (np.float64, np.int32, np.bool_)[i % 3]) for i, n in enumerate(names)]
    out = np.zeros(rows, dtype=dtype)
    out["time"] = np.arange(rows) * 0.1
    for i, n in enumerate(names):
        out[n] = (np.arange(rows) + i) * (0.5 if i % 3 == 0 else 1) if i % 3 != 2 else (np.arange(rows) + i) % 2
    return out


def test_the_names_break_a_header_joined_with_commas():
    names = hostile_names(200, 0)
    parsed = next(csv.reader(io.StringIO(",".join(["time"] + names) + "\n", newline="")))
    assert parsed != ["time"] + names


@pytest.mark.parametrize("seed,columns", [(1, 1200), (2, 40)])
def test_result_csv_header_reads_back_with_the_csv_module_and_read_csv(tmp_path, seed, columns):
    names = hostile_names(columns, seed)
    result = table(names)
    path = write_csv(result, tmp_path / "r.csv")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time"] + names
    assert len(rows) == 1 + len(result) and all(len(r) == len(rows[0]) for r in rows)
    back = read_csv(path)
    assert back.dtype == result.dtype
    for n in result.dtype.names:
        np.testing.assert_array_equal(back[n], result[n])


@pytest.mark.filterwarnings("ignore:Stored array in format")
def test_the_names_break_numpys_default_npz_header_limit(tmp_path):
    result = table(hostile_names(1500, 3), rows=2)
    path = tmp_path / "r.npz"
    np.savez_compressed(path, result=result)
    with pytest.raises(ValueError, match="max_header_size"):
        with np.load(path, allow_pickle=False) as data:
            data["result"]


@pytest.mark.parametrize("columns", [1500, 20000])
def test_result_npz_with_many_fields_reads_back(tmp_path, columns):
    result = table(hostile_names(columns, 4), rows=2)
    path = write_npz(result, tmp_path / "r.npz", {"units": {"time": "s"}})
    back, metadata = read_npz(path)
    assert back.dtype == result.dtype and metadata == {"units": {"time": "s"}}
    assert back.tobytes() == result.tobytes()


def test_a_planted_huge_npz_header_is_still_refused(tmp_path, monkeypatch):
    """Past the archive limits (raised here: the repeated names compress well), numpy's header bound still holds."""
    from cosim.formats.results import NPZ_HEADER_LIMIT

    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_RATIO", "100000")

    names = [f"c.{'v' * 2000}{i}" for i in range(NPZ_HEADER_LIMIT // 2000 + 10)]  # a header over the limit
    import zipfile

    header = repr({"descr": [(n, "<f8") for n in names], "fortran_order": False, "shape": (0,)}).encode()
    header += b" " * (-(len(header) + 12 + 1) % 64) + b"\n"
    npy = b"\x93NUMPY\x03\x00" + len(header).to_bytes(4, "little") + header
    with zipfile.ZipFile(tmp_path / "big.npz", "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("result.npy", npy)
        archive.writestr("metadata.npy", b"")
    with pytest.raises(ValueError, match="max_header_size"):
        read_npz(tmp_path / "big.npz")


def test_sweep_results_csv_reads_back(tmp_path):
    """Texts that need quotes are quoted each time they come (the table quotes each distinct text once)."""
    names = ["index", "status", "error"] + [n.replace("/", "_") for n in hostile_names(30, 5)]
    manifest = {"spec_hash": "x", "runs": 7, "columns": names}
    store = ResultStore(tmp_path / "sweep", manifest, resume=False)
    batch = {"index": np.arange(7), "status": np.array(["ok", "failed", "failed", "ok", "failed", "failed", "ok"]),
             "error": np.array(["", 'ValueError: a,b "quoted"', 'ValueError: a,b "quoted"', "x\ty",
                                " lead,\nline", " lead,\nline", ""])}
    batch.update({n: np.arange(7) * 1.5 + i for i, n in enumerate(names[3:])})
    store.add(batch)
    store.finish()
    with open(tmp_path / "sweep" / "results.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == names
    assert [r[2] for r in rows[1:]] == list(batch["error"])
    assert all(len(r) == len(names) for r in rows)
    assert [float(r[3]) for r in rows[1:]] == list(batch[names[3]])


def test_the_input_table_cosim_simulate_writes_reads_back(tmp_path):
    names = hostile_names(25, 6)
    data = np.zeros(3, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    data["time"] = [0.0, 0.5, 1.0]
    for i, n in enumerate(names):
        data[n] = [i, i + 0.25, 1 / 3]
    path = _input_file(data, tmp_path)
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time"] + names
    assert [float(c) for c in rows[3]] == list(data[2].tolist())


def test_csv_line_quotes_exactly_what_needs_it():
    assert csv_line(["a", "b c", "d,e", 'f"g', "h\ni", " j", "k "]) == 'a,b c,"d,e","f""g","h\ni"," j","k "\n'
