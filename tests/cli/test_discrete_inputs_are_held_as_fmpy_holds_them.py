"""Integer and Boolean inputs driven from an input table run as fmpy.simulate_fmu runs them (held between rows,
a row's value from its own time on), bit for bit, in both loops (the compiled one leaves them to the Python loop);
typed cells (True/False) are read; system-file signals on them work and their SSP keeps them beside it; values
an input cannot take are refused in one line before the run."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

import cosim
from cosim.master.execution import SimulationConfig
from tests.support.cli_run import cli
from tests.support.typed_fmu import build_typed_fmu, expected

# events on the grid (step 0.25): fmpy steps to input events, the master keeps its grid
ROWS = [(0.0, 0.0, 1, False), (0.0, 0.5, 9, True), (0.25, 1.0, 5, True), (0.5, 2.0, -3, False),
        (0.5, 3.0, 7, True), (1.0, 3.0, 7, False), (2.0, 0.5, 2, False)]
DTYPE = [("time", np.float64), ("u", np.float64), ("n", np.int32), ("b", np.bool_)]
OUTPUTS = ["y", "count", "on"]


@pytest.fixture(scope="module")
def typed_fmu(tmp_path_factory):
    return build_typed_fmu(tmp_path_factory.mktemp("typed"), "typed_outputs_discrete_inputs")


@pytest.mark.parametrize("start_time", (0.0, 0.5))
@pytest.mark.parametrize("loop", ("python", "compiled"))
def test_an_input_array_runs_as_fmpy_runs_it(typed_fmu, loop, start_time, monkeypatch):
    import cosim.master.compiled_loop as compiled_loop

    kernel_runs = []
    monkeypatch.setattr(compiled_loop.CompiledLoop, "run", lambda *a, **k: kernel_runs.append(1))
    signals = np.array(ROWS, dtype=DTYPE)
    config = SimulationConfig(start_time=start_time, stop_time=2.0, step=0.25, loop=loop, progress=False)
    ours = cosim.simulate(typed_fmu, config, input=signals, output=OUTPUTS)
    reference = simulate_fmu(str(typed_fmu), start_time=start_time, stop_time=2.0, output_interval=0.25,
                             input=signals, output=OUTPUTS)
    assert kernel_runs == []  # signals on Integer/Boolean inputs: the Python loop, whichever was asked for
    assert ours.tobytes() == reference.tobytes()
    # not vacuous: the held inputs show in the closed forms (row k: after k steps, inputs set at step k-1)
    held = {0.0: (1, False), 0.25: (5, True), 0.5: (7, True), 0.75: (7, True), 1.0: (7, False)}
    for row in reference[1:]:
        n, b = held.get(row["time"] - 0.25, (7, False))
        k = round((row["time"] - start_time) / 0.25)
        assert row["count"] == expected(k, n=n)["count"] and row["on"] == expected(k, b=b)["on"]


def test_a_result_csv_with_true_false_drives_the_inputs(typed_fmu, tmp_path):
    table = tmp_path / "in.csv"
    table.write_text("time,n,b\n" + "".join(f"{t!r},{n},{b}\n" for t, _, n, b in ROWS))  # b as True/False
    done = cli("simulate", typed_fmu, "--input", table, "--stop-time", 2.0, "--step", 0.25, "--record", "count",
               "on", "--out", tmp_path / "ours.csv")
    assert done.returncode == 0, done.stderr
    reference = simulate_fmu(str(typed_fmu), stop_time=2.0, output_interval=0.25, output=["count", "on"],
                             input=np.array([(t, n, b) for t, _, n, b in ROWS], dtype=[DTYPE[0], *DTYPE[2:]]))
    assert (tmp_path / "ours.csv").read_text().splitlines()[1:] == \
        [f"{t!r},{c},{o}" for t, c, o in reference.tolist()]
    recorded = cli("simulate", typed_fmu, "--input", table, "--stop-time", 1.0, "--step", 0.25, "--record", "n",
                   "b", "--out", tmp_path / "inputs.csv")  # this tool's own typed CSV, fed back as input
    assert recorded.returncode == 0, recorded.stderr
    again = cli("simulate", typed_fmu, "--input", tmp_path / "inputs.csv", "--stop-time", 1.0, "--step", 0.25,
                "--out", tmp_path / "again.csv")
    assert again.returncode == 0, again.stderr


@pytest.mark.parametrize("column, cells, message", [
    ("n", ("1", "2.5"), "'n', row 2 (t = 0.25 s): 2.5 is not allowed; an Integer input takes whole numbers"),
    ("n", ("1", "3e9"), "3000000000.0 is not allowed; an Integer input takes whole numbers in -2147483648 .."),
    ("b", ("0", "2"), "'b', row 2 (t = 0.25 s): 2.0 is not allowed; a Boolean input takes 0 or 1"),
    ("b", ("True", "yes"), "line 3, column 2: 'yes' is not a number"),
])
def test_values_an_input_cannot_take_are_one_line(typed_fmu, tmp_path, column, cells, message):
    table = tmp_path / "bad.csv"
    table.write_text(f"time,{column}\n0.0,{cells[0]}\n0.25,{cells[1]}\n")
    done = cli("simulate", typed_fmu, "--input", table, "--stop-time", 1.0, "--step", 0.25)
    assert done.returncode == 2 and message in done.stderr and len(done.stderr.splitlines()) == 1, done.stderr
    linear = cli("simulate", typed_fmu, "--input", table, "--interpolation", "linear")
    assert linear.returncode == 2 and len(linear.stderr.splitlines()) == 1


def test_linear_interpolation_of_a_discrete_column_is_refused(typed_fmu, tmp_path):
    table = tmp_path / "in.csv"
    table.write_text("time,n\n0.0,1\n1.0,3\n")
    done = cli("simulate", typed_fmu, "--input", table, "--interpolation", "linear")
    assert done.returncode == 2 and "column 'n' drives an Integer input, which is held between rows; " \
        "--interpolation linear applies to Real inputs only" in done.stderr


SYSTEM = """components:
  t: {{fmu: {fmu}}}
signals:
  t.n: {{kind: step, time: 0.5, after: {after}}}
  t.b: {{kind: table, csv: b.csv}}
experiment: {{stop_time: 1.0, step: 0.25}}
"""


def test_system_file_signals_on_discrete_inputs_and_their_ssp(typed_fmu, tmp_path):
    (tmp_path / "b.csv").write_text("time,b\n0.0,False\n0.5,True\n")
    (tmp_path / "sys.yaml").write_text(SYSTEM.format(fmu=typed_fmu, after=4))
    done = cli("simulate", "sys.yaml", "--record", "t.count", "t.on", "--out", "sys.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = (tmp_path / "sys.csv").read_text().splitlines()[1:]
    held = [(0, False), (0, False), (0, False), (4, True), (4, True)]  # inputs set at the step before each row
    assert rows == [f"{0.25 * k!r},{expected(k, n=n)['count']},{expected(k, b=b)['on']}" for k, (n, b) in
                    enumerate(held)]
    refused = cli("ssp", "sys.yaml", "--out", "sys.ssp", cwd=tmp_path)  # SignalSource.fmu's y is a Real
    assert refused.returncode == 2 and not (tmp_path / "sys.ssp").exists(), refused.stderr
    assert refused.stderr.count("\n") == 1 and "sys.yaml: signals: signal on t.n: it drives an Integer input, " \
        "but SignalSource.fmu has a Real output" in refused.stderr and "--signals-beside" in refused.stderr
    beside = cli("ssp", "sys.yaml", "--out", "sys.ssp", "--signals-beside", cwd=tmp_path)
    assert beside.returncode == 0, beside.stderr
    again = cli("simulate", "sys.ssp", "--record", "t.count", "t.on", "--out", "ssp.csv", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "ssp.csv").read_text().splitlines()[1:] == rows


@pytest.mark.parametrize("signal, message", [
    ("{kind: step, time: 0.5, after: 4.5}", "signal on t.n: after = 4.5 is not allowed; an Integer input takes"),
    ("{kind: sine, amplitude: 1.0, omega: 2.0}", "signal on t.n: a sine signal gives values between whole numbers"),
    ("{kind: table, times: [0, 1], values: [0, 2], interpolation: linear}",
     "signal on t.n: a table with interpolation 'linear' gives values between its rows"),
    ("{kind: constant, value: 2}", None),  # must pass: a whole number
])
def test_system_file_signals_an_input_cannot_take_are_one_line(typed_fmu, tmp_path, signal, message):
    (tmp_path / "b.csv").write_text("time,b\n0.0,0\n")
    text = SYSTEM.format(fmu=typed_fmu, after=4).replace("{kind: step, time: 0.5, after: 4}", signal)
    (tmp_path / "sys.yaml").write_text(text)
    done = cli("simulate", "sys.yaml", "--out", "sys.csv", cwd=tmp_path)
    if message is None:
        assert done.returncode == 0, done.stderr
    else:
        assert done.returncode == 2 and message in done.stderr and done.stderr.count("\n") == 1, done.stderr
        assert not (tmp_path / "sys.csv").exists()


def test_a_boolean_table_of_other_numbers_is_refused(typed_fmu, tmp_path):
    (tmp_path / "b.csv").write_text("time,b\n0.0,0\n0.5,2\n")
    (tmp_path / "sys.yaml").write_text(SYSTEM.format(fmu=typed_fmu, after=4))
    done = cli("simulate", "sys.yaml", cwd=tmp_path)
    assert done.returncode == 2 and "signal on t.b: values[1] = 2.0 is not allowed; a Boolean input takes 0 or 1" \
        in done.stderr, done.stderr


def test_a_callable_signal_is_checked_as_it_runs(typed_fmu):
    from cosim.errors import ConfigurationError
    from cosim.master.execution import simulate
    from cosim.master.signals import FromCallable
    from cosim.master.system import Component, System

    system = System(components=(Component("t", typed_fmu),), signals={"t.n": FromCallable(lambda t: t * 3.0)})
    with pytest.raises(ConfigurationError, match=r"signal on t.n: its value 0.75 at t = 0.25 s is not allowed"):
        simulate(system, SimulationConfig(stop_time=1.0, step=0.25, progress=False, loop="python"))
