"""50 joints (50 controllers, 50 plants, different inertias) in one system: each joint's result equals the same
joint simulated alone, bit for bit; two identical runs give identical tables."""
import numpy as np

from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.system import Component, Connection, System

CONFIG = SimulationConfig(stop_time=0.5, step=1e-3)
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}


def plant(j):
    return {"J": 0.1 + 0.05 * j, "mgl": 0.2, "enc_res": 1e-4, "noise_std": 1e-5, "seed": j}


def test_fifty_joints_equal_fifty_single_joints(controller_fmu, plant_fmu):
    components, connections = [], []
    for j in range(50):
        components += [Component(f"ctrl{j}", controller_fmu.path, CTRL), Component(f"plant{j}", plant_fmu.path,
                                                                                   plant(j))]
        connections += [Connection(f"plant{j}.q_meas", f"ctrl{j}.q"), Connection(f"plant{j}.qd_meas", f"ctrl{j}.qd"),
                        Connection(f"ctrl{j}.tau", f"plant{j}.tau_cmd")]
    together = simulate(System(tuple(components), tuple(connections), record=tuple(f"plant{j}.q" for j in range(50))),
                        CONFIG)
    for j in range(50):
        alone = simulate(standard_closed_loop(controller_fmu.path, plant_fmu.path, CTRL, plant(j), ("plant.q",)),
                         CONFIG)
        assert np.array_equal(together[f"plant{j}.q"], alone["plant.q"]), j
    assert len({together[f"plant{j}.q"][-1] for j in range(50)}) == 50  # 50 different joints


def test_two_identical_runs_give_identical_tables(controller_fmu, plant_fmu):
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, CTRL, plant(3))
    first, second = simulate(system, CONFIG), simulate(system, CONFIG)
    assert first.dtype == second.dtype and first.tobytes() == second.tobytes()
