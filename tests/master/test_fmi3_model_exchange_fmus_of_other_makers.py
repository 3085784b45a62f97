"""The master integrates FMI 3.0 ME-only FMUs of other makers' kinds (tests/support/me_fmus3.py: the FMI 2.0 test
models of tests/support/me_fmus.py under an FMI 3.0 runtime) exactly as it integrates their FMI 2.0 twins: every test
of test_me_fmus_of_other_makers_master.py runs here again with the FMI 3.0 FMUs in place of the FMI 2.0 ones (the
fixtures me_<kind>_fmu are overridden), against the same closed forms and fmpy.simulate_fmu: the bouncing ball's
state events, the stair's time events (nextEventTime), step events (fmi3CompletedIntegratorStep), the oscillator
with CVode, dopri5 and RK4 (contract 1 bit for bit), the stiff system, the feedthrough ME FMU between FMI 2.0
co-simulation FMUs, the command line, and the failure FMUs (a NaN derivative or indicator, an event iteration that
never converges, a finite-time blow-up: exit 1, rows kept, one line). Beside them: the FMI 3.0 twins give the FMI
2.0 twins' rows bit for bit under the master and under fmpy, and each passes `fmpy validate`."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from cosim import Component, SimulationConfig, System, simulate
from cosim.master.fmi import instantiate
from cosim.master.fmi.fmi3_me import FmuModel3
from tests.master.test_me_fmus_of_other_makers_master import *  # noqa: F401,F403 - the FMI 2.0 tests, run again here
from tests.support.fmi_host import Fmu
from tests.support.me_fmus import build_me_fmu
from tests.support.me_fmus3 import KINDS, build_me_fmu3

pytestmark = [pytest.mark.timeout(300), pytest.mark.gcc]


def _fmi3_fixture(kind: str):
    @pytest.fixture(scope="module", name=f"me_{kind}_fmu")
    def fixture(fmu_dir) -> Fmu:
        return Fmu(build_me_fmu3(kind, fmu_dir))

    fixture.__doc__ = f"The FMI 3.0 ME-only test FMU {kind!r} (tests/support/me_fmus3.py), in place of the FMI 2.0 one."
    return fixture


for _kind in KINDS:
    globals()[f"me_{_kind}_fmu"] = _fmi3_fixture(_kind)


def test_the_fixtures_here_are_the_fmi3_fmus(me_bouncing_ball_fmu, me_stair_fmu):
    """Must hold for the tests above to be about FMI 3.0: the overridden fixtures give FMI 3.0 ME-only FMUs, which
    the master runs with the FMI 3.0 model-exchange adapter."""
    for fmu in (me_bouncing_ball_fmu, me_stair_fmu):
        assert fmu.md.fmiVersion == "3.0" and fmu.md.modelExchange is not None and fmu.md.coSimulation is None
        instance = instantiate("m", fmu.path)
        try:
            assert isinstance(instance, FmuModel3)
        finally:
            instance.free()


@pytest.mark.parametrize("kind", KINDS)
def test_fmpy_validate_finds_no_problem(fmu_dir, kind):
    assert validate_fmu(str(build_me_fmu3(kind, fmu_dir))) == []


SOLVERS = [{"solver": "cvode", "rtol": 1e-9}, {"solver": "dopri5", "rtol": 1e-9}, {"solver": "rk4", "rk4_step": 1e-3},
           {"solver": "euler", "rk4_step": 1e-4}]


@pytest.mark.parametrize("kind, stop_time, start", [("bouncing_ball", 3.0, {}), ("stair", 5.0, {}),
                                                    ("oscillator", 10.0, {"u": 0.8}), ("step_event", 4.5, {}),
                                                    ("feedthrough", 5.0, {"u": 1.5})])
@pytest.mark.parametrize("solver", SOLVERS, ids=[s["solver"] for s in SOLVERS])
def test_the_master_gives_the_fmi2_twins_rows_bit_for_bit(fmu_dir, kind, stop_time, start, solver):
    rows = []
    for build in (build_me_fmu, build_me_fmu3):
        system = System(components=(Component("m", build(kind, fmu_dir), start),))
        rows.append(simulate(system, SimulationConfig(stop_time=stop_time, step=0.01, progress=False, **solver)))
    fmi2, fmi3 = rows
    assert fmi2.dtype.names == fmi3.dtype.names and len(fmi2) == len(fmi3) == round(stop_time / 0.01) + 1
    assert all(fmi2[n].tobytes() == fmi3[n].tobytes() for n in fmi2.dtype.names)
    assert any(np.ptp(fmi3[n]) > 0.1 for n in fmi3.dtype.names if n != "time")  # not two flat lines


@pytest.mark.parametrize("kind", ["bouncing_ball", "stair", "oscillator", "stiff", "feedthrough", "step_event"])
def test_fmpy_gives_the_fmi2_twins_rows_bit_for_bit(fmu_dir, kind):
    fmi2, fmi3 = (simulate_fmu(str(build(kind, fmu_dir)), fmi_type="ModelExchange")
                  for build in (build_me_fmu, build_me_fmu3))
    assert len(fmi2) == len(fmi3) > 100 and all(np.array_equal(fmi2[n], fmi3[n]) for n in fmi2.dtype.names)
