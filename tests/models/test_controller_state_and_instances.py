"""Instances of PHDController.fmu are independent, and get-state / set-state replays bit for bit."""
import numpy as np

H = 1e-3
NAMES = ("q_des", "qd_des", "q", "qd")
PARAMS = dict(law=1, k=81.81, beta=0.88, delta=0.05, nu=0.05, wc=120.0)


def inputs(n):
    t = n * H
    return dict(zip(NAMES, (1.0, 0.0, 0.8 * np.sin(9 * t), 7.2 * np.cos(9 * t) + np.sin(300 * t))))


def test_two_instances_keep_independent_states(controller_fmu):
    a, b, alone = (controller_fmu.instance(name) for name in ("a", "b", "alone"))
    try:
        a.initialize(**PARAMS, **inputs(0))
        b.initialize(**{**PARAMS, "k": 10.0}, **inputs(0))
        alone.initialize(**PARAMS, **inputs(0))
        taus_a, taus_alone = [], []
        for n in range(300):
            a.set(**inputs(n)); b.set(**{k: -v for k, v in inputs(n).items()}); alone.set(**inputs(n))
            a.step(n * H, H); b.step(n * H, H); alone.step(n * H, H)
            taus_a.append(a.get("tau")); taus_alone.append(alone.get("tau"))
        assert taus_a == taus_alone
        assert b.get("tau") != a.get("tau")
    finally:
        for i in (a, b, alone):
            i.free()


def test_get_state_step_set_state_step_replays_bit_for_bit(controller_fmu):
    c = controller_fmu.instance("c")
    try:
        c.initialize(**PARAMS, **inputs(0))
        for n in range(50):
            c.set(**inputs(n)); c.step(n * H, H)
        state = c.slave.getFMUstate()
        first = []
        for n in range(50, 120):
            c.set(**inputs(n)); c.step(n * H, H); first.append(c.get("tau"))
        c.slave.setFMUstate(state)
        again = []
        for n in range(50, 120):
            c.set(**inputs(n)); c.step(n * H, H); again.append(c.get("tau"))
        assert first == again
        serialized = c.slave.serializeFMUstate(state)
        c.slave.setFMUstate(c.slave.deSerializeFMUstate(serialized))
        third = []
        for n in range(50, 120):
            c.set(**inputs(n)); c.step(n * H, H); third.append(c.get("tau"))
        assert third == first
        c.slave.freeFMUstate(state)
    finally:
        c.free()
