"""`nn-nftsmc-st`, the continuous NN-NFTSMC, from Python: listed, its gains (super-twisting, gamma2, reference
smoothing) and their bad values, and what it does to the paper's chattering on a short flight."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nnftsmc

VARIANT = "nn-nftsmc-st"


def test_the_variant_is_a_named_controller_with_the_nn_nftsmc_keys():
    assert VARIANT in nnftsmc.controllers()
    g = nnftsmc.default_gains(VARIANT)
    assert set(g) == set(nnftsmc.default_gains("nn-nftsmc"))
    assert g["position.twisting_rate"] == [2.0, 2.0, 2.0] and g["attitude.gamma2"] == pytest.approx(1.2)
    # the smoother's pole is half the position loop's bandwidth sqrt(K1 gamma2)
    k1, g2 = g["position.k1"][0], g["position.gamma2"]
    assert g["reference_smoothing"] == pytest.approx(0.5 * math.sqrt(k1 * g2))
    # the paper's law keeps its switching term and raw reference
    p = nnftsmc.default_gains("nn-nftsmc")
    assert p["position.twisting_rate"] == [0.0] * 3 and p["reference_smoothing"] == 0.0 and p["position.network_input"] == 0.0


@pytest.mark.parametrize(
    "gains, parameter",
    [
        ({"position.twisting_rate": 1.0, "position.boundary_layer": 0.0}, "position.boundary_layer"),
        ({"attitude.twisting_rate": -1.0}, "attitude.twisting_rate"),
        ({"reference_smoothing": -0.5}, "reference_smoothing"),
        # refused while the gains are set: named as the binding names a bad entry of ``gains``
        ({"reference_smoothing": math.inf}, 'gains["reference_smoothing"]'),
        ({"position.network_input": 3}, 'gains["position.network_input"]'),
        ({"attitude.network_input": 0.5}, 'gains["attitude.network_input"]'),
        ({"attitude.twisting_rate": math.nan}, 'gains["attitude.twisting_rate"]'),
    ],
)
def test_bad_variant_gains_name_the_gain(gains, parameter):
    with pytest.raises(nnftsmc.ParameterError) as err:
        nnftsmc.simulate(3, VARIANT, gains=gains, duration=0.1)
    assert err.value.parameter == parameter


def test_the_circle_start_no_longer_spikes_the_torque():
    # sim 2's circle starts at 55 s with a 0.3 m step of x_d: the paper's law answers with ~10 N m, the
    # variant's smoother turns it into a transition
    window = {}
    for name in ("nn-nftsmc", VARIANT):
        r = nnftsmc.simulate(2, name, duration=57.0, sample_every=10)
        assert r.completed
        near = (r.t > 54.9) & (r.t < 56.0)
        window[name] = float(np.abs(r.torque[near]).max())
    assert window[VARIANT] < 0.1 * window["nn-nftsmc"], window
