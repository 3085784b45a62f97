"""The plant's fast stepping gives the reference's bits: integrate() (RK4 stages unrolled on local floats, one loop
for the actuator loop and one for the ideal actuator) against n calls of rk4_step, the readable step that the C twin
mirrors; and the delay line's one-piece path against the general piece loop and the closed-form delayed command."""
import math
import random

import pytest

from plants.ArmPlant.arm_dynamics import DelayLine, PlantParams, integrate, rk4_step


def integrate_by_rk4_step(p, x, u_d, tau_dist, duration):
    """integrate() as n equal rk4_step's (its definition)."""
    if duration <= 0.0:
        return x
    n = p.substeps(duration)
    h = duration / n
    for _ in range(n):
        x = rk4_step(p, x, u_d, tau_dist, h)
    return (x[0], x[1], u_d, 0.0) if p.sea_wn == 0.0 else x


def bits(x):
    return tuple(float(v).hex() for v in x)  # hex tells -0.0 from 0.0


PARAMETER_SETS = [PlantParams(), PlantParams(sea_wn=0.0), PlantParams(sea_wn=0.0, mgl=1.5, b_visc=0.02, J=0.05),
                  PlantParams(mgl=-2.0, b_visc=0.3, J=3.0, sea_wn=900.0, sea_zeta=0.3),
                  PlantParams(sea_wn=40.0, sea_zeta=1.5, mgl=0.5)]
STATES = [(0.0, 0.0, 0.0, 0.0), (-0.0, -0.0, -0.0, -0.0), (0.3, -1.2, 0.7, -40.0), (-2.9, 5.0, -1.5, 300.0)]
DURATIONS = [1e-3, 0.37e-3, 2.5e-3, 0.02, 0.06, 1e-12, 0.0, -1e-3]  # long ones: h*k is felt in the last bit


@pytest.mark.parametrize("p", PARAMETER_SETS, ids=lambda p: f"wn{p.sea_wn:g}-mgl{p.mgl:g}")
def test_integrate_equals_n_rk4_steps_bit_for_bit(p):
    rng = random.Random(5)
    moved = 0
    drawn = [tuple(rng.uniform(-s, s) for s in (3.0, 10.0, 5.0, 500.0)) for _ in range(25)]
    for x in STATES + drawn:
        for duration in DURATIONS:
            for u_d, tau_dist in ((0.0, 0.0), (-0.0, 0.0), (1.3, -0.4), (rng.uniform(-5, 5), rng.uniform(-1, 1))):
                fast = integrate(p, x, u_d, tau_dist, duration)
                assert bits(fast) == bits(integrate_by_rk4_step(p, x, u_d, tau_dist, duration)), \
                    (p, x, u_d, tau_dist, duration)
                moved += bits(fast) != bits(x)
    assert moved > len(STATES) * 3 * 3  # the positive durations changed the state: not compared on no-ops


def test_the_bit_comparison_sees_one_ulp():
    """Must fail to be equal: one ulp more duration changes the result, so equal bits above mean the same arithmetic."""
    p, x = PlantParams(mgl=1.5), (0.3, -1.2, 0.7, -40.0)
    longer = math.nextafter(1e-3, 1.0)
    assert bits(integrate(p, x, 1.3, -0.4, longer)) != bits(integrate_by_rk4_step(p, x, 1.3, -0.4, 1e-3))


def pieces_by_the_general_loop(entries, t0, t1):
    """DelayLine.pieces without its one-piece shortcut, on a copy of the entries."""
    entries = list(entries)
    eps = 1e-9 * (t1 - t0)
    while len(entries) > 1 and entries[1][0] <= t0 + eps:
        entries.pop(0)
    pieces, start, value = [], t0, entries[0][1]
    for switch, next_value in entries[1:]:
        if switch >= t1 - eps:
            break
        pieces.append((switch - start, value))
        start, value = switch, next_value
    pieces.append((t1 - start, value))
    return pieces


@pytest.mark.parametrize("delay", [0.001, 0.003, 0.00137, 0.00237, 0.0004])
def test_delay_pieces_equal_the_general_loop_and_the_delayed_command(delay):
    h, line, one_piece, split = 1e-3, DelayLine(delay), 0, 0
    command = [math.sin(0.3 * n) if n % 7 else 0.0 for n in range(400)]  # repeats a value now and then
    for n in range(400):
        t0, t1 = n * h, (n + 1) * h
        line.push(t0, command[n])
        expected = pieces_by_the_general_loop(line.entries, t0, t1)
        got = line.pieces(t0, t1)
        assert got == expected, (n, got, expected)
        one_piece, split = one_piece + (len(got) == 1), split + (len(got) > 1)
        # closed form: just after t0 and just before t1, u_d is the command of step floor((t - delay) / h), 0 before
        for t, value in ((t0 + 1e-7, got[0][1]), (t1 - 1e-7, got[-1][1])):
            k = math.floor((t - delay) / h + 1e-6)
            assert value == (command[k] if k >= 0 else 0.0), (n, t)
        assert math.isclose(sum(d for d, _ in got), h, rel_tol=1e-9)
    on_grid = abs(delay / h - round(delay / h)) < 1e-9
    # on the grid every step takes the one-piece shortcut; off it, most steps are split at the switch
    assert (one_piece, split) == (400, 0) if on_grid else split > 300
