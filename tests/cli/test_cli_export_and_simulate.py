"""`phd-cosim export-ssp` and `phd-cosim simulate`: results files, exit codes and one-line messages."""
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from cosim.formats.results import read_csv, read_npz


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    run = cli("export-ssp", "--out", folder / "loop.ssp", "--set", "plant.sea_wn=0", "--set", "plant.sea_delay=0",
              "--set", "ctrl.law=2", "--set", "ctrl.k=30", "--set", "ctrl.b=1.83", "--stop-time", "1.0")
    assert run.returncode == 0, run.stderr
    return folder / "loop.ssp"


def test_export_writes_the_standard_loop_with_a_unit_step_as_start_value(exported):
    with zipfile.ZipFile(exported) as archive:
        ssv = archive.read("resources/ctrl.ssv").decode()
        assert {"resources/PHDController.fmu", "resources/ArmPlant.fmu"} <= set(archive.namelist())
    assert re.search(r"<ssv:Parameter name=\"q_des\">\s*<ssv:Real value=\"1.0\"", ssv)
    assert re.search(r"<ssv:Parameter name=\"law\">\s*<ssv:Integer value=\"2\"", ssv)


def test_simulate_writes_a_csv_that_round_trips(exported, tmp_path):
    out = tmp_path / "r.csv"
    run = cli("simulate", exported, "--step", "0.001", "--out", out, "--quiet")
    assert run.returncode == 0 and run.stdout == "", run.stderr
    r = read_csv(out)
    assert r.dtype.names[0] == "time" and "plant.q" in r.dtype.names and len(r) == 1001
    text = out.read_text().splitlines()[1001].split(",")
    assert [repr(float(x)) for x in text] == text  # full precision: the text is the shortest round-trip form
    # PD k = 30, b = 1.83 on 0.187 kg.m2 with the ideal actuator: zeta = 0.3860, overshoot 26.9 % (eq. 11)
    assert (r["plant.q"].max() - 1.0) * 100 == pytest.approx(100 * np.exp(-0.3860 * np.pi / np.sqrt(1 - 0.386 ** 2)),
                                                             abs=1.0)


def test_simulate_writes_npz_with_metadata(exported, tmp_path):
    out = tmp_path / "r.npz"
    assert cli("simulate", exported, "--step", "0.01", "--algorithm", "jacobi", "--set", "plant.J=0.5", "--out", out,
               "--quiet").returncode == 0
    result, meta = read_npz(out)
    assert meta["algorithm"] == "jacobi" and meta["step"] == 0.01 and meta["components"]["plant"]["start_values"][
        "J"] == 0.5
    assert meta["components"]["ctrl"]["guid"] and meta["versions"]["fmpy"]
    assert len(result) == 101 and result["time"][-1] == 1.0


@pytest.mark.parametrize("args,message", [
    (["--step", "0.3"], "step = 0.3 s does not divide"),
    (["--step", "0.001", "--set", "plant.J"], "--set 'plant.J': expected component.variable=number"),
    (["--step", "0.001", "--set", "arm.J=1"], "--set: no component named 'arm'"),
    (["--step", "0.001", "--set", "plant.mass=1"], "component 'plant' has no variable 'mass'"),
])
def test_bad_input_exits_2_with_one_line(exported, tmp_path, args, message):
    run = cli("simulate", exported, *args, "--out", tmp_path / "r.csv")
    assert run.returncode == 2 and message in run.stderr and run.stderr.count("\n") == 1, run.stderr
    assert not (tmp_path / "r.csv").exists()


def test_unreadable_ssp_exits_2(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_text("not a zip")
    run = cli("simulate", bad, "--step", "0.001")
    assert run.returncode == 2 and "cannot be read as an SSP" in run.stderr and run.stderr.count("\n") == 1


def test_an_fmu_asking_to_terminate_ends_with_a_note_or_exit_1_with_strict(exported, tmp_path):
    """The plant refuses the overflowing torque (Discard + fmi2Terminated): exit 0 with a note naming the FMU's
    message, the rows so far written; --strict makes it exit 1."""
    for strict in (False, True):
        out = tmp_path / f"r{int(strict)}.csv"
        run = cli("simulate", exported, "--step", "0.001", "--set", "ctrl.k=1e200", "--set", "plant.J=1e-100",
                  "--out", out, *(["--strict"] if strict else []))
        assert run.returncode == (1 if strict else 0), run.stderr
        assert "plant asked to terminate the simulation at t = " in run.stderr and "tau_cmd" in run.stderr
        r = read_csv(out)
        assert list(r["time"]) == [0.0, 0.001]