"""Sensor noise from Python (``simulate(noise=...)``, ``simulate_batch(noise=...)``): the core's ``SensorNoise``."""

from __future__ import annotations

import numpy as np
import pytest

import nnftsmc

NOISE = {"position": 1e-3, "velocity": 5e-3, "attitude": 1e-3, "attitude_rate": 5e-3}


def test_noise_reaches_the_controller_and_only_the_controller() -> None:
    clean = nnftsmc.simulate(3, duration=5.0)
    noisy = nnftsmc.simulate(3, duration=5.0, noise={**NOISE, "seed": 7})
    # the controller reacts to what it measures: the commands differ, and chatter more
    assert not np.array_equal(clean.torque, noisy.torque)
    assert noisy.metrics["chattering"][1] > 2 * clean.metrics["chattering"][1]
    # the recorded state is the true one: 1 mm of white noise on it would give second differences of ~2e-3 m;
    # the true path's are a dt² (measured: 1.4e-5 m, the noisy commands' accelerations)
    jitter = np.abs(np.diff(noisy.position, n=2, axis=0)).max()
    assert jitter < 1e-4
    # and it still tracks within a few noise levels after the transient
    e = np.linalg.norm(noisy.position_error[noisy.t > 3.0], axis=1)
    assert e.max() < 5e-3


def test_zero_noise_is_no_noise_and_seeds_reproduce() -> None:
    clean = nnftsmc.simulate(3, duration=2.0)
    zero = nnftsmc.simulate(3, duration=2.0, noise={"position": 0.0, "seed": 123})
    np.testing.assert_array_equal(clean.position, zero.position)
    a = nnftsmc.simulate(3, duration=2.0, noise={**NOISE, "seed": 1})
    b = nnftsmc.simulate(3, duration=2.0, noise={**NOISE, "seed": 1})
    c = nnftsmc.simulate(3, duration=2.0, noise={**NOISE, "seed": 2})
    np.testing.assert_array_equal(a.position, b.position)
    assert not np.array_equal(a.position, c.position)


def test_batch_run_i_draws_from_seed_plus_i() -> None:
    batch = nnftsmc.simulate_batch([3, 3, 3], duration=1.0, noise={**NOISE, "seed": 10}, keep="trajectories")
    for i in range(3):
        alone = nnftsmc.simulate(3, duration=1.0, noise={**NOISE, "seed": 10 + i})
        assert batch.metrics["rmse_norm"][i] == alone.metrics["rmse_norm"]
        np.testing.assert_array_equal(batch.trajectory(i)["x"], alone.position[:, 0])
    # the three runs saw different noise
    assert len(set(batch.metrics["rmse_norm"].tolist())) == 3


@pytest.mark.parametrize(
    "noise, parameter",
    [
        ({"position": -1e-3}, "noise.position"),
        ({"velocity": float("nan")}, "noise.velocity"),
        ({"attitude_rate": float("inf")}, "noise.attitude_rate"),
        ({"seed": -1}, "noise.seed"),
        ({"seed": 1.5}, "noise.seed"),
        ({"acceleration": 1.0}, "noise.acceleration"),
        ([1e-3], "noise"),
    ],
)
def test_bad_noise_is_named(noise, parameter) -> None:
    for run in (nnftsmc.simulate, nnftsmc.simulate_batch):
        with pytest.raises(nnftsmc.ParameterError) as e:
            run(3, duration=0.1, noise=noise)
        assert e.value.parameter == parameter, (run.__name__, str(e.value))
