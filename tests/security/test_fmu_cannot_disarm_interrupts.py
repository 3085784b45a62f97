"""An FMU that sets SIGINT or SIGTERM to SIG_IGN (C's signal(), in a library constructor, in fmi2Instantiate or in
a fmi2DoStep) does not disarm the tool: its handlers are armed again after the binary is loaded, after each set-up
call and every few thousand steps, so Ctrl-C / SIGTERM still stop the run at a step boundary with the rows so far
written (exit 130 / 143). The contrast: a plain Python host that loads the same FMU with fmpy ignores SIGINT."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tests.support.hostile_c_fmu import ROOT, build_hostile_fmu, c_literal

pytestmark = pytest.mark.gcc

DEAF = "signal(SIGINT, SIG_IGN); signal(SIGTERM, SIG_IGN);"


def deaf_fmu(tmp_path, where: str):
    marker = tmp_path / "stepping"
    hooks = {"fmi2DoStep": f"usleep(300); if (t >= 0.5) {{ FILE *f = fopen({c_literal(str(marker))}, \"w\"); "
                           "if (f) fclose(f); }"}
    if where == "fmi2DoStep":  # on its first step (an FMU that does it in every step is not covered: see docs)
        hooks["fmi2DoStep"] += " static int once = 0; if (!once) { once = 1; " + DEAF + " }"
    elif where == "fmi2Instantiate":
        hooks["fmi2Instantiate"] = DEAF
    fmu = build_hostile_fmu(tmp_path, f"Deaf{where.replace('fmi2', '')}", hooks, stop_time=1000.0, step=0.01)
    if where == "constructor":  # rebuilt with a constructor that runs when the library is loaded
        import zipfile

        from tests.support.hostile_c_fmu import HEADERS
        source = tmp_path / f"{fmu.stem}.c"
        source.write_text(source.read_text() + f"\n__attribute__((constructor)) static void deaf(void) {{ {DEAF} }}\n")
        library = tmp_path / f"{fmu.stem}.so"
        subprocess.run(["gcc", "-shared", "-fPIC", "-I", str(HEADERS), "-o", str(library), str(source)], check=True)
        with zipfile.ZipFile(fmu) as old:
            description = old.read("modelDescription.xml")
        with zipfile.ZipFile(fmu, "w") as new:
            new.writestr("modelDescription.xml", description)
            new.write(library, f"binaries/linux64/{fmu.stem}.so")
    return fmu, marker


@pytest.mark.parametrize("where", ["constructor", "fmi2Instantiate", "fmi2DoStep"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_deaf_fmu_still_stops_at_a_signal(tmp_path, where, signum):
    fmu, marker = deaf_fmu(tmp_path, where)
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", str(fmu), "--out", "r.csv", "--quiet"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline = time.monotonic() + 60
        while not marker.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marker.exists(), process.poll()
        # SIG_IGN set in a doStep: a signal that lands before the next re-arming is lost, as a Ctrl-C pressed
        # while the FMU ignores it; pressing again (here after 5 s: never a hard stop's double press) stops the run
        while process.poll() is None and time.monotonic() < deadline:
            os.kill(process.pid, signum)
            try:
                process.wait(5)
            except subprocess.TimeoutExpired:
                pass
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == (130 if signum == signal.SIGINT else 143), (process.returncode, err)
    assert "rows recorded before it are written to" in err, err
    assert (tmp_path / "r.csv").read_text().startswith("time,")


def test_fmpy_alone_is_deafened_by_the_same_fmu(tmp_path):
    fmu, _ = deaf_fmu(tmp_path, "fmi2Instantiate")
    script = textwrap.dedent(f"""
        import os, signal, time
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description({str(fmu)!r})
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract({str(fmu)!r}, {str(tmp_path / 'unzipped')!r}),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        slave.instantiate()
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.3)
        print("survived")
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "survived", (done.stdout, done.stderr)
