"""Archives unpack within limits checked before anything is inflated: zip bombs (a 2.2 MB SSP or FMU holding 2.1 GB
of zeros, a member whose header lies about its size) are refused with exit code 2 in one line, peak memory growing
by less than 100 MB and no file over 100 MB written; the limits are documented defaults raised by environment
variables."""
import json
import os
import struct
import subprocess
import sys
import zlib

import pytest

from cosim.platform.safe_zip import ArchiveLimits
from conftest import ROOT, assert_refused, run_cli, write_zip

MB = 1 << 20


def zero_deflate(megabytes: int) -> tuple[bytes, int]:
    """(raw deflate stream of `megabytes` MiB of zeros, its CRC-32), built in milliseconds: one flushed block of
    1 MiB repeated (a full flush makes each copy independent), then an empty final block."""
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = compressor.compress(bytes(MB)) + compressor.flush(zlib.Z_FULL_FLUSH)
    crc, zeros = 0, bytes(MB)
    for _ in range(megabytes):
        crc = zlib.crc32(zeros, crc)
    return block * megabytes + zlib.compressobj(9, zlib.DEFLATED, -15).flush(), crc


def raw_zip(path, entries) -> None:
    """A zip file from (name, payload, crc, uncompressed size, method) entries, headers exactly as given (so they
    may lie)."""
    local, central = bytearray(), bytearray()
    for name, payload, crc, size, method in entries:
        encoded = name.encode()
        header = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, method, 0, 0x21, crc, len(payload), size,
                             len(encoded), 0)
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, method, 0, 0x21, crc, len(payload),
                               size, len(encoded), 0, 0, 0, 0, 0o644 << 16, len(local)) + encoded
        local += header + encoded + payload
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(entries), len(entries), len(central), len(local), 0)
    path.write_bytes(bytes(local + central + end))


def stored(members: dict) -> list:
    return [(name, data, zlib.crc32(data), len(data), 0) for name, data in members.items()]


def bomb_fmu(fmu: bytes, path, megabytes=2100, declared=None):
    """The FMU `fmu` plus resources/zeros.bin: `megabytes` MiB of zeros (declared as `declared` bytes if given)."""
    import io
    import zipfile

    with zipfile.ZipFile(io.BytesIO(fmu)) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    stream, crc = zero_deflate(megabytes)
    raw_zip(path, stored(members) + [("resources/zeros.bin", stream, crc, declared or megabytes * MB, 8)])
    return path


DRIVER = """
import json, resource, sys, time
resource.setrlimit(resource.RLIMIT_FSIZE, (100 * 2 ** 20, 100 * 2 ** 20))  # writing a bigger file kills us
import cosim.cli, cosim.master.execution, cosim.formats.ssp.reader, cosim.master.fmi.fmi2_cs, cosim.formats.signals_file, cosim.formats.metadata
before, start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, time.perf_counter()
if sys.argv[1] == "open_fmu":
    from cosim.errors import ConfigurationError
    from cosim.master.fmi.files import open_fmu
    try:
        open_fmu("bomb", sys.argv[2])
        code = 0
    except ConfigurationError as error:
        print(error, file=sys.stderr)
        code = 2
else:
    code = cosim.cli.main(sys.argv[1:])
growth = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
print(json.dumps({"code": code, "growth_mb": growth / 1024, "seconds": time.perf_counter() - start}))
"""


def measured(*args, cwd, env=None) -> tuple[dict, str]:
    """Run DRIVER in a child: (its exit code and peak memory growth [MB], its stderr). The timeout is the issue's
    "refused in under 2 s" with room for a busy machine; the real guards are the memory and file-size bounds."""
    run = subprocess.run([sys.executable, "-c", DRIVER, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                         timeout=60, env={**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(cwd), **(env or {})})
    assert run.returncode == 0, run.stderr  # not killed by SIGXFSZ or the kernel
    print(run.stdout.splitlines()[-1])  # for -s: the measured growth and time (time not asserted)
    return json.loads(run.stdout.splitlines()[-1]), run.stderr


def test_an_ssp_holding_2_gb_of_zeros_is_refused_before_inflating(loop_members, tmp_path):
    stream, crc = zero_deflate(2100)
    ssp = tmp_path / "bomb.ssp"
    raw_zip(ssp, stored(loop_members) + [("resources/padding.bin", stream, crc, 2100 * MB, 8)])
    assert len(stream) < 2.5 * MB
    result, err = measured("simulate", ssp, "--step", "0.01", "--out", "r.csv", cwd=tmp_path)
    assert_refused(result["code"], err.replace("phd-cosim simulate: ", ""), str(ssp), "'resources/padding.bin'",
                   "PHD_COSIM_ARCHIVE_MAX_RATIO")
    assert result["growth_mb"] < 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bomb.ssp"]  # no result, no temporary folder left


def test_an_fmu_bomb_inside_an_ssp_is_refused_before_inflating(loop_members, tmp_path):
    ssp = tmp_path / "nested.ssp"
    fmu = bomb_fmu(loop_members["resources/PHDController.fmu"], tmp_path / "bomb.fmu").read_bytes()
    raw_zip(ssp, stored({**loop_members, "resources/PHDController.fmu": fmu}))
    result, err = measured("simulate", ssp, "--step", "0.01", "--out", "r.csv", cwd=tmp_path)
    assert_refused(result["code"], err, str(ssp), "PHDController.fmu", "'resources/zeros.bin'")
    assert result["growth_mb"] < 100


def test_an_fmu_bomb_opened_directly_is_refused_before_inflating(loop_members, tmp_path):
    fmu = bomb_fmu(loop_members["resources/PHDController.fmu"], tmp_path / "bomb.fmu")
    result, err = measured("open_fmu", fmu, cwd=tmp_path)
    assert_refused(result["code"], err, str(fmu), "'resources/zeros.bin'")
    assert result["growth_mb"] < 100


def test_a_member_whose_header_lies_about_its_size_stops_at_the_declared_size(loop_members, tmp_path):
    """The header says 2 MiB (ratio 2, within every limit); the data inflates to 1 GiB."""
    ssp = tmp_path / "liar.ssp"
    fmu = bomb_fmu(loop_members["resources/PHDController.fmu"], tmp_path / "liar.fmu", 1024, declared=2 * MB)
    raw_zip(ssp, stored({**loop_members, "resources/PHDController.fmu": fmu.read_bytes()}))
    result, err = measured("simulate", ssp, "--step", "0.01", "--out", "r.csv", cwd=tmp_path)
    assert_refused(result["code"], err, str(ssp), "'resources/zeros.bin'")
    assert result["growth_mb"] < 100


def test_too_many_members_are_refused_and_the_variable_raises_the_limit(loop_members, tmp_path, monkeypatch,
                                                                        capsys):
    assert ArchiveLimits().max_members == 10_000
    padding = {f"resources/pad/{i}": b"" for i in range(10_001)}
    ssp = write_zip(tmp_path / "many.ssp", {**loop_members, **padding})
    assert_refused(*run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv"),
                   str(ssp), f"{len(loop_members) + 10_001} members", "10000", "PHD_COSIM_ARCHIVE_MAX_MEMBERS")
    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_MEMBERS", "20000")
    code, err = run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv")
    assert code == 0, err


def test_total_size_and_ratio_limits_are_raised_by_their_variables(loop_members, tmp_path, monkeypatch, capsys):
    import zipfile

    ratio = write_zip(tmp_path / "ratio.ssp", {**loop_members, "resources/zeros.bin": bytes(20 * MB)},
                      zipfile.ZIP_DEFLATED)
    big = write_zip(tmp_path / "big.ssp", {**loop_members, "resources/noise.bin": os.urandom(6 * MB)})
    args = ("--step", "0.01", "--quiet", "--out", tmp_path / "r.csv")
    assert_refused(*run_cli(capsys, "simulate", ratio, *args), str(ratio), "'resources/zeros.bin'", "limit of 200")
    code, err = run_cli(capsys, "simulate", big, *args)
    assert code == 0, err  # 6 MB of noise is within the default limits
    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_MB", "5")
    assert_refused(*run_cli(capsys, "simulate", big, *args), str(big), "more than 5.0 MB", "PHD_COSIM_ARCHIVE_MAX_MB")
    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_MB", "1000")
    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_RATIO", "5000")
    code, err = run_cli(capsys, "simulate", ratio, *args)
    assert code == 0, err


@pytest.mark.parametrize("value", ["lots", "0", "-3"])
def test_a_bad_limit_variable_is_refused_in_one_line(loop_members, tmp_path, monkeypatch, capsys, value):
    ssp = write_zip(tmp_path / "loop.ssp", loop_members)
    monkeypatch.setenv("PHD_COSIM_ARCHIVE_MAX_RATIO", value)
    assert_refused(*run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv"),
                   f"PHD_COSIM_ARCHIVE_MAX_RATIO={value!r}", "positive number")
