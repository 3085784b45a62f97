"""ControllerParams.check refuses every out-of-range parameter with a message naming variable, value and range."""
import math

import pytest

from fmu_src.phd_law import ControllerParams, ParameterError

BAD = [
    (dict(k=-1.0), "k = -1.0", ">= 0"),
    (dict(beta=1.0), "beta = 1.0", "0 <= beta < 1"),
    (dict(beta=-0.1), "beta = -0.1", "0 <= beta < 1"),
    (dict(delta=-0.5), "delta = -0.5", ">= 0"),
    (dict(delta=0.0, law=1), "delta = 0.0", "> 0"),
    (dict(nu=-0.1), "nu = -0.1", ">= 0"),
    (dict(b=-2.0), "b = -2.0", ">= 0"),
    (dict(wc=-120.0), "wc = -120.0", ">= 0"),
    (dict(tau_max=-1.0), "tau_max = -1.0", ">= 0"),
    (dict(law=4), "law = 4", "1 (PHD), 2 (PD) or 3"),
    (dict(k=math.nan), "k = nan", "finite"),
    (dict(mgl_ff=math.inf), "mgl_ff = inf", "finite"),
]


@pytest.mark.parametrize("change,named,allowed", BAD)
def test_bad_parameter_is_refused_with_a_clear_message(change, named, allowed):
    with pytest.raises(ParameterError) as caught:
        ControllerParams(**change).check()
    assert named in str(caught.value) and allowed in str(caught.value), str(caught.value)


def test_delta_zero_is_fine_for_pd_and_hysteretic():
    assert ControllerParams(law=2, delta=0.0).check().law == 2
    assert ControllerParams(law=3, delta=0.0).check().law == 3


def test_table_one_rows_are_valid():
    for k, beta, delta, nu in [(1288.0, 0.57, 0.003, 0.001), (2727.0, 0.88, 0.003, 0.001),
                               (10770.0, 0.98, 0.003, 0.001), (81.81, 0.88, 0.05, 0.05), (52.79, 0.76, 0.314, 0.1)]:
        assert ControllerParams(k=k, beta=beta, delta=delta, nu=nu).check().k == k
