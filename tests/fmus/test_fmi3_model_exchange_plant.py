"""ArmPlant_fmi3.fmu's FMI 3.0 ModelExchange interface (beside its CoSimulation one): the FMI 2.0 ME plant's states,
derivatives and structure in FMI 3.0's form; under fmpy.simulate_fmu(fmi_type='ModelExchange') its rows equal the
FMI 2.0 ME plant's bit for bit (CVode and Euler, with and without the delay line and the encoder); the closed forms
the FMI 2.0 ME plant is held to (tests/models/test_plant_model_exchange.py: those tests run here again on the FMI
3.0 plant); directional derivatives equal FMI 2.0's; FMU states replay bit for bit; calls of the other interface
or mode are refused with a message. Must-fail cases where a check could pass vacuously."""
from __future__ import annotations

import math
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_void_p

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave

from tests.models.model_exchange_host import MeInstance
from tests.models.test_plant_model_exchange import (  # noqa: F401 - run again here, on the FMI 3.0 plant
    table, test_a_small_angle_damped_pendulum_is_the_linear_oscillator,
    test_constant_torque_on_a_free_inertia_is_the_parabola,
    test_the_applied_torque_switches_exactly_sea_delay_after_the_command,
    test_the_encoder_noise_is_drawn_per_sample_and_seeded,
    test_the_encoder_reading_is_a_staircase_with_steps_at_the_sample_times,
    test_the_sea_torque_is_the_delayed_second_order_step_response)
from tests.support.fmi3_fixtures import controller_clocked_fmu, controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = pytest.mark.gcc
STATES = ("q", "qd", "sea_torque", "sea_torque_rate")
DERIVATIVES = tuple(f"der({s})" for s in STATES)
OUTPUTS = ["q", "qd", "q_meas", "qd_meas", "tau_act"]


@pytest.fixture(scope="module", name="plant_native_fmu")
def the_fmi3_plant_in_place_of_the_fmi2_one(plant_fmi3_fmu):
    """The FMI 2.0 ME plant tests imported above run on ArmPlant_fmi3.fmu."""
    return plant_fmi3_fmu


def test_the_imported_tests_run_on_the_fmi3_plant(plant_native_fmu):
    """Must hold for the imported FMI 2.0 tests to be about FMI 3.0."""
    assert plant_native_fmu.md.fmiVersion == "3.0" and plant_native_fmu.path.name == "ArmPlant_fmi3.fmu"


class Me3:
    """One FMI 3.0 model-exchange instance of ArmPlant_fmi3.fmu; `messages` collects its log calls."""

    def __init__(self, fmu, name: str = "me3"):
        self.fmu, self.messages, self.nx = fmu, [], 4
        self.model = FMU3Model(guid=fmu.md.guid, unzipDirectory=fmu.unzipped,
                               modelIdentifier=fmu.md.modelExchange.modelIdentifier, instanceName=name)
        self.model.instantiate(loggingOn=True, logMessage=lambda env, status, category, message:
                               self.messages.append((status, message.decode())))
        self.next_event = None

    def set(self, **values) -> None:
        for name, value in values.items():
            if self.fmu.type[name] == "Int32":
                self.model.setInt32([self.fmu.vr[name]], [int(value)])
            else:
                self.model.setFloat64([self.fmu.vr[name]], [float(value)])

    def get(self, *names) -> list[float]:
        return self.model.getFloat64([self.fmu.vr[n] for n in names])

    def initialize(self, start_time: float = 0.0, **values) -> None:
        self.set(**values)
        self.model.enterInitializationMode(startTime=start_time)
        self.model.exitInitializationMode()
        self.update()

    def update(self) -> None:
        needed, terminate, _, changed, defined, next_time = self.model.updateDiscreteStates()
        assert not needed and not terminate and not changed
        self.next_event = next_time if defined else None
        self.model.enterContinuousTimeMode()

    def event(self) -> None:
        self.model.enterEventMode()
        self.update()

    @property
    def x(self) -> np.ndarray:
        buffer = (c_double * 4)()
        self.model.getContinuousStates(buffer, 4)
        return np.array(buffer[:])

    @x.setter
    def x(self, value) -> None:
        self.model.setContinuousStates((c_double * 4)(*value), 4)

    def f(self, t: float, x) -> np.ndarray:
        self.model.setTime(t)
        self.x = x
        buffer = (c_double * 4)()
        self.model.getContinuousStateDerivatives(buffer, 4)
        return np.array(buffer[:])

    def free(self) -> None:
        self.model.terminate()
        self.model.freeInstance()


# ---- the description ----

def test_the_description_declares_states_derivatives_nominals_and_structure(plant_fmi3_fmu, plant_native_fmu_fmi2):
    md, md2 = plant_fmi3_fmu.md, plant_native_fmu_fmi2.md
    me = md.modelExchange
    assert me is not None and md.coSimulation is not None and me.modelIdentifier == md.coSimulation.modelIdentifier
    assert me.canGetAndSetFMUstate and me.canSerializeFMUstate and me.needsCompletedIntegratorStep
    assert md.numberOfContinuousStates == 4 and md.numberOfEventIndicators == 0 and not md.eventIndicators
    assert [d.variable.name for d in md.derivatives] == list(DERIVATIVES)
    assert [d.variable.derivative.name for d in md.derivatives] == list(STATES)
    by_name = {v.name: v for v in md.modelVariables}
    assert [float(by_name[s].nominal) for s in STATES] == [1.0, 1.0, 10.0, 1e3]
    depends = {d.variable.name: {k.name for k in d.dependencies} for d in md.derivatives}
    depends2 = {d.variable.name: {k.name for k in d.dependencies} for d in md2.derivatives}
    assert depends == depends2 and depends["der(qd)"] == {"q", "qd", "sea_torque", "tau_cmd", "tau_dist"}
    outputs = {o.variable.name: {k.name for k in o.dependencies} for o in md.outputs}
    assert outputs == {o.variable.name: {k.name for k in o.dependencies} for o in md2.outputs}
    assert {u.variable.name for u in md.initialUnknowns} >= set(STATES) | set(DERIVATIVES)
    vrs = [v.valueReference for v in md.modelVariables]
    assert len(vrs) == len(set(vrs)) and by_name["time"].valueReference not in {v.valueReference for v in
                                                                                    md2.modelVariables}


@pytest.fixture(scope="module")
def plant_native_fmu_fmi2(fmu_dir):
    from cosim.fmus.plant_build import build_plant_native
    from tests.support.fmi_host import Fmu

    return Fmu(build_plant_native(fmu_dir))


def test_the_controllers_stay_co_simulation_only(controller_fmi3_fmu, controller_clocked_fmu):
    for fmu in (controller_fmi3_fmu, controller_clocked_fmu):
        assert fmu.md.modelExchange is None and fmu.md.coSimulation is not None


# ---- fmpy's ModelExchange simulation: the FMI 2.0 ME plant's rows bit for bit ----

CASES = {"defaults": {}, "ideal_no_delay": {"sea_wn": 0.0, "sea_delay": 0.0, "mgl": 4.0},
         "encoder_noise_delay": {"enc_res": 1e-3, "noise_std": 1e-4, "sea_delay": 0.0023, "sample_period": 0.0015,
                                 "seed": 7}}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("solver", ["CVode", "Euler"])
def test_fmpy_model_exchange_gives_the_fmi2_me_plants_rows_bit_for_bit(plant_fmi3_fmu, plant_native_fmu_fmi2, case,
                                                                       solver):
    inputs = table((0.0, 0.0), (0.1, 0.0), (0.1, 1.0), (0.6, 1.0), (0.6, -2.0), (1.0, -2.0))
    options = dict(fmi_type="ModelExchange", solver=solver, stop_time=1.0, output_interval=1e-3, input=inputs,
                   start_values=CASES[case], output=OUTPUTS)
    options.update(relative_tolerance=1e-10) if solver == "CVode" else options.update(step_size=2e-4)
    fmi2, fmi3 = (simulate_fmu(str(fmu.path), **options) for fmu in (plant_native_fmu_fmi2, plant_fmi3_fmu))
    assert len(fmi2) == len(fmi3) >= 1001
    assert all(fmi2[n].tobytes() == fmi3[n].tobytes() for n in fmi2.dtype.names)
    assert np.ptp(fmi3["q"]) > 0.1 and np.ptp(fmi3["tau_act"]) > 1.0  # a moving arm, a switching torque


def test_fmpy_model_exchange_follows_the_fmi3_co_simulation_plant(plant_fmi3_fmu):
    """The same FMU's two interfaces under the same inputs (as the FMI 2.0 ME plant against its CS twin)."""
    inputs = table((0.0, 0.0), (0.1, 0.0), (0.1, 1.0), (1.0, 1.0))
    me = simulate_fmu(str(plant_fmi3_fmu.path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                      stop_time=1.0, output_interval=1e-3, input=inputs, output=["q", "tau_act"], record_events=False)
    cs = simulate_fmu(str(plant_fmi3_fmu.path), fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                      step_size=1e-3, input=inputs, output=["q", "tau_act"])
    assert np.array_equal(cs["time"], me["time"]) and np.ptp(me["q"]) > 1.0
    assert np.abs(me["q"] - cs["q"]).max() < 1e-10


# ---- directional derivatives, FMU states ----

def test_directional_derivatives_equal_the_fmi2_me_plants(plant_fmi3_fmu, plant_native_fmu_fmi2):
    """At the same state and inputs, fmi3GetDirectionalDerivative gives fmi2GetDirectionalDerivative's Jacobian
    (itself held to finite differences in tests/models/test_plant_model_exchange.py), bit for bit."""
    params = {"mgl": 3.0, "b_visc": 0.4, "sea_delay": 0.0, "tau_cmd": 1.5, "tau_dist": 0.2}
    x0 = [0.7, -1.3, 4.0, 250.0]
    unknowns = [*DERIVATIVES, "q", "qd", "q_meas", "qd_meas", "tau_act"]
    knowns = [*STATES, "tau_cmd", "tau_dist"]
    jacobians = []
    for host, fmu in ((MeInstance, plant_native_fmu_fmi2), (Me3, plant_fmi3_fmu)):
        me = host(fmu)
        me.initialize(**params)
        me.x = x0
        columns = [me.model.getDirectionalDerivative([fmu.vr[u] for u in unknowns], [fmu.vr[k] for k in knowns],
                                                     [1.0 if k == known else 0.0 for k in knowns]) for known in knowns]
        jacobians.append(np.array(columns).T)
        me.free()
    assert jacobians[0].tobytes() == jacobians[1].tobytes() and np.count_nonzero(jacobians[1]) >= 5
    i, j = unknowns.index("der(qd)"), knowns.index("q")
    assert jacobians[1][i, j] == -3.0 * math.cos(0.7) / 0.187


def run_on(me: Me3, t0: float, steps: int, h: float = 1e-3) -> np.ndarray:
    """Explicit Euler over `steps` steps of h from t0 with a changing command and events where they fall."""
    rows, t = [], t0
    for _ in range(steps):
        me.set(tau_cmd=math.sin(37.0 * t) * 3.0)
        me.event()
        x = me.x + h * me.f(t, me.x)
        t = t + h
        me.model.setTime(t)
        me.x = x
        if me.next_event is not None and me.next_event <= t + 1e-12:
            me.event()
        rows.append(me.get(*OUTPUTS))
    return np.array(rows)


def test_state_get_set_and_serialize_replay_bit_for_bit(plant_fmi3_fmu):
    me = Me3(plant_fmi3_fmu)
    me.initialize(sea_delay=0.0023, noise_std=1e-3, enc_res=1e-4, seed=3, mgl=1.0, sample_period=0.0015)
    run_on(me, 0.0, 50)
    state = me.model.getFMUState()
    serialized = me.model.serializeFMUState(state)
    first = run_on(me, 0.05, 40)
    me.model.setFMUState(state)
    again = run_on(me, 0.05, 40)
    me.model.setFMUState(me.model.deserializeFMUState(serialized))
    restored = run_on(me, 0.05, 40)
    assert first.tobytes() == again.tobytes() == restored.tobytes()
    assert run_on(me, 0.09, 40).tobytes() != first.tobytes()  # must fail: without a restore it goes on elsewhere
    me.model.freeFMUState(state)
    me.free()


def cs_instance(fmu):
    messages = []
    cs = FMU3Slave(guid=fmu.md.guid, unzipDirectory=fmu.unzipped, modelIdentifier=fmu.md.coSimulation.modelIdentifier,
                   instanceName="cs")
    cs.instantiate(loggingOn=True, logMessage=lambda env, status, category, message:
                   messages.append((status, message.decode())))
    cs.enterInitializationMode(startTime=0.0)
    cs.exitInitializationMode()
    return cs, messages


def test_a_co_simulation_state_is_refused_by_a_model_exchange_instance(plant_fmi3_fmu):
    cs, _ = cs_instance(plant_fmi3_fmu)
    serialized = cs.serializeFMUState(cs.getFMUState())
    me = Me3(plant_fmi3_fmu)
    me.initialize()
    with pytest.raises(FMICallException):
        me.model.deserializeFMUState(serialized)
    assert any("other interface" in text for _, text in me.messages), me.messages
    me.free()


# ---- refusals ----

def raw(fmu, name: str, *argtypes):
    function = getattr(fmu.dll, name)
    function.argtypes, function.restype = [c_void_p, *argtypes], c_int
    return function


def test_calls_of_the_other_interface_or_mode_are_refused_with_a_message(plant_fmi3_fmu):
    me = Me3(plant_fmi3_fmu)
    me.initialize()
    dx = (c_double * 4)()
    flags = [c_bool() for _ in range(3)]
    error = 3  # fmi3Error
    do_step = raw(me.model, "fmi3DoStep", c_double, c_double, c_bool, POINTER(c_bool), POINTER(c_bool),
                  POINTER(c_bool), POINTER(c_double))
    assert do_step(me.model.component, 0.0, 1e-3, True, *(byref(f) for f in flags), byref(c_double())) == error
    with pytest.raises(FMICallException):
        me.model.updateDiscreteStates()  # in Continuous-Time Mode
    me.model.enterEventMode()
    with pytest.raises(FMICallException):
        me.model.setContinuousStates((c_double * 4)(), 4)  # in Event Mode
    with pytest.raises(FMICallException):
        me.model.setTime(0.5)  # in Event Mode: time advances in Continuous-Time Mode only
    with pytest.raises(FMICallException):
        me.model.getContinuousStateDerivatives(dx, 3)  # the model has 4
    texts = " | ".join(text for _, text in me.messages)
    for said in ("fmi3DoStep is a co-simulation function", "fmi3UpdateDiscreteStates is not allowed in "
                 "Continuous-Time Mode", "fmi3SetContinuousStates is not allowed in Event Mode",
                 "fmi3SetTime is not allowed in Event Mode", "asked for 3 derivatives; the model has 4"):
        assert said in texts, texts
    me.update()
    assert (me.model.getNumberOfContinuousStates(), me.model.getNumberOfEventIndicators()) == (4, 0)
    me.free()
    cs, messages = cs_instance(plant_fmi3_fmu)
    get_dx = raw(cs, "fmi3GetContinuousStateDerivatives", POINTER(c_double), c_size_t)
    assert get_dx(cs.component, dx, 4) == error
    assert any("fmi3GetContinuousStateDerivatives is a model-exchange function" in text for _, text in messages)


def test_a_non_finite_input_is_discarded_with_the_time(plant_fmi3_fmu):
    me = Me3(plant_fmi3_fmu)
    me.initialize()
    me.model.setTime(0.25)
    me.set(tau_dist=math.nan)
    with pytest.raises(FMICallException):
        me.model.getContinuousStateDerivatives((c_double * 4)(), 4)
    assert any("input tau_dist = nan is not finite" in t and "t = 0.25 s" in t for _, t in me.messages), me.messages


def test_the_parameters_are_checked_at_the_end_of_initialization(plant_fmi3_fmu):
    for values, says in (({"J": -1.0}, "parameter J = -1.0 is not allowed; the inertia must be > 0"),
                         ({"sample_period": 0.0, "enc_res": 1e-4}, "parameter sample_period = 0.0 is not allowed")):
        me = Me3(plant_fmi3_fmu)
        me.set(**values)
        me.model.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            me.model.exitInitializationMode()
        assert any(says in t for _, t in me.messages), me.messages
