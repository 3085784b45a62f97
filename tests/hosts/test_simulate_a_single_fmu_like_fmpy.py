"""`phd-cosim simulate X.fmu` equals `fmpy.simulate_fmu` on the same FMU, start values, inputs and step.

Where the semantics match it is bit for bit: both set the inputs at the start of each step (fmpy's
`Input.apply(time)` before `doStep`), interpolate a continuous Real input linearly with the same arithmetic
and hold discrete ones, and record after initialization and after every step. They differ in the times: fmpy
computes t_n = start + n*h in floating point (and h_n as a difference of two such times), this master takes the
float nearest to the exact decimal t_n. On a dyadic step (2**-10 s) both are exact, so results agree bit for bit;
on a 1 ms step the time column and the interpolated inputs differ in the last bits (checked below). At a jump in
an input table (two rows with the same time) fmpy inserts an extra communication point when the FMU can vary its
step; this master keeps its fixed grid and applies the value after the jump from the next grid point on."""
from fractions import Fraction

import numpy as np
import pytest
from tests.support.cli_run import build_plain_integrator, cli, fmpy_simulate
from cosim.formats.results import read_csv, read_npz

H = "0.0009765625"  # 2**-10 s: every t_n and every h_n is exact in floating point
INPUTS = [(0.0, 0.2, 0.0, 0.0, 0.0), (0.05, 0.7, 1.0, 0.1, -0.4), (0.1, 0.7, 1.0, 0.3, 0.2),
          (0.2, 1.0, 0.0, 0.9, 1.1)]
JUMP = INPUTS[:3] + [(0.1, 1.0, 0.0, 0.3, 0.2)] + INPUTS[3:]  # a jump at t = 0.1 (two rows)
NAMES = ("q_des", "qd_des", "q", "qd")


def write_inputs(folder, rows=INPUTS):
    path = folder / "inputs.csv"
    path.write_text("time," + ",".join(NAMES) + "\n" + "".join(",".join(map(repr, row)) + "\n" for row in rows))
    return path


def fmpy_inputs(rows=INPUTS):
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in NAMES])


@pytest.fixture(scope="module")
def plain_fmu(tmp_path_factory):
    return build_plain_integrator(tmp_path_factory.mktemp("plain"))


def test_controller_with_input_table_equals_fmpy_bit_for_bit(controller_fmu, tmp_path):
    out = tmp_path / "r.npz"
    run = cli("simulate", controller_fmu.path, "--set", "law=2", "--set", "PHDController.k=30", "--set", "b=1.83",
              "--input", write_inputs(tmp_path), "--step", H, "--stop-time", "0.25", "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    ours, meta = read_npz(out)
    theirs = fmpy_simulate(controller_fmu.path, tmp_path, start_values={"law": 2, "k": 30.0, "b": 1.83},
                          input=fmpy_inputs(), output=["tau"], output_interval=float(H), stop_time=0.25)
    assert len(ours) == len(theirs) == 257
    assert ours["time"].tolist() == theirs["time"].tolist()
    assert ours["PHDController.tau"].tolist() == theirs["tau"].tolist()
    assert np.ptp(theirs["tau"]) > 10.0  # the inputs moved the torque: the comparison is not of two constants
    assert meta["units"]["PHDController.tau"] == "N.m"


def test_at_a_jump_fmpy_adds_a_communication_point_and_this_master_keeps_its_grid(controller_fmu, tmp_path):
    out = tmp_path / "r.csv"
    assert cli("simulate", controller_fmu.path, "--set", "law=2", "--set", "k=30", "--set", "b=1.83", "--input",
               write_inputs(tmp_path, JUMP), "--step", H, "--stop-time", "0.25", "--out", out, "--quiet"
               ).returncode == 0
    ours = read_csv(out)
    theirs = fmpy_simulate(controller_fmu.path, tmp_path, start_values={"law": 2, "k": 30.0, "b": 1.83},
                          input=fmpy_inputs(JUMP), output=["tau"], output_interval=float(H), stop_time=0.25)
    extra = sorted(set(theirs["time"].tolist()) - set(ours["time"].tolist()))
    assert extra == [0.1] and len(theirs) == len(ours) + 1
    before = theirs["time"] < 0.1  # up to the jump both are the same run
    assert ours["PHDController.tau"][: before.sum()].tolist() == theirs["tau"][before].tolist()


def test_on_a_decimal_step_only_the_last_bits_of_time_differ(controller_fmu, tmp_path):
    out = tmp_path / "r.csv"
    run = cli("simulate", controller_fmu.path, "--start-values", "law", "2", "k", "30", "b", "1.83",
              "--input", write_inputs(tmp_path), "--step", "0.001", "--stop-time", "0.25", "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    ours = read_csv(out)
    theirs = fmpy_simulate(controller_fmu.path, tmp_path, start_values={"law": 2, "k": 30.0, "b": 1.83},
                          input=fmpy_inputs(), output=["tau"], output_interval=0.001, stop_time=0.25)
    assert ours["time"].tolist() == [float(Fraction(n, 1000)) for n in range(251)]
    assert ours["time"].tolist() != theirs["time"].tolist()  # fmpy's n*0.001 is off by an ulp at some n
    assert np.max(np.abs(ours["time"] - theirs["time"])) < 1e-15
    assert np.allclose(ours["PHDController.tau"], theirs["tau"], rtol=1e-12, atol=1e-12)


def test_a_plain_pythonfmu_fmu_equals_fmpy_bit_for_bit(plain_fmu, tmp_path):
    table = tmp_path / "u.csv"
    table.write_text("time,u\n0.0,1.0\n0.5,3.0\n1.0,-1.0\n")
    out = tmp_path / "r.csv"
    run = cli("simulate", plain_fmu, "--start-values", "gain", "2.0", "--input", table, "--step", H,
              "--stop-time", "1.0", "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    ours = read_csv(out)
    signal = np.array([(0.0, 1.0), (0.5, 3.0), (1.0, -1.0)], dtype=[("time", np.float64), ("u", np.float64)])
    theirs = fmpy_simulate(plain_fmu, tmp_path, start_values={"gain": 2.0}, input=signal, output_interval=float(H),
                          stop_time=1.0)
    assert ours["PlainIntegrator.x"].tolist() == theirs["x"].tolist()
    assert ours["time"].tolist() == theirs["time"].tolist() and len(ours) == 1025


def test_held_input_integrates_to_the_closed_form(plain_fmu, tmp_path):
    """u = 1 before 0.5 s and 3 after, held: x(1) = gain*(0.5*1 + 0.5*3) = 4 (exact on the dyadic grid)."""
    table = tmp_path / "u.csv"
    table.write_text("time,u\n0.0,1.0\n0.5,3.0\n")
    out = tmp_path / "r.csv"
    assert cli("simulate", plain_fmu, "--set", "gain=2", "--input", table, "--interpolation", "hold", "--step", H,
               "--stop-time", "1.0", "--out", out, "--quiet").returncode == 0
    x = read_csv(out)["PlainIntegrator.x"]
    assert x[-1] == 4.0 and x[512] == 1.0  # at t = 0.5 s
    assert cli("simulate", plain_fmu, "--set", "gain=2", "--input", table, "--interpolation", "linear", "--step",
               H, "--stop-time", "1.0", "--out", out, "--quiet").returncode == 0
    assert read_csv(out)["PlainIntegrator.x"][-1] != 4.0  # linear interpolation does differ


def test_step_and_stop_time_come_from_the_default_experiment(controller_fmu, plain_fmu, tmp_path):
    out = tmp_path / "r.csv"
    assert cli("simulate", controller_fmu.path, "--out", out, "--quiet").returncode == 0
    r = read_csv(out)  # the controller's DefaultExperiment: 0 .. 2 s, stepSize 0.001
    assert len(r) == 2001 and r["time"][1] == 0.001 and r["time"][-1] == 2.0
    assert cli("simulate", plain_fmu, "--out", out, "--quiet").returncode == 0
    r = read_csv(out)  # no DefaultExperiment: 1 s (as fmpy) in 500 steps
    assert len(r) == 501 and r["time"][1] == 0.002 and r["time"][-1] == 1.0


@pytest.mark.parametrize("args,message", [
    (["--set", "mass=1"], "has no variable 'mass'"),
    (["--set", "k=abc"], "--set PHDController.k=abc: PHDController.k = 'abc' is not allowed; it is a Real and "
                        "needs a finite number"),
    (["--set", "k"], "--set 'k': expected component.variable=number"),
    (["--start-values", "k"], "expected pairs NAME VALUE"),
    (["--record", "nothing*"], "--record 'nothing*' matches no variable"),
    (["--step", "0.001", "--output-interval", "0.0015"], "must be a whole multiple >= 1 of the step 0.001"),
])
def test_bad_options_exit_2_with_one_line(controller_fmu, tmp_path, args, message):
    out = tmp_path / "r.csv"
    run = cli("simulate", controller_fmu.path, *args, "--out", out, "--quiet")
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert run.stderr.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("table,message", [
    ("time,q_des\n0.0,abc\n", "line 2, column 2: 'abc' is not a number"),
    ("time,tau\n0.0,1.0\n", "column 'tau' is not an input of PHDController"),
    ("time,q_des\n1.0,1.0\n0.5,1.0\n", "the time column decreases"),
    ("time,q_des\n0.0,1.0,2.0\n", "line 2 has 3 cells, the header 2"),
])
def test_bad_input_tables_exit_2_naming_the_line_or_column(controller_fmu, tmp_path, table, message):
    path = tmp_path / "in.csv"
    path.write_text(table)
    run = cli("simulate", controller_fmu.path, "--input", path, "--out", tmp_path / "r.csv", "--quiet")
    assert run.returncode == 2 and message in run.stderr and run.stderr.count("\n") == 1, run.stderr
