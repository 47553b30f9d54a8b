"""The gymnasium environment against the real gymnasium (skipped only when gymnasium is not installed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'nnftsmc[gym]')")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import nnftsmc  # noqa: E402
from nnftsmc.integrations.gym import ACTION_NAMES, ENV_ID, OBSERVATION_NAMES, TrackingEnv  # noqa: E402
from nnftsmc.scenarios import InitialState, Scenario, Segment, Trajectory  # noqa: E402

G = 9.81


def hover_scenario(duration: float = 2.0) -> Scenario:
    """At rest at 1 m, reference there, no disturbance, no uncertainty."""
    return Scenario(
        name="hover",
        duration=duration,
        trajectory=Trajectory(z=(Segment.constant(1.0),)),
        initial=InitialState(position=(0.0, 0.0, 1.0)),
    )


def run(env: TrackingEnv, action, seed: int = 0):
    obs, _ = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], []
    while True:
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return np.array(observations), np.array(rewards), infos, terminated, truncated


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_passes_gymnasiums_env_checker(mode):
    # through gymnasium.make, so that the environment has a spec and the checker's close check runs too
    env = gymnasium.make("nnftsmc.integrations.gym:" + ENV_ID, mode=mode)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),) == (15,)
    assert env.action_space.shape == (len(ACTION_NAMES),) == (4,)
    env.close()


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_deterministic_for_a_seed(mode):
    env = TrackingEnv(3, mode=mode, duration=0.5)
    rng = np.random.default_rng(3)
    actions = rng.uniform(-0.3, 0.3, (50, 4)).astype(np.float32)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, reward, terminated, truncated, _ = env.step(a)
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        return out

    first, again, other = episode(5), episode(5), episode(6)
    assert all(np.array_equal(a, b) for a, b in zip(first, again)) and len(first) == len(again)
    # the seed draws the initial position offset (±5 cm by default)
    assert not np.array_equal(first[0], other[0])
    assert np.max(np.abs(first[0][:3] - other[0][:3])) <= 0.1


def test_residual_mode_with_zero_action_flies_the_simulate_run():
    """The base NN-NFTSMC runs at every 1 ms plant step, as in ``simulate``: with no residual the environment
    reproduces the core's run of the paper's simulation 3 bit for bit (first 3 s, every 10th sample)."""
    env = TrackingEnv(3, mode="residual", initial_position_noise=0.0, duration=3.0)
    env.reset(seed=0)
    positions = [env.plant.position.copy()]
    attitudes = [env.plant.attitude.copy()]
    truncated = False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
        assert not terminated
        positions.append(env.plant.position.copy())
        attitudes.append(env.plant.attitude.copy())
    reference = nnftsmc.simulate(3, "nn-nftsmc", "paper", 1e-3, duration=3.0)
    assert len(positions) == 301 and info["t"] == pytest.approx(3.0)
    assert np.array_equal(np.array(positions[:-1]), reference.position[::10])
    assert np.array_equal(np.array(attitudes[:-1]), reference.attitude[::10])
    assert np.array_equal(info["command"], info["law_command"])


def test_residual_action_adds_the_documented_offset():
    env = TrackingEnv(3, mode="residual", residual_scale=0.2)
    env.reset(seed=1)
    a = np.array([0.5, -1.0, 0.25, 1.0], dtype=np.float32)
    _, _, _, _, info = env.step(a)
    p = nnftsmc.QuadrotorParams.preset("A")
    w2 = p.hover_rotor_speed**2
    scale = np.array(
        [
            p.hover_thrust,
            p.arm_length * p.thrust_coefficient * w2,
            p.arm_length * p.thrust_coefficient * w2,
            2 * p.drag_coefficient * w2,
        ]
    )
    assert np.allclose(info["command"] - info["law_command"], 0.2 * a.astype(float) * scale, rtol=1e-12, atol=1e-15)
    # out-of-range actions are clipped to the box
    _, _, _, _, info2 = env.step(np.array([5.0, 0, 0, 0], dtype=np.float32))
    assert info2["command"][0] - info2["law_command"][0] == pytest.approx(0.2 * p.hover_thrust, rel=1e-12)


def test_direct_mode_hover_thrust_holds_and_full_thrust_climbs_at_g():
    env = TrackingEnv(hover_scenario(), mode="direct", initial_position_noise=0.0)
    obs, rewards, infos, terminated, truncated = run(env, [0.0, 0.0, 0.0, 0.0])
    assert truncated and not terminated and len(rewards) == 200
    assert np.max(np.abs(obs)) == 0.0  # the weight exactly balanced, nothing else acting
    assert np.all(rewards == 1.0)
    assert infos[0]["command"][0] == pytest.approx(nnftsmc.QuadrotorParams.preset("A").hover_thrust)

    env.reset(seed=0)
    for _ in range(10):  # 0.1 s at U = 2 m g: net upward acceleration g, minus the drag Kft ż / m (0.1 %)
        obs, *_ = env.step(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert obs[2] == pytest.approx(0.5 * G * 0.1**2, rel=2e-3)
    assert obs[5] == pytest.approx(G * 0.1, rel=2e-3)

    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.0, 0.2, 0.0, 0.0], dtype=np.float32))
    assert obs[9] > 0 and obs[12] > 0  # a positive roll torque rolls positive


def test_leaving_the_envelope_terminates():
    env = TrackingEnv(hover_scenario(), mode="direct", initial_position_noise=0.0, max_position_error=0.5)
    obs, rewards, infos, terminated, truncated = run(env, [-1.0, 0.0, 0.0, 0.0])  # rotors off: free fall
    assert terminated and not truncated
    assert infos[-1]["reason"] == "tracking-error"
    # 0.5 m of free fall takes √(2 · 0.5 / g) = 0.319 s: the 32nd environment step
    assert len(rewards) == 32
    assert all(env.observation_space.contains(o) for o in obs)
    assert np.all(rewards >= -env.reward_action_weight) and np.all(rewards <= 1.0)
    # the reward is the documented function of the position error and the action
    e = infos[10]["position_error"]
    assert e > 0.05 and rewards[10] == pytest.approx(math.exp(-e / 0.2) - 0.01 * 1.0 / 4.0)


def test_rejects_what_it_cannot_fly():
    with pytest.raises(ValueError, match="set-point"):
        TrackingEnv(1)
    with pytest.raises(ValueError, match="mode"):
        TrackingEnv(3, mode="both")
    with pytest.raises(ValueError, match="action_repeat"):
        TrackingEnv(3, action_repeat=0)
    with pytest.raises(ValueError, match="dt"):
        TrackingEnv(3, dt=-1.0)
    with pytest.raises(ValueError, match="controller"):
        TrackingEnv(3, mode="residual", controller="nope")
    env = TrackingEnv(3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0, 0, 0], dtype=np.float32))
