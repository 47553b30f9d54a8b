"""Divergence through the Python API: a run that leaves the flight envelope returns ``status == "diverged"``
with the reason and the time, and every recorded array up to that point — finite, never a silent NaN. The
exact times of each reason are checked in the core (``crates/nnftsmc-core/tests/reliability_divergence.rs``);
here the binding must carry them over faithfully."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import nnftsmc
from nnftsmc import scenarios
from nnftsmc.scenarios import Segment

SIM3 = scenarios.paper(3)
REASONS = {"non-finite", "tilt", "speed", "tracking-error", "saturation"}


def check_diverged(r: nnftsmc.SimulationResult) -> None:
    assert r.status == "diverged" and not r.completed
    assert r.divergence in REASONS
    # the run stopped at t = (samples flown) dt, and every sample up to then is there and finite
    assert r.diverged_at == pytest.approx(r.steps * r.dt, rel=1e-9)
    assert len(r.t) == r.steps
    np.testing.assert_allclose(r.t, np.arange(r.steps) * r.dt, rtol=0, atol=1e-9)
    for name in r._ARRAYS:
        assert np.all(np.isfinite(getattr(r, name))), name
    for name, v in r.diagnostics.items():
        assert np.all(np.isfinite(v)), name
    for key in ("rmse_norm", "steady_state_rms_norm", "saturation_fraction"):
        assert np.isfinite(r.metrics[key]), key


@pytest.mark.parametrize(
    "kwargs, reason",
    [
        # K1 dt = 1000: the discrete attitude loop is unstable
        (dict(gains={"attitude.k1": 1e6}), "tilt"),
        # R dt = 5: the position observer is unstable
        (dict(gains={"position.observer.r": 5000.0}), "speed"),
        # with the paper's gains (no actuator limits) the rigid body saturates its rotors while it reaches the
        # first reference point (its flight gains stay within the rotors: tests/test_flight_gains.py)
        (
            dict(plant="rigid-body", gains=nnftsmc.paper_gains("nn-nftsmc"), envelope={"max_saturation_time": 0.01}),
            "saturation",
        ),
    ],
)
def test_absurd_settings_diverge_loudly(kwargs, reason: str) -> None:
    r = nnftsmc.simulate(SIM3, **kwargs)
    check_diverged(r)
    assert r.divergence == reason
    if reason == "saturation":
        run = round(0.01 / r.dt)
        assert r.saturated[-run:].all()


@pytest.mark.parametrize("controller", nnftsmc.controllers())
def test_a_push_no_tilt_limited_controller_can_hold_is_a_reported_divergence(controller: str) -> None:
    # 30 m/s² sideways from t = 5 s: more than g tan(max tilt) for any tilt a flight stack allows
    push = (Segment.constant(0.0), Segment.constant(30.0, start=5.0))
    d = dataclasses.replace(SIM3.disturbance, linear=(push,) + tuple(SIM3.disturbance.linear[1:]))
    r = nnftsmc.simulate(SIM3.replace(disturbance=d), controller, envelope={"max_tracking_error": 1.0})
    check_diverged(r)
    assert 5.0 < r.diverged_at < 7.0, r.diverged_at
    assert r.divergence in ("tracking-error", "tilt")
    # inside the envelope up to the last recorded sample
    assert np.linalg.norm(r.position_error, axis=1).max() <= 1.0


def test_thinned_recording_keeps_the_status_and_the_metrics() -> None:
    full = nnftsmc.simulate(SIM3, gains={"position.observer.r": 5000.0})
    thin = nnftsmc.simulate(SIM3, gains={"position.observer.r": 5000.0}, sample_every=10)
    assert (thin.status, thin.divergence, thin.diverged_at, thin.steps) == (
        full.status, full.divergence, full.diverged_at, full.steps)
    assert len(thin.t) == -(-full.steps // 10)
    assert thin.metrics["rmse_norm"] == full.metrics["rmse_norm"]
