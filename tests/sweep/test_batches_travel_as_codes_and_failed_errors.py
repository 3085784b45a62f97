"""A batch travels from a dask worker to the client as plain arrays (status codes, the failed rows' error texts):
unpacked, it is the batch the worker ran, and the result store writes the same results.csv and results.npz from
it, byte for byte, as from the batch itself."""
import pickle

import numpy as np
import pytest

from cosim.sweep.batch_transfer import pack, unpack
from cosim.sweep.store import ResultStore, read_results

COLUMNS = ["index", "plant.J", "controller", "overshoot_pct", "status", "error", "wall_time_s"]
KINDS = {"index": "i", "plant.J": "f", "controller": "U", "overshoot_pct": "f", "status": "U", "error": "U",
         "wall_time_s": "f"}


def batch(first: int, statuses: list[str], errors: list[str]) -> dict:
    """Columns as cosim.sweep.runner.run_batch returns them: status and error as object arrays."""
    n = len(statuses)
    return {"index": np.arange(first, first + n, dtype=np.int64),
            "plant.J": np.linspace(0.1, 2.0, n) + first, "controller": np.array(["PHD", "PD"] * n)[:n],
            "overshoot_pct": np.where(np.array(statuses) == "ok", np.arange(n) * 1.5, np.nan),
            "status": np.array(statuses, dtype=object), "error": np.array(errors, dtype=object),
            "wall_time_s": np.full(n, 1e-3)}


BATCHES = [batch(0, ["ok", "failed", "ok"], ["", "FMUError: fmi2DoStep returned fmi2Error at t = 0.25 s; é", ""]),
           batch(3, ["ok", "ok"], ["", ""]),
           batch(5, ["failed", "failed"], ["RuntimeError: a crash in an FMU?", ""])]  # a failed row, no text


def test_unpacking_gives_the_batch_back_value_for_value():
    failed = 0
    for original in BATCHES:
        back = unpack(pack(original))
        assert list(back) == list(original)  # the columns' order too
        for name, column in original.items():
            if column.dtype == object:
                assert back[name].dtype.kind == "U" and back[name].tolist() == column.tolist(), name
                assert back[name].dtype == column.astype(str).dtype, name  # as wide as str() makes it
            else:
                assert back[name].dtype == column.dtype
                assert np.array_equal(back[name].view(np.uint8), column.view(np.uint8)), name  # bit for bit
        failed += back["status"].tolist().count("failed")
    assert failed == 3  # the check above saw failed rows, with and without a text


def test_a_packed_batch_holds_no_per_row_objects():
    packed = pack(BATCHES[0])
    arrays = [value for key, value in packed.items() if key != "order"]
    assert all(isinstance(a, np.ndarray) and a.dtype != object for a in arrays), {k: type(v) for k, v in packed.items()}
    assert packed["status"].dtype == np.int8 and packed["errors_at"].tolist() == [1]
    assert pickle.loads(pickle.dumps(packed))["errors"].tolist() == [BATCHES[0]["error"][1]]
    assert pack(None) is None and unpack(None) is None


def test_a_status_outside_the_known_ones_is_refused():
    with pytest.raises(ValueError, match="status 'skipped'"):
        pack(batch(0, ["ok", "skipped"], ["", ""]))


def store_of(out, rows: int) -> ResultStore:
    manifest = {"name": "t", "runs": rows, "columns": COLUMNS, "kinds": KINDS, "spec_hash": "0" * 64,
                "identity": {}}
    return ResultStore(out, manifest, False)


@pytest.mark.parametrize("travelled", [False, True])
def test_the_store_writes_the_same_files_from_unpacked_batches(tmp_path, travelled):
    reference = store_of(tmp_path / "direct", 7)
    for b in BATCHES:
        reference.add(b)
    reference.finish()
    store = store_of(tmp_path / "out", 7)
    for b in reversed(BATCHES):  # finishing order differs on a cluster
        store.add(unpack(pack(b)) if travelled else b)
    store.finish()
    assert (tmp_path / "out" / "results.csv").read_bytes() == (tmp_path / "direct" / "results.csv").read_bytes()
    a, b = read_results(tmp_path / "out"), read_results(tmp_path / "direct")
    assert list(a) == list(b)
    for name in a:
        assert a[name].dtype == b[name].dtype and a[name].tobytes() == b[name].tobytes(), name
    assert a["status"].tolist() == ["ok", "failed", "ok", "ok", "ok", "failed", "failed"]
    assert a["error"][1].startswith("FMUError") and a["error"][6] == ""
