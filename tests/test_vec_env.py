"""The vector environment (``TrackingVectorEnv``) against ``simulate``, the single ``TrackingEnv`` and the real
gymnasium; bad input; Ctrl-C. Skipped only when gymnasium is not installed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'nnftsmc[gym]')")

import nnftsmc  # noqa: E402
from nnftsmc.integrations.gym import TrackingEnv, TrackingVectorEnv  # noqa: E402
from nnftsmc.scenarios import Payload, Uncertainty  # noqa: E402

STATE_KEYS = ("position", "velocity", "attitude", "attitude_rate")
# wide: the envelope is not what the identity runs test
WIDE = dict(max_position_error=10.0, max_rate=1e3, max_tilt=1.5)


def _scenarios():
    sim2 = nnftsmc.scenarios.paper(2)
    sim3 = nnftsmc.scenarios.paper(3)
    payload = sim3.replace(name="sim3-payload", uncertainty=Uncertainty(payload=Payload(time=0.4, mass_fraction=0.2)))
    heavy = nnftsmc.QuadrotorParams.preset("A").replace(mass=1.1 * nnftsmc.QuadrotorParams.preset("A").mass)
    return [sim3, sim2, payload, sim3], [None, None, None, heavy]


@pytest.mark.parametrize(
    "plant, controller, noise, repeat",
    [
        ("paper", "nn-nftsmc", None, 10),
        ("rigid-body", "nn-nftsmc", None, 1),
        ("rigid-body", "nn-nftsmc", "ekf-mocap", 7),
        ("paper", "px4", "mocap", 5),
        ("rigid-body", "nftsmc", None, 10),
    ],
)
def test_a_zero_action_flies_each_environments_simulate_run_bit_for_bit(plant, controller, noise, repeat) -> None:
    scenarios, params = _scenarios()
    duration = 1.5
    env = TrackingVectorEnv(
        len(scenarios), scenarios, params=params, mode="residual", plant=plant, controller=controller,
        noise=noise, action_repeat=repeat, duration=duration, initial_position_noise=0.0, **WIDE,
    )  # fmt: skip
    env.reset(seed=11)
    seeds = env.noise_seeds
    runs = []
    for i, (sc, p) in enumerate(zip(scenarios, params)):
        kw = {} if noise is None else {"noise": {"preset": noise, "seed": seeds[i]}}
        r = nnftsmc.simulate(sc, controller, plant, duration=duration, params=p, **kw)
        assert r.status == "completed"
        runs.append(np.hstack([np.asarray(getattr(r, k)) for k in STATE_KEYS]))
    zero = np.zeros((len(scenarios), 4), np.float32)
    compared = 0
    for j in range(1, int(duration * 1000) // repeat):
        _, _, terminated, truncated, infos = env.step(zero)
        assert not terminated.any()
        if truncated.any():
            break
        for i, run in enumerate(runs):
            # bit for bit: the same floats, not merely close ones
            assert np.array_equal(infos["state"][i], run[j * repeat]), (i, j)
        compared += 1
    assert compared * repeat >= 1000


def test_results_do_not_depend_on_the_number_of_threads() -> None:
    def history(threads):
        env = TrackingVectorEnv(16, mode="residual", plant="rigid-body", noise="mocap", duration=0.3, threads=threads)
        obs, _ = env.reset(seed=5)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(70):  # 30 steps an episode: two automatic resets
            obs, reward, terminated, truncated, infos = env.step(rng.uniform(-1, 1, (16, 4)).astype(np.float32))
            out += [obs, reward, truncated, infos["state"]]
        return out

    one, two = history(1), history(2)
    assert all(np.array_equal(a, b) for a, b in zip(one, two))
    assert all(np.array_equal(a, b) for a, b in zip(one, history(None)))


def test_direct_and_residual_steps_match_the_single_tracking_env() -> None:
    """The same task as ``TrackingEnv`` (observation, reward, flags), reimplemented in the core: agreement to
    float32's last digits on the paper plant with a perfect state, for random actions."""
    for mode in ("direct", "residual"):
        single = TrackingEnv(3, mode=mode, initial_position_noise=0.0)
        vector = TrackingVectorEnv(1, 3, mode=mode, initial_position_noise=0.0)
        o1, _ = single.reset(seed=0)
        o2, _ = vector.reset(seed=0)
        np.testing.assert_allclose(o2[0], o1, rtol=1e-6, atol=1e-7)
        rng = np.random.default_rng(1)
        for k in range(40):
            a = rng.uniform(-0.3, 0.3, 4).astype(np.float32)
            o1, r1, te1, tr1, i1 = single.step(a)
            o2, r2, te2, tr2, i2 = vector.step(a[None, :])
            np.testing.assert_allclose(o2[0], o1, rtol=1e-5, atol=1e-6, err_msg=f"{mode} step {k}")
            assert r2[0] == pytest.approx(r1, rel=1e-9, abs=1e-12)
            assert (te2[0], tr2[0]) == (te1, tr1)
            assert i2["position_error"][0] == pytest.approx(i1["position_error"], rel=1e-9)
            if te1:
                assert i2["reason"][0] == i1["reason"]
                break


def test_the_gymnasium_api_autoreset_and_seeds() -> None:
    env = TrackingVectorEnv(3, mode="residual", duration=0.2)
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP
    assert env.single_observation_space.shape == (15,) and env.observation_space.shape == (3, 15)
    assert env.action_space.shape == (3, 4) and env.action_space.dtype == np.float32
    obs, infos = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    again, _ = env.reset(seed=3)
    assert np.array_equal(obs, again)
    other, _ = env.reset(seed=4)
    assert not np.array_equal(obs, other)
    assert not np.array_equal(obs[0], obs[1])  # environments start apart
    for k in range(20):
        obs, reward, terminated, truncated, infos = env.step(env.action_space.sample() * 0)
        assert env.observation_space.contains(obs)
        assert reward.shape == (3,) and reward.dtype == np.float64
        if k < 19:
            assert not truncated.any() and "final_obs" not in infos
    # 0.2 s at 10 ms a step: the 20th step ends every episode, resetting in the same step
    assert truncated.all() and not terminated.any()
    assert infos["_final_obs"].all() and infos["final_obs"].shape == (3, 15)
    assert not np.array_equal(infos["final_obs"], obs)
    assert np.all(infos["t"] == pytest.approx(0.2))
    obs, *_ , infos = env.step(np.zeros((3, 4), np.float32))
    assert np.all(infos["t"] == pytest.approx(0.01))


def test_terminations_name_their_reason_and_the_environment_restarts() -> None:
    env = TrackingVectorEnv(2, mode="direct", duration=3.0)
    env.reset(seed=0)
    fall = np.array([[-1, 0, 0, 0], [0, 0, 0, 0]], np.float32)  # no thrust: falls out of the 2 m envelope
    for _ in range(100):
        _, reward, terminated, _, infos = env.step(fall)
        if terminated[0]:
            break
    assert terminated[0] and infos["reason"][0] == "tracking-error" and infos["_reason"][0]
    assert infos["state"][0][2] < infos["final_obs"][0][2] + 10  # the final state is the fallen one
    assert np.max(np.abs(infos["final_obs"][0][:3])) == pytest.approx(2.0)  # clipped to the bound


def test_copy_false_hands_back_the_preallocated_arrays() -> None:
    env = TrackingVectorEnv(2, copy=False)
    obs, _ = env.reset(seed=0)
    obs2, reward, *_ = env.step(np.zeros((2, 4)))
    obs3, reward3, *_ = env.step(np.zeros((2, 4)))
    assert obs2 is obs3 and reward is reward3 and obs is obs2
    copied = TrackingVectorEnv(2)
    a, _ = copied.reset(seed=0)
    b, *_ = copied.step(np.zeros((2, 4)))
    assert a is not b


@pytest.mark.parametrize(
    "actions",
    [
        np.zeros((3, 4)),
        np.zeros((4, 3)),
        np.zeros(16),
        np.zeros((4, 4), np.int64),
        np.zeros((4, 4), np.float16),
        [[0.0] * 4] * 4,
        np.array([[0, 0, 0, 0]] * 3 + [[0, np.nan, 0, 0]]),
        np.array([[0, 0, 0, 0]] * 3 + [[np.inf, 0, 0, 0]], np.float32),
    ],
)
def test_bad_actions_name_the_argument_and_step_nothing(actions) -> None:
    env = TrackingVectorEnv(4, mode="residual")
    env.reset(seed=0)
    env.step(np.full((4, 4), 0.1))
    before = env._core.states.copy(), env._core.times.copy()
    with pytest.raises(ValueError, match="actions") as e:
        env.step(actions)
    assert e.value.parameter == "actions"
    assert np.array_equal(env._core.states, before[0]) and np.array_equal(env._core.times, before[1])


@pytest.mark.parametrize("n", [0, -3, 1.5, True, "4", None])
def test_bad_num_envs_is_a_value_error_naming_it(n) -> None:
    with pytest.raises(ValueError, match="num_envs") as e:
        TrackingVectorEnv(n)
    assert e.value.parameter == "num_envs"


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(mode="both"), "mode"),
        (dict(dt=-1e-3), "dt"),
        (dict(action_repeat=0), "action_repeat"),
        (dict(max_tilt=float("nan")), "max_tilt"),
        (dict(scenario=1), "scenario"),
        (dict(scenario=[3, 3]), "scenario"),
        (dict(params=[None]), "params"),
        (dict(controller="lqr"), "controller"),
        (dict(noise="radar"), "noise.preset"),
        (dict(threads=0), "threads"),
        (dict(duration=0.001), "duration"),
    ],
)
def test_bad_settings_name_the_parameter(kwargs, name) -> None:
    with pytest.raises(ValueError) as e:
        TrackingVectorEnv(3, **kwargs)
    assert e.value.parameter == name, e.value


def test_ctrl_c_stops_a_long_step_within_a_fifth_of_a_second() -> None:
    code = """
        import json, os, signal, threading, time
        import numpy as np
        from nnftsmc.integrations.gym import TrackingVectorEnv

        # Python's own Ctrl-C handling, whatever this process inherited (a background job of a non-interactive
        # shell starts with SIGINT ignored, and Python then installs no handler)
        signal.signal(signal.SIGINT, signal.default_int_handler)

        # 4096 vehicles x 500 plant steps a step: seconds of work in one call
        env = TrackingVectorEnv(4096, mode="residual", plant="rigid-body", action_repeat=500, duration=10.0)
        env.reset(seed=0)
        actions = np.zeros((4096, 4), np.float32)
        sent = {}
        def fire():
            sent["t"] = time.monotonic()
            os.kill(os.getpid(), signal.SIGINT)
        threading.Timer(0.3, fire).start()
        start = time.monotonic()
        try:
            env.step(actions)
            latency = None
        except KeyboardInterrupt:
            latency = time.monotonic() - sent["t"]
        # the environment still works afterwards
        obs, _ = env.reset(seed=0)
        assert np.isfinite(obs).all()
        small = TrackingVectorEnv(2, mode="residual")
        small.reset(seed=0)
        small.step(np.zeros((2, 4), np.float32))
        print(json.dumps({"latency": latency, "elapsed": time.monotonic() - start}))
    """
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["latency"] is not None, "the step finished before the signal: make it longer"
    assert out["latency"] < 0.2, out


# --- Stable-Baselines3 (skipped when it is not installed: it needs torch, too heavy for CI) ---------------------


def test_the_sb3_adapter_is_a_vec_env_that_sb3_wrappers_and_ppo_run_on() -> None:
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed (pip install 'nnftsmc[sb3]')")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecCheckNan, VecEnv, VecMonitor, VecNormalize

    from nnftsmc.integrations.sb3 import TrackingVecEnv

    env = TrackingVecEnv(4, mode="residual", duration=0.3)
    assert isinstance(env, VecEnv) and env.num_envs == 4
    env.seed(7)
    obs = env.reset()
    assert obs.shape == (4, 15) and env.observation_space.contains(obs[0])
    env.seed(7)
    assert np.array_equal(env.reset(), obs)
    dones_seen = 0
    for k in range(31):  # 30 steps an episode
        obs, rewards, dones, infos = env.step(np.zeros((4, 4), np.float32))
        assert rewards.shape == (4,) and dones.shape == (4,) and len(infos) == 4
        if dones.any():
            dones_seen += 1
            assert k == 29
            for info in infos:
                assert info["TimeLimit.truncated"] is True
                assert info["terminal_observation"].shape == (15,)
                assert not np.array_equal(info["terminal_observation"], obs[0])
    assert dones_seen == 1
    assert env.get_attr("mode") == ["residual"] * 4
    assert env.env_is_wrapped(object) == [False] * 4
    # SB3's own wrappers and an algorithm on it: NaN check (raises on a NaN or inf), episode monitor, normaliser
    wrapped = VecNormalize(VecMonitor(VecCheckNan(env, raise_exception=True)))
    model = PPO("MlpPolicy", wrapped, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    action, _ = model.predict(wrapped.reset(), deterministic=True)
    assert action.shape == (4, 4)
    wrapped.close()
