"""An FMU given to the master directly is untrusted too: member names that leave the extraction folder, symbolic
links and external XML entities are refused before fmpy reads it, and nothing outside the test folder changes."""
import io
import re
import zipfile

import pytest

from cosim.errors import ConfigurationError
from cosim.master.fmi.files import open_fmu
from conftest import write_zip


def fmu_members(loop_members) -> dict:
    with zipfile.ZipFile(io.BytesIO(loop_members["resources/PHDController.fmu"])) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


@pytest.mark.parametrize("member", ["../../sentinel/planted.so", "/tmp/planted-by-fmu.so", "binaries\\x.so",
                                    "binaries/linux64/../../../../x.so"])
def test_an_fmu_member_that_would_leave_its_folder_is_refused(loop_members, tmp_path, sentinel, member):
    fmu = write_zip(tmp_path / "slip.fmu", {**fmu_members(loop_members), member: b"\x7fELF planted"})
    with pytest.raises(ConfigurationError, match=re.escape(f"component 'evil': {fmu}: member {member!r}")):
        open_fmu("evil", fmu)
    assert sentinel.unchanged()


def test_an_fmu_with_a_symlink_member_is_refused(loop_members, tmp_path, sentinel):
    fmu = write_zip(tmp_path / "link.fmu", fmu_members(loop_members))
    with zipfile.ZipFile(fmu, "a") as archive:
        info = zipfile.ZipInfo("resources/secret")
        info.external_attr = 0o120777 << 16
        archive.writestr(info, str(sentinel.path / "secret.txt"))
    with pytest.raises(ConfigurationError, match="'resources/secret' is a symbolic link"):
        open_fmu("evil", fmu)


def test_an_external_entity_in_the_model_description_is_not_read(loop_members, tmp_path, sentinel):
    members = fmu_members(loop_members)
    xml = members["modelDescription.xml"]
    head, rest = xml.split(b"?>", 1)
    doctype = f'<!DOCTYPE x [<!ENTITY leak SYSTEM "file://{sentinel.path / "secret.txt"}">]>'.encode()
    members["modelDescription.xml"] = head + b"?>" + doctype + rest.replace(b'modelName="', b'modelName="&leak;', 1)
    fmu = write_zip(tmp_path / "xxe.fmu", members)
    with pytest.raises(ConfigurationError) as refused:
        open_fmu("evil", fmu)
    assert "sentinel-secret" not in str(refused.value) and "\n" not in str(refused.value)


def test_a_valid_fmu_is_extracted_only_into_its_own_folder(loop_members, tmp_path, sentinel):
    fmu = write_zip(tmp_path / "ok.fmu", fmu_members(loop_members))
    md, folder = open_fmu("ok", fmu)
    assert md.modelName == "PHDController" and sentinel.unchanged()
    assert (tmp_path / "ok.fmu").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["ok.fmu", "sentinel"]


def _damaged_fmu(loop_members, tmp_path, how: str) -> bytes:
    """The controller FMU, deflated, with the data of its largest member corrupted or marked encrypted."""
    path = write_zip(tmp_path / "fmu.zip", fmu_members(loop_members), zipfile.ZIP_DEFLATED)
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        info = max(archive.infolist(), key=lambda i: i.compress_size)
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    if how == "corrupt":
        for k in range(start + 100, start + 140):
            data[k] ^= 0x5A
    else:  # general-purpose flag bit 0 in the local and the central header: encrypted
        data[info.header_offset + 6] |= 1
        central = data.index(b"PK\x01\x02")
        while data[central + 46:central + 46 + len(info.filename)] != info.filename.encode():
            central = data.index(b"PK\x01\x02", central + 4)
        data[central + 8] |= 1
    return bytes(data)


@pytest.mark.parametrize("how", ["corrupt", "encrypted"])
def test_an_fmu_with_damaged_or_encrypted_data_in_an_ssp_is_refused_in_one_line(loop_members, tmp_path, capsys,
                                                                                how):
    from conftest import assert_refused, run_cli

    ssp = write_zip(tmp_path / "damaged.ssp", {**loop_members,
                                               "resources/PHDController.fmu": _damaged_fmu(loop_members, tmp_path,
                                                                                           how)})
    code, err = run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv")
    assert_refused(code, err, str(ssp), "resources/PHDController.fmu", "cannot be read")
