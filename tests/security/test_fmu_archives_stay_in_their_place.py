"""An FMU given to the master directly is untrusted too: member names that leave the extraction folder, symbolic
links and external XML entities are refused before fmpy reads it, and nothing outside the test folder changes."""
import io
import re
import zipfile

import pytest

from cosim.slave import ConfigurationError, open_fmu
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
