"""The issue's classes of bad input at the Python surface, each a ``ValueError`` (``ParameterError``) naming the
parameter — the ones ``test_errors.py`` and ``test_scenarios.py`` do not already walk: the NFTSM gain rules,
non-positive inertia and mass reaching a run, non-finite disturbances and references in scenarios, wrong array
shapes of times, and unknown scenario names."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import nnftsmc
from nnftsmc import scenarios
from nnftsmc.scenarios import Segment

NAN = math.nan
SIM3 = scenarios.paper(3)


def raises_naming(parameter: str, fn, *args, **kwargs) -> nnftsmc.ParameterError:
    with pytest.raises(ValueError) as info:
        fn(*args, **kwargs)
    assert isinstance(info.value, nnftsmc.ParameterError), type(info.value)
    assert info.value.parameter == parameter, (info.value.parameter, str(info.value))
    assert parameter in str(info.value)
    return info.value


_NFTSM_BAD_GAINS = [
    ("position.gamma2", 1.0),
    ("attitude.gamma2", 2.0),
    ("position.gamma1", 1.5),
    ("attitude.gamma1", 5.0 / 3.0),
    ("position.alpha", 0.0),
    ("attitude.beta", [1.0, -1.0, 1.0]),
    ("position.k1", -2.0),
    ("attitude_filter.b1", -1.0),
]
# keys of the observer and the network: NN-NFTSMC only (the known-bound law has neither)
_NN_BAD_GAINS = [("attitude.observer.r", 0.0), ("position.rbf.width", -1.0)]


@pytest.mark.parametrize(
    "controller, key, value",
    [(c, k, v) for c in ("nn-nftsmc", "nftsmc") for k, v in _NFTSM_BAD_GAINS]
    + [("nn-nftsmc", k, v) for k, v in _NN_BAD_GAINS],
)
def test_nftsm_gain_rules(controller: str, key: str, value) -> None:
    # the error names the key as it was set, not the nested field (`observer.r`, not `r`)
    e = raises_naming(key, nnftsmc.Controller, controller, gains={key: value})
    assert "gamma" not in key or "<" in str(e) or ">" in str(e)  # the rule is in the message
    raises_naming(key, nnftsmc.simulate, 3, controller, duration=0.01, gains={key: value})


def test_non_positive_mass_and_inertia_never_reach_a_run() -> None:
    a = nnftsmc.QuadrotorParams.preset("A")
    raises_naming("mass", a.replace, mass=0.0)
    raises_naming("inertia", a.replace, inertia=(1e-3, -1e-3, 1e-3))
    # a scenario's uncertainty may not make the true plant massless either
    raises_naming("mass_error", nnftsmc.simulate, SIM3.replace(mass_error=-1.0), duration=0.01)
    raises_naming("inertia_error", nnftsmc.simulate, SIM3.replace(inertia_error=(0.0, -1.2, 0.0)), duration=0.01)


def test_non_finite_disturbance_and_reference_in_a_scenario() -> None:
    bad = (Segment(start=0.0, poly=(NAN, 0.0, 0.0)),)
    d = dataclasses.replace(SIM3.disturbance, angular=(bad,) + tuple(SIM3.disturbance.angular[1:]))
    e = raises_naming("disturbance.angular[0]", nnftsmc.simulate, SIM3.replace(disturbance=d), duration=0.01)
    assert "finite" in str(e)
    t = dataclasses.replace(SIM3.trajectory, yaw=(Segment(start=0.0, sin=(1.0, math.inf, 0.0)),))
    raises_naming("reference.yaw", nnftsmc.simulate, SIM3.replace(trajectory=t), duration=0.01)
    raises_naming("velocity", nnftsmc.simulate,
                  SIM3.replace(initial=dataclasses.replace(SIM3.initial, velocity=(0.0, NAN, 0.0))), duration=0.01)


@pytest.mark.parametrize("t", [np.zeros((2, 2)), [[0.0, 1.0]], [0.0, NAN], [1j], np.array([0.5 + 0j])])
def test_times_must_be_finite_real_and_one_dimensional(t) -> None:
    with pytest.raises(ValueError):
        SIM3.reference(t)
    with pytest.raises(ValueError):
        SIM3.disturbance_at(t)


@pytest.mark.parametrize("name", ["paper3", "sim3", "nonexistent.toml", ""])
def test_unknown_scenario_names(name: str) -> None:
    raises_naming("scenario", nnftsmc.simulate, name)


@pytest.mark.parametrize("n", [0, 4, -1, 2**70])
def test_unknown_paper_numbers(n: int) -> None:
    with pytest.raises(ValueError, match="n"):
        nnftsmc.simulate(n)
    raises_naming("n", scenarios.builtin, n)
