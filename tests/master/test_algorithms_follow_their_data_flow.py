"""Each algorithm records, on the chain source -> gain -> gain (tests/support/chain.py: x[n] = 1 + (n*h)**2,
y1 = k1*u1, y2 = k2*u2, direct feedthrough), the closed form its documentation states, in both loops; the step
from t_n sees u1 = x[n], u2 = k1*x[n-1] in both Jacobis (what differs is when rows are read)."""
import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from tests.support.chain import H, K1, K2, chain_source, chain_system, x

N = 8
n = np.arange(N + 1)
before = np.maximum(n - 1, 0)  # x[max(n-1, 0)]
twice_before = np.maximum(n - 2, 0)

CLOSED_FORMS = {  # algorithm: (y1[n], y2[n], u2[n])
    "gauss-seidel": (K1 * x(n), K1 * K2 * x(n), K1 * x(n)),
    "jacobi-exchange-after-step": (K1 * x(n), K1 * K2 * x(before), K1 * x(before)),
    "jacobi-exchange-before-step": (K1 * x(before), K1 * K2 * x(twice_before), K1 * x(twice_before)),
    "jacobi": (K1 * x(before), K1 * K2 * x(twice_before), K1 * x(twice_before)),  # the same, by its old name
}


@pytest.fixture(scope="module")
def chain(tmp_path_factory, gain_fmu):
    return chain_system(chain_source(tmp_path_factory.mktemp("chain")), gain_fmu)


@pytest.mark.parametrize("loop", ["python", "compiled"])
@pytest.mark.parametrize("algorithm", sorted(CLOSED_FORMS))
def test_each_algorithm_records_its_closed_form(chain, algorithm, loop):
    r = simulate(chain, SimulationConfig(stop_time=N * H, step=H, algorithm=algorithm, loop=loop, progress=False))
    y1, y2, u2 = CLOSED_FORMS[algorithm]
    assert np.array_equal(r["time"], n * H)
    assert np.array_equal(r["g1.y"], y1) and np.array_equal(r["g2.y"], y2) and np.array_equal(r["g2.u"], u2)


def test_the_two_jacobis_differ_by_one_step_of_the_source_per_row(chain):
    """Must-fail guard: the closed forms above are not one and the same: y1 differs by k1*(x[n-1] - x[n])."""
    after, old = (simulate(chain, SimulationConfig(stop_time=N * H, step=H, algorithm=a, progress=False))
                  for a in ("jacobi-exchange-after-step", "jacobi-exchange-before-step"))
    assert np.array_equal(old["g1.y"] - after["g1.y"], K1 * (x(before) - x(n)))
    assert np.all(old["g1.y"][1:] != after["g1.y"][1:])


def test_a_misspelt_algorithm_is_refused_with_a_did_you_mean():
    with pytest.raises(ValueError, match=r"algorithm = 'jacobi-after-step' is not known \(did you mean "
                                         r"'jacobi-exchange-after-step'"):
        SimulationConfig(stop_time=1.0, step=0.1, algorithm="jacobi-after-step").steps()
