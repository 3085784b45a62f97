"""Names and paths inside an SSP (component names, `source`, ParameterBinding `source`, member names, DTDs) reach
nothing outside the archive and the run's temporary folder; each hostile file is refused in one line that names
the SSP and the offending name."""
import zipfile
from pathlib import Path

import pytest

from cosim.formats.ssp import SspError, read_ssp
from conftest import assert_refused, run_cli, write_zip

CTRL = b'name="ctrl" source="resources/PHDController.fmu"'


def hostile_ssp(work: Path, members: dict, old: bytes, new: bytes, extra: dict | None = None) -> Path:
    ssd = members["SystemStructure.ssd"]
    assert old in ssd  # the attack edits something that is there
    return write_zip(work / "hostile.ssp", {**members, "SystemStructure.ssd": ssd.replace(old, new, 1),
                                            **(extra or {})})


def simulate(capsys, ssp: Path):
    return run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", "r.csv")


@pytest.mark.parametrize("name", ["../../sentinel/deep", "SENTINEL_ABSOLUTE", "a/", "..", "c\\d", " ctrl"])
def test_a_component_name_that_looks_like_a_path_is_refused(loop_members, work, sentinel, capsys, name):
    name = name.replace("SENTINEL_ABSOLUTE", str(sentinel.path / "deep"))
    ssp = hostile_ssp(work, loop_members, CTRL, CTRL.replace(b'"ctrl"', f'"{name}"'.encode()))
    code, err = simulate(capsys, ssp)
    assert_refused(code, err, str(ssp), f"component name {name!r}")
    assert sentinel.unchanged() and not (work / "r.csv").exists()


@pytest.mark.parametrize("source, reason", [
    ("../../sentinel/victim.fmu", "'..'"), ("ABSOLUTE", "absolute"), ("resources\\PHDController.fmu", "backslash"),
    ("C:/resources/PHDController.fmu", "drive letter"), ("file:///etc/passwd", "URI scheme"),
    ("%2e%2e/%2e%2e/sentinel/victim.fmu", "'..'")])
def test_a_component_source_outside_the_archive_is_refused(loop_members, work, sentinel, capsys, source, reason):
    source = source.replace("ABSOLUTE", str(sentinel.path / "victim.fmu"))
    ssp = hostile_ssp(work, loop_members, b'source="resources/PHDController.fmu"', f'source="{source}"'.encode())
    code, err = simulate(capsys, ssp)
    assert_refused(code, err, str(ssp), "component 'ctrl': source", repr(source), reason)
    assert sentinel.unchanged()


def test_a_source_spelled_differently_still_reaches_only_its_member(loop_members, work, capsys):
    """`./resources//X.fmu` is the member resources/X.fmu: normalised, not refused (the check is not vacuous)."""
    ssp = hostile_ssp(work, loop_members, b'source="resources/PHDController.fmu"',
                      b'source="./resources//PHDController.fmu"')
    code, err = simulate(capsys, ssp)
    assert code == 0, err


def test_a_parameter_binding_source_outside_the_archive_is_refused(loop_members, work, sentinel, capsys):
    outside = sentinel.path / "values.ssv"
    outside.write_bytes(loop_members["resources/ctrl.ssv"])  # a valid SSV the attacker wants read
    sentinel.before = __import__("conftest").snapshot(sentinel.path)
    for source in (str(outside), "../../../sentinel/values.ssv"):
        ssp = hostile_ssp(work, loop_members, b'source="resources/ctrl.ssv"', f'source="{source}"'.encode())
        code, err = simulate(capsys, ssp)
        assert_refused(code, err, str(ssp), "ParameterBinding source", repr(source))
    assert sentinel.unchanged()


@pytest.mark.parametrize("member", ["../../sentinel/planted.txt", "/tmp/planted-by-ssp.txt", "a\\..\\..\\x",
                                    "C:/x"])
def test_an_archive_member_with_an_escaping_name_refuses_the_whole_archive(loop_members, work, sentinel, capsys,
                                                                           member):
    ssp = write_zip(work / "slip.ssp", {**loop_members, member: b"planted"})
    code, err = simulate(capsys, ssp)
    assert_refused(code, err, str(ssp), repr(member))
    assert sentinel.unchanged() and not Path("/tmp/planted-by-ssp.txt").exists()


def test_a_symlink_member_is_refused(loop_members, work, sentinel, capsys):
    ssp = work / "link.ssp"
    write_zip(ssp, loop_members)
    with zipfile.ZipFile(ssp, "a") as archive:
        info = zipfile.ZipInfo("resources/link")
        info.external_attr = (0o120777 << 16)
        archive.writestr(info, str(sentinel.path / "secret.txt"))
    code, err = simulate(capsys, ssp)
    assert_refused(code, err, str(ssp), "'resources/link'", "symbolic link")


def test_an_empty_component_name_is_refused_by_the_schema(loop_members, work, capsys):
    ssp = hostile_ssp(work, loop_members, CTRL, CTRL.replace(b'"ctrl"', b'""'))
    assert_refused(*simulate(capsys, ssp), str(ssp), "'name'")


@pytest.mark.parametrize("use", [b'name="&leak;"', b'name="ctrl"'])
def test_an_ssd_with_an_external_entity_is_refused_without_reading_it(loop_members, work, sentinel, capsys, use):
    secret = sentinel.path / "secret.txt"
    ssd = loop_members["SystemStructure.ssd"]
    head, rest = ssd.split(b"?>", 1)
    doctype = f'<!DOCTYPE x [<!ENTITY leak SYSTEM "file://{secret}">]>'.encode()
    ssp = write_zip(work / "xxe.ssp", {**loop_members, "SystemStructure.ssd": head + b"?>" + doctype +
                                       rest.replace(b'name="ctrl"', use, 1)})
    code, err = simulate(capsys, ssp)
    assert_refused(code, err, str(ssp), "SystemStructure.ssd", "entity" if b"leak" in use else "DOCTYPE")
    assert "sentinel-secret" not in err and sentinel.unchanged()


def test_two_components_never_share_a_folder_and_a_shared_member_is_extracted_once(loop_members, tmp_path):
    """300 components on one FMU member: one extracted copy; each distinct member in its own generated folder."""
    ssd = loop_members["SystemStructure.ssd"].decode()
    start = ssd.index("<ssd:Component")
    ctrl = ssd[start:ssd.index("</ssd:Component>", start) + len("</ssd:Component>")]
    many = "".join(ctrl.replace('name="ctrl"', f'name="c{i}"') for i in range(300))
    ssp = write_zip(tmp_path / "many.ssp", {**loop_members, "SystemStructure.ssd": ssd.replace(ctrl, ctrl + many)})
    fmus = tmp_path / "fmus"
    system = read_ssp(ssp, fmus)
    assert len(system.components) == 302
    extracted = sorted(fmus.rglob("*.fmu"))
    assert len(extracted) == 2 and len({p.parent for p in extracted}) == 2
    assert len({c.fmu for c in system.components}) == 2
    assert all(p.resolve().is_relative_to(fmus.resolve()) for p in extracted)


def test_reading_an_ssp_twice_into_one_folder_never_replaces_the_first_copy(loop_members, tmp_path):
    ssp = write_zip(tmp_path / "loop.ssp", loop_members)
    first = read_ssp(ssp, tmp_path / "fmus")
    before = {c.fmu: c.fmu.read_bytes() for c in first.components}
    second = read_ssp(ssp, tmp_path / "fmus")
    assert {c.fmu for c in first.components}.isdisjoint(c.fmu for c in second.components)
    assert all(path.read_bytes() == data for path, data in before.items())


def test_the_api_reports_the_same_refusal(loop_members, tmp_path):
    ssp = hostile_ssp(tmp_path, loop_members, CTRL, CTRL.replace(b'"ctrl"', b'"../x"'))
    with pytest.raises(SspError, match="component name '../x' is not allowed"):
        read_ssp(ssp, tmp_path / "fmus")
    assert not (tmp_path / "x").exists()
