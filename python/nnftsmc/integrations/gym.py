"""A gymnasium environment for trajectory tracking on our plants (``pip install 'nnftsmc[gym]'``).

:class:`TrackingEnv` flies one of our plants (``"paper"`` or ``"rigid-body"``) along a scenario's reference, in
its disturbance and with its mass and inertia errors (:mod:`nnftsmc.scenarios`), and lets an agent command it:

- ``mode="direct"``: the action *is* the command (normalised thrust and torques);
- ``mode="residual"``: the action is *added* to the command of one of our laws (the NN-NFTSMC by default), which
  runs at every plant step as in :func:`nnftsmc.simulate`: with a zero action the environment flies exactly
  the :func:`~nnftsmc.simulate` run of the same scenario, controller and ``dt``.

.. code-block:: python

    import gymnasium
    env = gymnasium.make("nnftsmc.integrations.gym:nnftsmc/Tracking-v0", mode="residual")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Time
    The plant and the base law step every ``dt`` [s] (default 1 ms); one environment step holds the action over
    ``action_repeat`` plant steps (default 10: the agent acts at 100 Hz). The episode is the scenario's duration
    (or ``duration``); it is *truncated* there.

Action — ``Box(-1, 1, (4,), float32)``, ``a = (a_U, a_φ, a_θ, a_ψ)`` (clipped to ``[-1, 1]``)
    ``U_hover = m0 g`` is the nominal hover thrust [N] and ``τ_scale = (l b ω_h², l b ω_h², 2 d ω_h²)`` [N m]
    (one rotor's hover thrust at the arm for roll and pitch, the reaction torque of two rotors at hover speed for
    yaw; nominal parameters). Direct: ``U = U_hover (1 + a_U)`` (``[0, 2 U_hover]``), ``τ = a_τ ∘ τ_scale``.
    Residual: ``U = U_law + residual_scale · U_hover · a_U``, ``τ = τ_law + residual_scale · a_τ ∘ τ_scale``
    (``residual_scale`` default 0.1).

Observation — ``Box(low, high, (15,), float32)``, clipped to its bounds
    ``[e_p (3), e_v (3), a_d (3), φ, θ, ψ − ψ_d, φ̇, θ̇, ψ̇ − ψ̇_d]``: position error ``p − p_d`` [m] within
    ``±max_position_error``, velocity error ``v − v_d`` [m/s] within ``±max_velocity_error``, the reference
    acceleration [m/s²] within ``±max_acceleration``, roll, pitch and the yaw error wrapped to ``[−π, π]`` [rad]
    within ``±π``, and the Euler-angle rates (yaw's relative to the reference) [rad/s] within ``±max_rate``.
    With the reference acceleration in it, the observation is a complete tracking state for a trajectory of
    bounded jerk.

Reward — per environment step, in ``[−w_u, 1]``
    ``r = exp(−‖e_p‖ / σ) − w_u ‖a‖² / 4`` at the end of the step, ``σ = reward_position_scale`` (default
    0.2 m) and ``w_u = reward_action_weight`` (default 0.01): 1 on the reference, 0.95 at 1 cm, 0.61 at 10 cm,
    0.08 at 50 cm — never flat, so it still points the way from far off. Every step alive earns up to 1, so
    leaving the envelope (termination) costs the rewards of the rest of the episode.

Termination
    When ``‖e_p‖∞ > max_position_error``, the tilt ``max(|φ|, |θ|) > max_tilt``, an Euler-angle rate exceeds
    ``max_rate``, or the state is not finite (checked after every plant step). ``info`` holds ``t``, the last
    ``command`` ``(U, τφ, τθ, τψ)``, ``saturated`` (the plant's actuators saturated during the step),
    ``position_error`` (the norm [m]) and, when terminated, ``reason``; in residual mode also ``law_command``.

Reset
    To the scenario's initial state with each position coordinate offset by a uniform draw in
    ``±initial_position_noise`` (default 0.05 m) from the environment's generator — deterministic for a seed.
    The base law is reset too.

Sensing
    ``noise`` (as :func:`nnftsmc.simulate`'s: a preset name such as ``"ekf-mocap"`` or a dict, see
    :class:`nnftsmc.Sensor`) is the state estimate the base law and the observation are given, one draw per
    plant step as in :func:`~nnftsmc.simulate` (the reward, the envelope and ``position_error`` keep the true
    state). Its seed is drawn from the environment's generator at each reset, so a seed fixes the noise too.
    The base law's flight gains are designed for that sensing (:func:`nnftsmc.flight_gains`' ``sensing``).

Set-point scenarios (``setpoint = true``, e.g. the paper's simulation 1) are refused: :func:`~nnftsmc.simulate`
smooths their steps with a tracking differentiator inside the core that the binding does not expose.

The vector environment
    :class:`TrackingVectorEnv` (gymnasium's ``VectorEnv``, ``num_envs=N``) is the same task for ``N`` vehicles
    stepped together in one call into the core (``nnftsmc_core::vec_env``) across every core with the GIL
    released — the same spaces, reward, termination, modes and base laws. Each environment may fly its own
    scenario and nominal parameters (``scenario`` and ``params`` may be sequences of ``N``), and each has its
    own generator (seed ``seed + i``) for its initial offset and its sensor's seed: results are the same
    whatever the number of threads. Episodes reset automatically in the step that ends them (gymnasium's
    ``SAME_STEP`` autoreset: ``infos["final_obs"]`` holds the last observations, ``infos["_final_obs"]`` says
    which). With a zero action in residual mode every environment flies exactly the :func:`~nnftsmc.simulate`
    run of its scenario, controller, ``dt`` and noise seed (``noise_seeds``). Observations, rewards and flags are
    written into arrays allocated once; ``copy=False`` returns those arrays themselves (no allocation per
    step, but the next step overwrites them). Unlike :class:`TrackingEnv`, the plant also flies the scenario's
    uncertainty (drag, payload, …) as :func:`~nnftsmc.simulate` does, and the sensor is sampled at every
    plant step in both modes. :mod:`nnftsmc.integrations.sb3` adapts it to Stable-Baselines3.

    .. code-block:: python

        from nnftsmc.integrations.gym import TrackingVectorEnv
        envs = TrackingVectorEnv(1024, mode="residual")
        obs, infos = envs.reset(seed=0)
        obs, rewards, terminated, truncated, infos = envs.step(np.zeros((1024, 4), np.float32))
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("nnftsmc.integrations.gym needs gymnasium: pip install 'nnftsmc[gym]'") from e

from .._nnftsmc import Controller, ParameterError, Plant, QuadrotorParams, Sensor, VecEnv, run_gains
from ..scenarios import Scenario as _Scenario
from ..simulation import ScenarioLike, as_scenario

__all__ = ["TrackingEnv", "TrackingVectorEnv", "ENV_ID", "OBSERVATION_NAMES", "ACTION_NAMES"]

#: The id :class:`TrackingEnv` is registered under (``gymnasium.make("nnftsmc.integrations.gym:" + ENV_ID)``
#: imports this module first; after ``import nnftsmc.integrations.gym`` the plain id works).
ENV_ID = "nnftsmc/Tracking-v0"

#: What each observation entry is.
OBSERVATION_NAMES = (
    "ex", "ey", "ez", "evx", "evy", "evz", "ax_ref", "ay_ref", "az_ref",
    "phi", "theta", "psi_error", "phi_rate", "theta_rate", "psi_rate_error",
)  # fmt: skip

#: What each action entry commands.
ACTION_NAMES = ("thrust", "tau_phi", "tau_theta", "tau_psi")

_Gains = Mapping[str, Union[float, Sequence[float]]]


def _parameter_error(parameter: str, message: str) -> ParameterError:
    err = ParameterError(message)
    err.parameter = parameter
    return err


def _positive_int(name: str, value: Any) -> None:
    """Raises the :class:`ParameterError` naming ``name`` unless ``value`` is a positive integer."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise _parameter_error(name, f"{name}: must be a positive integer, got {value!r}")


def _trajectory_scenario(scenario: ScenarioLike) -> _Scenario:
    """``scenario`` as a :class:`~nnftsmc.scenarios.Scenario`, refused (naming ``scenario``) when it is a set-point
    one: the core smooths its steps inside its simulation, which an environment stepping the plant cannot do."""
    sc = as_scenario(scenario)
    if sc.setpoint:
        raise _parameter_error(
            "scenario",
            f"scenario: {sc.name!r} is a set-point scenario; its steps are smoothed inside the core's "
            "simulation, which the environment cannot reproduce — use a trajectory scenario",
        )
    return sc


def _wrap(angle: float) -> float:
    """``angle`` wrapped to ``[−π, π]``."""
    return math.remainder(angle, 2.0 * math.pi)


class TrackingEnv(gymnasium.Env):
    """Trajectory tracking on one of our plants; see the module's documentation for the spaces and reward.

    Parameters: ``scenario`` (a :class:`~nnftsmc.scenarios.Scenario`, 2 or 3 for the paper's simulations, or a
    TOML path; default 3), ``mode`` (``"direct"`` or ``"residual"``), ``plant`` (``"paper"`` or
    ``"rigid-body"``), ``controller`` and ``gains`` (the base law of residual mode: over its flight gains for
    ``params`` at ``1/dt`` on the rigid body — ``gain_set`` is then ``"flight"`` — over its defaults
    otherwise), ``params`` (the nominal
    parameters, Set A by default; the plant flies them with the scenario's uncertainty), ``dt``,
    ``action_repeat``, ``duration``, ``residual_scale``, ``initial_position_noise``, the reward's
    ``reward_position_scale`` and ``reward_action_weight``, and the envelope ``max_position_error`` [m],
    ``max_velocity_error`` [m/s], ``max_acceleration`` [m/s²], ``max_tilt`` [rad], ``max_rate`` [rad/s];
    ``noise``, the state estimate (module docs, *Sensing*; default a perfect state).
    """

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: ScenarioLike = 3,
        *,
        mode: str = "direct",
        plant: str = "paper",
        controller: str = "nn-nftsmc",
        gains: Optional[_Gains] = None,
        params: Optional[QuadrotorParams] = None,
        dt: float = 1e-3,
        action_repeat: int = 10,
        duration: Optional[float] = None,
        residual_scale: float = 0.1,
        initial_position_noise: float = 0.05,
        reward_position_scale: float = 0.2,
        reward_action_weight: float = 0.01,
        max_position_error: float = 2.0,
        max_velocity_error: float = 10.0,
        max_acceleration: float = 20.0,
        max_tilt: float = 1.2,
        max_rate: float = 20.0,
        noise: Any = None,
    ) -> None:
        super().__init__()
        if mode not in ("direct", "residual"):
            raise ValueError(f"mode: expected 'direct' or 'residual', got {mode!r}")
        for name, value in (
            ("dt", dt),
            ("residual_scale", residual_scale),
            ("reward_position_scale", reward_position_scale),
            ("max_position_error", max_position_error),
            ("max_velocity_error", max_velocity_error),
            ("max_acceleration", max_acceleration),
            ("max_tilt", max_tilt),
            ("max_rate", max_rate),
        ):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive number, got {value!r}")
        for name, value in (
            ("initial_position_noise", initial_position_noise),
            ("reward_action_weight", reward_action_weight),
        ):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a non-negative number, got {value!r}")
        _positive_int("action_repeat", action_repeat)
        sc = _trajectory_scenario(scenario)
        self.scenario = sc
        self.mode = mode
        self.nominal = params if params is not None else QuadrotorParams.preset("A")
        self.true_params = self.nominal.with_uncertainty(sc.mass_error, sc.inertia_error)
        self.plant = Plant(self.true_params, plant)
        # As `simulate`: flight gains for the nominal vehicle at 1/dt on the rigid body (for the laws the rule
        # covers), the defaults elsewhere; `gains` go over them.
        #: every gain the base law flies with (residual mode), and where they started
        self._sensor = Sensor(dict(noise) if isinstance(noise, Mapping) else noise)
        self._measured: Optional[Dict[str, np.ndarray]] = None
        self.gains, self.gain_set = run_gains(
            controller,
            plant,
            float(dt),
            self.nominal,
            dict(gains) if gains is not None else None,
            self._sensor.noise,
        )
        self.law: Optional[Controller] = (
            Controller(controller, self.nominal, self.gains) if mode == "residual" else None
        )
        self.dt = float(dt)
        self.action_repeat = action_repeat
        self.duration = float(duration) if duration is not None else sc.duration
        if not (math.isfinite(self.duration) and self.duration >= self.dt * action_repeat):
            raise ValueError(f"duration: must cover at least one environment step, got {self.duration!r}")
        self.residual_scale = float(residual_scale)
        self.initial_position_noise = float(initial_position_noise)
        self.reward_position_scale = float(reward_position_scale)
        self.reward_action_weight = float(reward_action_weight)
        self.max_position_error = float(max_position_error)
        self.max_tilt = float(max_tilt)
        self.max_rate = float(max_rate)

        p = self.nominal
        hover_speed_sq = p.hover_rotor_speed**2
        self.hover_thrust = p.hover_thrust
        self.torque_scale = np.array(
            [
                p.arm_length * p.thrust_coefficient * hover_speed_sq,
                p.arm_length * p.thrust_coefficient * hover_speed_sq,
                2.0 * p.drag_coefficient * hover_speed_sq,
            ]
        )

        # The reference and the disturbance at every plant step of the episode, evaluated once by the core.
        self._steps = int(round(self.duration / self.dt))
        times = np.arange(self._steps + 1) * self.dt
        self._ref = sc.reference(times)
        dist = sc.disturbance_at(times)
        self._dist_kind = dist["kind"]
        self._dist_linear = np.asarray(dist["linear"])
        self._dist_angular = np.asarray(dist["angular"])

        high = np.array(
            [max_position_error] * 3
            + [max_velocity_error] * 3
            + [max_acceleration] * 3
            + [math.pi] * 3
            + [max_rate] * 3,
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self._k = 0
        self._command = np.zeros(4)

    # --- helpers ----------------------------------------------------------------------------------------------

    def _reference(self, k: int) -> Dict[str, Any]:
        r = self._ref
        return {
            "position": r["position"][k],
            "velocity": r["velocity"][k],
            "acceleration": r["acceleration"][k],
            "yaw": float(r["yaw"][k]),
            "yaw_rate": float(r["yaw_rate"][k]),
            "yaw_acceleration": float(r["yaw_acceleration"][k]),
        }

    def _measure(self) -> Dict[str, np.ndarray]:
        """The estimate of the current plant state: one draw per plant step (cached until the plant steps)."""
        if self._measured is None:
            state = self.plant.state
            self._measured = state if self._sensor.is_perfect else self._sensor.measure(state, self.dt)
        return self._measured

    def _observation(self) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
        true = self.plant.state
        s = self._measure()
        k = min(self._k, self._steps)
        r = self._ref
        raw = np.concatenate(
            [
                s["position"] - r["position"][k],
                s["velocity"] - r["velocity"][k],
                r["acceleration"][k],
                [s["attitude"][0], s["attitude"][1], _wrap(float(s["attitude"][2] - r["yaw"][k]))],
                [s["attitude_rate"][0], s["attitude_rate"][1], s["attitude_rate"][2] - r["yaw_rate"][k]],
            ]
        )
        high = self.observation_space.high.astype(np.float64)
        obs = np.clip(np.nan_to_num(raw, nan=0.0), -high, high).astype(np.float32)
        return obs, true

    def _left_envelope(self, s: Dict[str, np.ndarray], k: int) -> Optional[str]:
        values = np.concatenate([s["position"], s["velocity"], s["attitude"], s["attitude_rate"]])
        if not np.all(np.isfinite(values)):
            return "non-finite"
        if np.max(np.abs(s["position"] - self._ref["position"][k])) > self.max_position_error:
            return "tracking-error"
        if max(abs(s["attitude"][0]), abs(s["attitude"][1])) > self.max_tilt:
            return "tilt"
        if np.max(np.abs(s["attitude_rate"])) > self.max_rate:
            return "rate"
        return None

    # --- the gymnasium API ------------------------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):  # type: ignore[override]
        super().reset(seed=seed)
        ini = self.scenario.initial
        offset = self.np_random.uniform(-self.initial_position_noise, self.initial_position_noise, 3)
        self.plant.reset(
            position=np.asarray(ini.position) + offset,
            velocity=ini.velocity,
            attitude=ini.attitude,
            attitude_rate=ini.attitude_rate,
        )
        if self.law is not None:
            self.law.reset()
        if not self._sensor.is_perfect:
            spec = self._sensor.noise
            spec["seed"] = int(self.np_random.integers(0, 2**63))
            self._sensor = Sensor(spec)
        self._measured = None
        self._k = 0
        self._command = np.zeros(4)
        obs, s = self._observation()
        info = {"t": 0.0, "position_error": float(np.linalg.norm(s["position"] - self._ref["position"][0]))}
        return obs, info

    def step(self, action: Any):  # type: ignore[override]
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), -1.0, 1.0)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action: must be finite, got {action!r}")
        saturated = False
        reason: Optional[str] = None
        law_command = np.zeros(4)
        for _ in range(self.action_repeat):
            if self._k >= self._steps:
                break
            k = self._k
            t = k * self.dt
            if self.law is not None:
                state = self.plant if self._sensor.is_perfect else self._measure()
                out = self.law.update(t, state, self._reference(k))
                law_command = np.concatenate([[out.thrust], out.torque])
                scale = self.residual_scale
                command = law_command + scale * np.concatenate([[self.hover_thrust * a[0]], a[1:] * self.torque_scale])
            else:
                command = np.concatenate([[self.hover_thrust * (1.0 + a[0])], a[1:] * self.torque_scale])
            disturbance = {"kind": self._dist_kind, "linear": self._dist_linear[k], "angular": self._dist_angular[k]}
            if not np.all(np.isfinite(command)):
                reason = "non-finite"
                break
            sat = self.plant.step(float(command[0]), command[1:], self.dt, disturbance)
            self._measured = None
            saturated = saturated or sat
            if self.law is not None:
                self.law.set_saturated(sat)
            self._command = command
            self._k += 1
            reason = self._left_envelope(self.plant.state, self._k)
            if reason is not None:
                break
        obs, s = self._observation()
        error = float(np.linalg.norm(s["position"] - self._ref["position"][min(self._k, self._steps)]))
        if not math.isfinite(error):
            error = math.inf
        reward = math.exp(-error / self.reward_position_scale) - self.reward_action_weight * float(a @ a) / 4.0
        terminated = reason is not None
        truncated = not terminated and self._k >= self._steps
        info: Dict[str, Any] = {
            "t": self._k * self.dt,
            "command": self._command.copy(),
            "saturated": saturated,
            "position_error": error,
        }
        if self.law is not None:
            info["law_command"] = law_command
        if terminated:
            info["reason"] = reason
        return obs, float(reward), terminated, truncated, info


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point=f"{__name__}:TrackingEnv")


def _per_env(value: Any, n: int, name: str, single: Tuple[type, ...]) -> list:
    """``value`` once per environment: itself ``n`` times when it is one of ``single``, else a sequence of ``n``."""
    if value is None or isinstance(value, single):
        return [value] * n
    items = list(value)
    if len(items) != n:
        raise _parameter_error(name, f"{name}: expected one value or {n} (num_envs), got {len(items)}")
    return items


class TrackingVectorEnv(gymnasium.vector.VectorEnv):
    """:class:`TrackingEnv`'s task for ``num_envs`` vehicles stepped in one call (module docs, *The vector
    environment*).

    Parameters as :class:`TrackingEnv`'s, plus ``num_envs``; ``scenario`` and ``params`` may be sequences of
    ``num_envs`` (one per environment); ``threads`` (default every core) and ``copy`` (default ``True``: each
    step returns fresh arrays; ``False``: the preallocated arrays themselves).
    """

    metadata: Dict[str, Any] = {"render_modes": [], "autoreset_mode": gymnasium.vector.AutoresetMode.SAME_STEP}

    def __init__(
        self,
        num_envs: int,
        scenario: Any = 3,
        *,
        mode: str = "direct",
        plant: str = "paper",
        controller: str = "nn-nftsmc",
        gains: Optional[_Gains] = None,
        params: Any = None,
        dt: float = 1e-3,
        action_repeat: int = 10,
        duration: Optional[float] = None,
        residual_scale: float = 0.1,
        initial_position_noise: float = 0.05,
        reward_position_scale: float = 0.2,
        reward_action_weight: float = 0.01,
        max_position_error: float = 2.0,
        max_velocity_error: float = 10.0,
        max_acceleration: float = 20.0,
        max_tilt: float = 1.2,
        max_rate: float = 20.0,
        noise: Any = None,
        threads: Optional[int] = None,
        copy: bool = True,
    ) -> None:
        _positive_int("num_envs", num_envs)
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
            raise _parameter_error("threads", f"threads: must be a positive integer or None, got {threads!r}")
        _positive_int("action_repeat", action_repeat)
        n = int(num_envs)
        single = (int, str, os.PathLike, _Scenario)
        if isinstance(scenario, single):
            scenarios = [_trajectory_scenario(scenario)] * n
        else:
            scenarios = [_trajectory_scenario(s) for s in _per_env(scenario, n, "scenario", single)]
        self.scenarios = scenarios
        self.params = _per_env(params, n, "params", (QuadrotorParams,))
        self.mode = mode
        self.num_envs = n
        self.copy = bool(copy)
        layouts: Dict[int, Dict[str, Any]] = {}  # one dict per distinct scenario: the core parses each once
        self._core = VecEnv(
            [layouts.setdefault(id(sc), sc.to_dict()) for sc in scenarios],
            self.params,
            mode=mode,
            plant=plant,
            controller=controller,
            gains=dict(gains) if gains is not None else None,
            noise=dict(noise) if isinstance(noise, Mapping) else noise,
            dt=float(dt),
            action_repeat=action_repeat,
            duration=float(duration) if duration is not None else None,
            residual_scale=float(residual_scale),
            initial_position_noise=float(initial_position_noise),
            reward_position_scale=float(reward_position_scale),
            reward_action_weight=float(reward_action_weight),
            max_position_error=float(max_position_error),
            max_velocity_error=float(max_velocity_error),
            max_acceleration=float(max_acceleration),
            max_tilt=float(max_tilt),
            max_rate=float(max_rate),
            seed=0,
            threads=threads or 0,
        )
        self.dt = float(dt)
        self.action_repeat = action_repeat
        #: every gain the base law flies with (of the first environment; residual mode), and where they started
        self.gains, self.gain_set = self._core.gains
        high = np.array(self._core.observation_high, dtype=np.float32)
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, n)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, n)
        core = self._core
        self._obs, self._rewards = core.observations, core.rewards
        self._terminated, self._truncated = core.terminated, core.truncated
        self._final_obs, self._reasons = core.final_observations, core.reasons
        self._done = np.zeros(n, dtype=bool)
        everyone = np.ones(n, dtype=bool)
        self._infos: Dict[str, Any] = {
            "t": core.times, "_t": everyone,
            "position_error": core.position_errors, "_position_error": everyone,
            "saturated": core.saturated, "_saturated": everyone,
            "state": core.states, "_state": everyone,
        }  # fmt: skip
        self._reason_names = np.array([None, *VecEnv.termination_reasons()], dtype=object)
        self._seeded = False

    @property
    def noise_seeds(self) -> list:
        """Each environment's sensor seed for its current episode (:func:`~nnftsmc.simulate`'s
        ``noise["seed"]`` to fly the same run)."""
        return self._core.noise_seeds

    @property
    def episode_steps(self) -> int:
        """Plant steps in one episode."""
        return self._core.episode_steps

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self.copy else a

    def _info(self) -> Dict[str, Any]:
        infos = {k: self._out(v) for k, v in self._infos.items()} if self.copy else dict(self._infos)
        np.logical_or(self._terminated, self._truncated, out=self._done)
        if self._done.any():
            infos["final_obs"] = self._final_obs.copy()
            infos["_final_obs"] = self._done.copy()
            infos["reason"] = self._reason_names[self._reasons]
            infos["_reason"] = self._terminated.copy()
        return infos

    def reset(self, *, seed: Optional[Any] = None, options: Optional[Dict[str, Any]] = None):  # type: ignore[override]
        """Resets every environment; ``seed`` (an int) seeds environment ``i`` with ``seed + i`` (a random seed on
        the first reset without one)."""
        if seed is None and not self._seeded:
            seed = int(np.random.SeedSequence().entropy) % 2**63
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise _parameter_error("seed", f"seed: expected an integer, got {seed!r}")
            self._seeded = True
        self._core.reset(None if seed is None else int(seed))
        infos = {k: self._out(v) for k, v in self._infos.items()}
        return self._out(self._obs), infos

    def step(self, actions: Any):  # type: ignore[override]
        """Steps every environment with its row of ``actions`` (``(num_envs, 4)`` float32 or float64, finite);
        a bad ``actions`` raises ``ValueError`` naming it, and nothing is stepped."""
        self._core.step(actions)
        return (
            self._out(self._obs),
            self._out(self._rewards),
            self._out(self._terminated),
            self._out(self._truncated),
            self._info(),
        )
