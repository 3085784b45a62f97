"""ArmPlant.fmu saves its whole state (delay line and noise generator included): get, step, set, step replays."""
import math

H = 1e-3
PARAMS = dict(mgl=1.5, b_visc=0.01, sea_delay=0.0025, enc_res=1e-4, noise_std=2e-4, seed=11)
OUTPUTS = ("q", "qd", "q_meas", "qd_meas", "tau_act")


def command(n):
    return 2.0 * math.sin(0.02 * n) + (1.0 if n % 40 < 20 else -1.0)


def run_from(p, first, last):
    rows = []
    for n in range(first, last):
        p.set(tau_cmd=command(n), tau_dist=0.1 * math.cos(0.05 * n))
        p.step(n * H, H)
        rows.append([p.get(name) for name in OUTPUTS])
    return rows


def test_get_step_set_step_replays_bit_for_bit(plant_fmu):
    p = plant_fmu.instance("p")
    try:
        p.initialize(**PARAMS)
        run_from(p, 0, 37)
        state = p.slave.getFMUstate()
        first = run_from(p, 37, 150)
        p.slave.setFMUstate(state)
        assert run_from(p, 37, 150) == first
        p.slave.setFMUstate(p.slave.deSerializeFMUstate(p.slave.serializeFMUstate(state)))
        assert run_from(p, 37, 150) == first
        p.slave.freeFMUstate(state)
    finally:
        p.free()


def test_two_plants_in_one_process_are_independent(plant_fmu):
    a, b, alone = (plant_fmu.instance(name) for name in ("a", "b", "alone"))
    try:
        a.initialize(**PARAMS)
        b.initialize(**{**PARAMS, "J": 5.0, "seed": 12})
        alone.initialize(**PARAMS)
        rows_a, rows_alone = [], []
        for n in range(200):
            for inst in (a, b, alone):
                inst.set(tau_cmd=command(n))
                inst.step(n * H, H)
            rows_a.append([a.get(name) for name in OUTPUTS])
            rows_alone.append([alone.get(name) for name in OUTPUTS])
        assert rows_a == rows_alone and b.get("q") != a.get("q")
    finally:
        for inst in (a, b, alone):
            inst.free()
