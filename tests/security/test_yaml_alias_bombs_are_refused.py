"""Scenario and signals files are YAML from others: a few hundred bytes of aliases (*name) that stand for a billion
values, an alias that contains itself, or nesting deeper than the parser can follow, are refused in one line with
exit code 2 before anything is built from them; anchors used normally still work."""
import os
import resource
import subprocess
import sys

import pytest

from conftest import ROOT, write_zip

CHAIN = ", ".join(['&l0 [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]'] +
                  [f"&l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, 9)])
BOMB = f"[{CHAIN}]"  # 9**9 = 387 million values in 600 bytes


def limited_cli(*args, cwd):
    """The CLI in a child limited to 2 GB of address space and 120 s (an unguarded parser needs far more)."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 10 ** 9, 2 * 10 ** 9))
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120, preexec_fn=limit, env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("key", ["name", "description"])
def test_a_scenario_file_with_an_alias_bomb_is_refused(tmp_path, key):
    scenario = tmp_path / "bomb.yaml"
    text = (ROOT / "cosim" / "experiments" / "data" / "t1_t3_steps.yaml").read_text()
    lines = [f"{key}: {BOMB}" if line.startswith(f"{key}:") else line for line in text.splitlines()]
    assert any(BOMB in line for line in lines)
    scenario.write_text("\n".join(lines) + "\n")
    run = limited_cli("run", scenario, "--out", tmp_path / "out", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and str(scenario) in run.stderr and "aliases" in run.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("body", [f"signals:\n  ctrl.q_des: {{kind: step, time: {BOMB}}}\n",
                                  f"record: {BOMB}\nsignals: {{}}\n",
                                  "signals:\n  ctrl.q_des: &a {kind: step, time: [*a]}\n",
                                  "signals: " + "[" * 30000 + "]" * 30000 + "\n"],
                         ids=["bomb in a signal", "bomb in record", "alias inside itself", "deep nesting"])
def test_a_signals_file_with_an_alias_bomb_or_deep_nesting_is_refused(loop_members, tmp_path, body):
    ssp = write_zip(tmp_path / "loop.ssp", loop_members)
    signals = tmp_path / "loop.signals.yaml"
    signals.write_text(body)
    run = limited_cli("simulate", ssp, "--step", "0.01", "--out", tmp_path / "r.csv", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and str(signals) in run.stderr, run.stderr
    assert not (tmp_path / "r.csv").exists()


def test_anchors_used_normally_still_work(loop_members, tmp_path):
    ssp = write_zip(tmp_path / "loop.ssp", loop_members)
    (tmp_path / "loop.signals.yaml").write_text(
        "signals:\n  ctrl.q_des: &step {kind: step, time: 0.01, after: 1.0}\n  plant.tau_dist: *step\n")
    run = limited_cli("simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
