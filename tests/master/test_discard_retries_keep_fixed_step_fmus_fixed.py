"""--discard-retries takes substeps h/2, h/4, ...: a component whose model description says it cannot take steps of
another size (canHandleVariableCommunicationStepSize="false", or not declared: FMI 2.0's default) is refused in one
line before the first step, wherever it sits in the system. The contrast: with the capability declared it is not
refused for it (StairFmu declares it and is retried in tests/master/test_discarded_steps_are_retried)."""
from __future__ import annotations

import pytest

from cosim.errors import ConfigurationError
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, System
from tests.support.hostile_c_fmu import build_hostile_fmu, run_cli

pytestmark = pytest.mark.gcc

STATE = 'canGetAndSetFMUstate="true"'


@pytest.mark.parametrize("declared", ['canHandleVariableCommunicationStepSize="false"', ""])
@pytest.mark.parametrize("position", [0, 1])
def test_a_fixed_step_fmu_is_refused_for_discard_retries(tmp_path, stair_fmu, declared, position):
    fixed = build_hostile_fmu(tmp_path, "FixedStep", co_simulation=f"{STATE} {declared}")
    components = [Component("stair", stair_fmu.path), Component("fixed", fixed)]
    if position:
        components.reverse()
    with pytest.raises(ConfigurationError) as refused:
        simulate(System(components=tuple(components)), SimulationConfig(stop_time=0.01, step=1e-3, discard_retries=2))
    assert "component 'fixed' cannot take steps of another size" in str(refused.value)
    assert simulate(System(components=tuple(components)), SimulationConfig(stop_time=0.01, step=1e-3)).size == 11


def test_the_cli_refuses_it_in_one_line(tmp_path):
    fixed = build_hostile_fmu(tmp_path, "FixedStepCli", co_simulation=f'{STATE} '
                              'canHandleVariableCommunicationStepSize="false"')
    done = run_cli("simulate", fixed, "--discard-retries", "3", "--out", "r.csv", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    line, = done.stderr.splitlines()
    assert "canHandleVariableCommunicationStepSize is false" in line and "FixedStepCli" in line
    assert not (tmp_path / "r.csv").exists()


def test_a_variable_step_fmu_is_not_refused_for_it(tmp_path):
    variable = build_hostile_fmu(tmp_path, "VariableStep", co_simulation=f'{STATE} '
                                 'canHandleVariableCommunicationStepSize="true"')
    done = run_cli("simulate", variable, "--discard-retries", "3", "--out", "r.csv", cwd=tmp_path)
    assert "cannot take steps of another size" not in done.stderr, done.stderr
