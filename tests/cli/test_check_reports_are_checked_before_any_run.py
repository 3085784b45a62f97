"""`phd-cosim check`'s report paths (--junit, --markdown, --json) and --out are checked before any run: a folder,
an empty name (an unset $GITHUB_STEP_SUMMARY), a missing or unwritable folder, an input file, two reports on one
file, a name too long for its temporary twin: exit 2 and one line, in seconds, on a scenario whose run would take
minutes. A regular report file is replaced whole (a second run leaves one document, under /dev/shm too); a FIFO
gets the report once, in full; /dev/stdout gets it after the table. Every verdict SKIP is exit 3, not green;
--workers is bounded."""
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml
from lxml import etree

from cosim.platform.output_path import TEMPORARY_EXTRA

HYSTERESIS = {"name": "H", "kind": "hysteresis", "amplitude": 1.0, "omega": 6.283185307179586,
              "samples_per_period": 200,
              "settings": [{"name": "a", "k": 10.0, "beta": 0.5, "delta": 0.05, "nu": 0.05},
                           {"name": "b", "k": 10.0, "beta": 0.5, "delta": 0.05, "nu": 1.0}],
              "expect": [{"name": "area", "where": {"setting": "a"}, "metric": "dissipated_energy_J",
                          "near": "predicted", "rtol": 0.05},
                         {"name": "more", "where": {"setting": "b"}, "metric": "dissipated_energy_J",
                          "min": {"run": "a"}}]}
STEP = {"name": "S", "kind": "step", "nominal_inertia": 0.3, "inertias": [0.3], "target": 0.5,
        "simulation": {"step": 0.001, "stop_time": 0.3, "algorithm": "gauss-seidel"},
        "cases": [{"name": "m", "pd": {"k": 40.0, "b": 2.4}, "phd": {"match_pd": True, "delta": 0.01, "nu": 0.01}}]}


def check(*args, cwd=None, stdout=subprocess.PIPE, timeout=240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", "check", *map(str, args)], stdout=stdout,
                          stderr=subprocess.PIPE, text=True, cwd=cwd, timeout=timeout)


def scenario(folder: Path, data: dict, name="s.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def fmus(controller_fmu, plant_fmu) -> Path:
    folder = Path(controller_fmu.path).parent
    assert (folder / "PHDController.fmu").is_file() and (folder / "ArmPlant.fmu").is_file()
    return folder


def _slow(folder: Path) -> Path:
    """A scenario whose run takes minutes: a refusal that comes in seconds came before it."""
    return scenario(folder, {**HYSTERESIS, "samples_per_period": 10_000_000})


def _bad_paths(tmp: Path, path: Path) -> list:
    (tmp / "a folder").mkdir()
    (tmp / "plain").write_text("x")
    os.symlink(path, tmp / "link.xml")
    limit = os.pathconf(tmp, "PC_NAME_MAX") - TEMPORARY_EXTRA
    return [
        (["--junit", tmp / "a folder"], "--junit", "is a folder"),
        (["--junit", f"{tmp / 'not yet'}/"], "--junit", "is a folder"),
        (["--markdown", ""], "--markdown ''", "is empty"),
        (["--json", "   "], "--json '", "is empty"),  # one line: blanks shown collapsed
        (["--markdown", tmp / "missing" / "s.md"], "--markdown", "does not exist"),
        (["--json", tmp / "plain" / "r.json"], "--json", "is not a folder"),
        (["--junit", path], "--junit", "is the input"),
        (["--markdown", tmp / "link.xml"], "--markdown", "is the input"),
        (["--junit", tmp / "r.xml", "--json", tmp / "r.xml"], "--json", "is also --junit's file"),
        (["--json", tmp / ("é" * (limit // 2) + "x.json")], "--json", "bytes"),
        (["--json", "/proc/r.json"], "--json", "not writable"),
        (["--out", tmp / "plain"], "--out", "not a folder"),
    ]


def test_bad_report_paths_are_one_line_before_any_run(tmp_path):
    path = _slow(tmp_path)
    for args, option, words in _bad_paths(tmp_path, path):
        start = time.monotonic()
        run = check(path, *args, "--fmu-dir", tmp_path / "no fmus", timeout=60)
        seconds = time.monotonic() - start
        assert run.returncode == 2, (args, run.stderr)
        assert run.stderr.startswith(f"phd-cosim check: {option}") and words in run.stderr, (args, run.stderr)
        assert run.stderr.count("\n") == 1 and run.stdout == "", (args, run.stderr)
        assert seconds < 30, (args, seconds)
    assert path.read_text().startswith("amplitude") and not (tmp_path / "r.xml").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a mode-555 folder")
def test_a_read_only_folder_is_refused_before_any_run(tmp_path):
    path = _slow(tmp_path)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        run = check(path, "--markdown", locked / "s.md", timeout=60)
    finally:
        locked.chmod(0o755)
    assert run.returncode == 2 and "not writable" in run.stderr and run.stderr.count("\n") == 1, run.stderr


def test_reports_replace_a_regular_file_and_reach_a_fifo_once(tmp_path, fmus):
    path = scenario(tmp_path, HYSTERESIS)
    shm = Path("/dev/shm")  # a folder under /dev/: its files are regular files, replaced like any other
    folder = shm if shm.is_dir() and os.access(shm, os.W_OK) else tmp_path
    json_file, xml_file = folder / f"r25f.{os.getpid()}.json", folder / f"r25f.{os.getpid()}.xml"
    try:
        json_file.write_text('{"old": 1}\n' * 3)
        xml_file.write_text("<old/>" * 1000)
        fifo = tmp_path / "summary.fifo"
        os.mkfifo(fifo)
        got = []
        reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
        reader.start()
        for markdown in (fifo, tmp_path / "s.md"):  # the second run writes over the first one's reports
            run = check(path, "--json", json_file, "--junit", xml_file, "--markdown", markdown, "--fmu-dir", fmus)
            assert run.returncode == 0, run.stderr
        reader.join(30)
        assert got and got[0].startswith("## phd-cosim check") and got[0].count("## phd-cosim check") == 1
        assert "| H | a | master | area |" in got[0] and got[0].endswith("\n")
        assert json.loads(json_file.read_text())["counts"] == {"PASS": 2, "FAIL": 0, "SKIP": 0}
        assert etree.fromstring(xml_file.read_bytes()).get("tests") == "2"
        assert not [p for p in folder.iterdir() if p.name.startswith(f".r25f.{os.getpid()}")]  # no temporaries
    finally:
        json_file.unlink(missing_ok=True)
        xml_file.unlink(missing_ok=True)


def test_dev_stdout_gets_the_report_after_the_table(tmp_path, fmus):
    path = scenario(tmp_path, HYSTERESIS)
    log = tmp_path / "log.txt"
    with open(log, "w") as out:
        run = check(path, "--json", "/dev/stdout", "--fmu-dir", fmus, stdout=out)
    assert run.returncode == 0, run.stderr
    text = log.read_text()
    table, _, report = text.partition(" expectations in ")
    assert table.startswith("scenario") and "H         a" in table
    report = report[report.index("\n") + 1:]
    assert json.loads(report)["counts"]["PASS"] == 2


def test_nothing_checked_is_exit_3_and_one_real_check_is_green(tmp_path, fmus):
    skipped_only = scenario(tmp_path, {**STEP, "expect": [{"name": "agree", "hosts_agree": 1e-9}]})
    run = check(skipped_only, "--fmu-dir", fmus)
    assert run.returncode == 3, run.stderr
    assert "nothing was checked: all 2 verdicts were skipped" in run.stderr and run.stderr.count("\n") == 1
    assert run.stdout.count(" SKIP") == 2
    torque = {"name": "torque", "metric": "max_torque", "max": 1000.0}
    one_real = scenario(tmp_path, {**STEP, "expect": [{"name": "agree", "hosts_agree": 1e-9}, torque]}, "t.yaml")
    run = check(one_real, "--fmu-dir", fmus)
    assert run.returncode == 0 and " SKIP" in run.stdout and " PASS" in run.stdout, run.stdout + run.stderr


def test_a_host_that_runs_none_of_the_scenarios_checks_nothing(tmp_path, fmus):
    path = scenario(tmp_path, HYSTERESIS)  # hysteresis runs in the master only: --host ecos gives no verdict
    run = check(path, "--host", "ecos", "--fmu-dir", fmus)
    assert run.returncode == 3 and "no verdict for --host ecos" in run.stderr, run.stdout + run.stderr
    assert check(path, "--fmu-dir", fmus).returncode == 0


def test_workers_are_bounded_by_the_usable_cores(tmp_path, fmus):
    path = scenario(tmp_path, HYSTERESIS)
    refused = check(path, "--workers", "65", timeout=60)
    assert refused.returncode == 2 and "from 1 to 64" in refused.stderr and refused.stderr.count("\n") == 1
    cores = len(os.sched_getaffinity(0))
    run = check(path, "--workers", "18", "--fmu-dir", fmus)
    assert run.returncode == 0, run.stderr
    assert f"note: --workers 18: {cores} usable core" in run.stdout and f"so {min(cores, 18)} process" in run.stdout


def test_workers_above_the_cores_start_no_more_processes_than_cores(tmp_path, fmus):
    """Counted while it runs: a step scenario of 8 inertias with converged: 9 jobs, more than the cores."""
    import psutil

    many = {**STEP, "inertias": [0.2 + 0.1 * i for i in range(8)],
            "expect": [{"name": "c", "metric": "max_torque", "where": {"controller": "PD"}, "converged": 100.0}]}
    path = scenario(tmp_path, many)
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "check", str(path), "--workers", "18",
                                "--fmu-dir", str(fmus)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    most = 0
    try:
        while process.poll() is None:
            try:
                workers = [c for c in psutil.Process(process.pid).children(recursive=True)
                           if "resource_tracker" not in " ".join(c.cmdline())]
            except psutil.Error:
                workers = []
            most = max(most, len(workers))
            time.sleep(0.05)
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, out + err
    cores = len(os.sched_getaffinity(0))
    assert 1 <= most <= cores, (most, cores)
