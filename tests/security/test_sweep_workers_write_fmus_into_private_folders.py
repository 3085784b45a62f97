"""A sweep worker that receives an FMU as bytes writes it into its own private temporary folder (mode 0700,
random name), never into a predictable shared one: a folder planted under /tmp with the expected name and a
binary inside is not used."""
import hashlib
import os
import stat
import tempfile
from pathlib import Path

import cosim.sweep.runner as runner


def test_fmu_bytes_land_in_a_private_folder_and_a_planted_one_is_ignored(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(runner, "_FILES", {})
    monkeypatch.setattr(runner, "_FOLDER", None)
    data = b"PK\x05\x06" + bytes(18)  # an empty zip: only the bytes matter here
    key = hashlib.sha256(data).hexdigest()[:16]
    planted = tmp_path / f"phd-cosim-sweep-{os.getuid()}"  # the name an earlier version used
    planted.mkdir(mode=0o777)
    (planted / f"{key}.fmu").write_bytes(b"a planted binary of the same size"[:len(data)].ljust(len(data), b"x"))
    path = Path(runner.local_fmu(key, data))
    assert path.read_bytes() == data
    assert path.parent != planted and path.parent.parent == tmp_path
    mode = path.parent.stat()
    assert stat.S_IMODE(mode.st_mode) == 0o700 and mode.st_uid == os.getuid()
    assert runner.local_fmu(key, data) == str(path)  # once per process
