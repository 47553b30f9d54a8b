"""Our controllers inside RotorPy's simulation loop (``pip install 'nnftsmc[rotorpy]'``, RotorPy ≥ 3).

RotorPy (https://github.com/spencerfolk/rotorpy) simulates multirotors with rotor aerodynamics (rotor drag,
induced inflow, translational lift, parasitic drag), motor lag, wind fields and sensors. Its loop
(``rotorpy.simulate.simulate``, driven by ``rotorpy.environments.Environment``) calls
``controller.update(t, state, flat_output)`` once per step and hands the returned dict to the vehicle.
:class:`RotorPyController` is such a controller, wrapping any law of :func:`nnftsmc.controllers`:

.. code-block:: python

    import numpy as np
    from rotorpy.environments import Environment
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from nnftsmc.integrations.rotorpy import RotorPyController, initial_state_on

    traj = ThreeDCircularTraj(radius=np.array([1, 1, 0]), freq=np.array([0.2, 0.2, 0]))
    vehicle = Multirotor(quad_params, initial_state=initial_state_on(traj, quad_params),
                         control_abstraction="cmd_ctbm")
    env = Environment(vehicle=vehicle, controller=RotorPyController(quad_params), trajectory=traj,
                      sim_rate=200)
    result = env.run(t_final=10, terminate=False)

Conventions (checked against RotorPy 3.0's source)
--------------------------------------------------
- **Frames.** RotorPy's world frame is z up (weight ``[0, 0, −m g]``), its body frame FLU with thrust along body
  ``+z``, as ours. Its quaternion ``q = [i, j, k, w]`` (scalar last) rotates body vectors into the world frame;
  ``w`` is the body angular rate [rad/s]. Our controllers take ZYX Euler angles ``(φ, θ, ψ)`` and Euler-angle
  *rates* ``(φ̇, θ̇, ψ̇)``: :func:`state_from_rotorpy` converts (``η̇ = W(η)⁻¹ ω``, singular at ``θ = ±90°``).
- **Control abstraction.** Ours is collective thrust ``U`` [N] and body moments ``(τφ, τθ, τψ)`` [N m] — the
  same quantities as our rigid-body plant's — so the natural RotorPy abstraction is ``"cmd_ctbm"``
  (``cmd_thrust``, ``cmd_moment``): the vehicle's own allocation turns them into rotor speeds, whatever its
  rotor layout (RotorPy's shipped quadrotors are X frames, ours plus frames: the allocation hides the
  difference). ``"cmd_motor_speeds"`` and ``"cmd_motor_thrusts"`` work too: the rotor speeds and thrusts are
  computed with the same allocation, taken from RotorPy's ``Multirotor`` for the given parameters.
- **Returned keys.** ``cmd_thrust``, ``cmd_moment``, ``cmd_motor_speeds``, ``cmd_motor_thrusts`` and ``cmd_q``
  (the attitude the position loop commands, ``(φ_d, θ_d, ψ_d)`` as a quaternion — what RotorPy's plots draw as
  the desired attitude). Not ``cmd_w``, ``cmd_v``, ``cmd_acc``: our laws do not produce them, so the
  ``cmd_ctbr``, ``cmd_ctatt``, ``cmd_vel`` and ``cmd_acc`` abstractions are refused.
- **Reference.** The flat outputs ``x, x_dot, x_ddot, yaw, yaw_dot`` (and ``yaw_ddot`` when the trajectory gives
  it) are our reference's position, velocity, acceleration, yaw, yaw rate and yaw acceleration. RotorPy's
  trajectories are raw: a step of a ``HoverTraj`` reaches the controller as a step (our ``simulate`` smooths
  set-points first). Start the vehicle on the trajectory (:func:`initial_state_on`) for a clean start.
- **Gains.** By default the law flies its *flight gains* (:func:`nnftsmc.flight_gains`) for the vehicle's
  parameters, designed for the lowest rate the adapter supports, 100 Hz (RotorPy's default), unless
  ``rate=`` names the rate it will run at: bandwidths below what the rate and the motor lag allow, the
  command bounded by the vehicle's authority and allocated with priorities (roll/pitch first, collective
  thrust shifted, yaw last) for its X frame, observers told the realised command. Gains designed for 100 Hz
  fly at higher rates too (``docs/FLIGHT.md``). Controllers without a flight rule (SOSMC, PID, SE(3)) fly
  their defaults; ``gains`` entries go over either.
- **Sensing.** ``sensing=`` is the state estimate the flight gains are designed for (a preset of
  :data:`nnftsmc.NOISE_PRESETS` or a noise dict as :func:`nnftsmc.simulate`'s): by default ``noise`` when it is
  given, else the rule's default estimator, ``"ekf-mocap"`` (an EKF fusing motion capture with the IMU), not a
  perfect state. ``noise=`` adds that estimate's error (:class:`nnftsmc.Sensor`, seeded, one draw per update
  with the time since the previous update) to the state RotorPy hands over, after the conversion to our
  state (the attitude-rate channel is then on the Euler-angle rates); RotorPy's own state is exact.
- **Saturation.** After each update the rotor speeds that realise the command are checked against the
  vehicle's limits (a negative rotor thrust counts too) and the law is told by ``set_saturated`` — as our
  own simulation loop does — so ``freeze_when_saturated`` gains work here as well.
- **Time.** RotorPy starts every run at ``t = 0``; an update at a time before the previous one resets the law
  (a new run with the same controller object).

Vehicle parameters: :func:`params_from_rotorpy` maps RotorPy's ``quad_params`` dict to the nominal
:class:`~nnftsmc.QuadrotorParams` the law is built from (see there for what maps to what).
"""

from __future__ import annotations

import math
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

try:
    from rotorpy.vehicles.multirotor import Multirotor
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("nnftsmc.integrations.rotorpy needs RotorPy: pip install 'nnftsmc[rotorpy]'") from e

from .. import DEFAULT_SENSING
from .._nnftsmc import ControlOutput, Controller, QuadrotorParams, Sensor, flight_controllers, run_gains

__all__ = [
    "RotorPyController",
    "params_from_rotorpy",
    "state_from_rotorpy",
    "reference_from_flat",
    "euler_from_quaternion",
    "quaternion_from_euler",
    "euler_rate_from_body_rate",
    "initial_state_on",
    "ROTORPY_GRAVITY",
    "SUPPORTED_ABSTRACTIONS",
    "DESIGN_RATE",
]

#: RotorPy's gravity [m/s²] (a constant in its ``Multirotor``).
ROTORPY_GRAVITY = 9.81

#: The control rate [Hz] flight gains are designed for unless ``rate=`` says otherwise: the lowest the adapter
#: supports (RotorPy's default ``sim_rate``).
DESIGN_RATE = 100.0

#: The RotorPy control abstractions :class:`RotorPyController` serves.
SUPPORTED_ABSTRACTIONS = ("cmd_ctbm", "cmd_motor_speeds", "cmd_motor_thrusts")

_Gains = Mapping[str, Union[float, Sequence[float]]]


def params_from_rotorpy(quad_params: Mapping[str, Any], *, aero: bool = True) -> QuadrotorParams:
    """Our nominal parameters for a RotorPy vehicle (``rotorpy.vehicles.*_params.quad_params``):

    - ``mass``, ``inertia = (Ixx, Iyy, Izz)`` (our model is diagonal: products of inertia are dropped — they are
      zero for RotorPy's shipped vehicles);
    - ``thrust_coefficient = k_eta`` [N s²], ``drag_coefficient = k_m`` [N m s²], ``motor_time_constant =
      tau_m``, ``rotor_speed_min``/``rotor_speed_max``, ``gravity`` = RotorPy's 9.81 m/s²;
    - ``frame`` and ``arm_length``: ``"x"`` with ``l = r`` when every rotor sits on a diagonal at the distance
      ``r`` from the centre (RotorPy's shipped vehicles), ``"plus"`` with ``l = r`` otherwise (the authority,
      the allocation and our rigid-body plant follow the frame);
    - ``translational_drag``: RotorPy's rotor drag ``−k_d ω_i v`` (x, y) and induced inflow ``−k_z ω_i v_z`` per
      rotor, linearised at hover: ``(4 k_d ω_h, 4 k_d ω_h, 4 k_z ω_h)`` [N s/m] with ``ω_h = √(m g / 4 k_eta)``,
      when ``aero`` (the vehicle's flag of the same name); zero otherwise. RotorPy's quadratic parasitic drag
      ``c_D |v| v`` and translational lift have no counterpart: they are left to the law's observer and network;
    - ``rotor_inertia`` and rotational drag: zero (RotorPy models neither a gyroscopic term nor rotational
      friction).

    Raises ``ValueError`` (our :class:`~nnftsmc.ParameterError`) when the mapped values are invalid.
    """
    mass = float(quad_params["mass"])
    k_eta = float(quad_params["k_eta"])
    rotor_pos = quad_params["rotor_pos"]
    radius = float(np.mean([np.linalg.norm(np.asarray(r, dtype=float)[:2]) for r in rotor_pos.values()]))
    # X frame: every rotor on a diagonal, |x| = |y|; plus frame otherwise.
    diagonal = all(abs(abs(float(r[0])) - abs(float(r[1]))) < 1e-9 * radius for r in rotor_pos.values())
    drag = (0.0, 0.0, 0.0)
    if aero and mass > 0 and k_eta > 0:
        n = int(quad_params.get("num_rotors", len(rotor_pos)))
        hover = math.sqrt(mass * ROTORPY_GRAVITY / (n * k_eta))
        k_d = float(quad_params.get("k_d", 0.0))
        k_z = float(quad_params.get("k_z", 0.0))
        drag = (n * k_d * hover, n * k_d * hover, n * k_z * hover)
    return QuadrotorParams(
        mass=mass,
        inertia=(float(quad_params["Ixx"]), float(quad_params["Iyy"]), float(quad_params["Izz"])),
        arm_length=radius,
        frame="x" if diagonal else "plus",
        rotor_inertia=0.0,
        thrust_coefficient=k_eta,
        drag_coefficient=float(quad_params["k_m"]),
        angular_drag_quadratic=(0.0, 0.0, 0.0),
        angular_drag_linear=(0.0, 0.0, 0.0),
        translational_drag=drag,
        gravity=ROTORPY_GRAVITY,
        motor_time_constant=float(quad_params["tau_m"]),
        rotor_speed_min=float(quad_params["rotor_speed_min"]),
        rotor_speed_max=float(quad_params["rotor_speed_max"]),
    )


def euler_from_quaternion(q: Sequence[float]) -> np.ndarray:
    """ZYX Euler angles ``(φ, θ, ψ)`` [rad] of a RotorPy quaternion ``[i, j, k, w]`` (normalised first):
    ``φ, ψ ∈ (−π, π]``, ``θ ∈ [−π/2, π/2]`` — the formulas of our rigid-body plant."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(min(1.0, max(-1.0, 2.0 * (w * y - x * z)))),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
        ]
    )


def quaternion_from_euler(attitude: Sequence[float]) -> np.ndarray:
    """The RotorPy quaternion ``[i, j, k, w]`` of ZYX Euler angles ``(φ, θ, ψ)``: ``R = R_z(ψ) R_y(θ) R_x(φ)``."""
    phi, theta, psi = (0.5 * float(a) for a in attitude)
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return np.array(
        [
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
            cf * ct * cp + sf * st * sp,
        ]
    )


def euler_rate_from_body_rate(attitude: Sequence[float], body_rate: Sequence[float]) -> np.ndarray:
    """Euler-angle rates ``η̇ = W(η)⁻¹ ω`` [rad/s] from the body rate ``ω``:
    ``φ̇ = ω_x + (sφ ω_y + cφ ω_z) tan θ``, ``θ̇ = cφ ω_y − sφ ω_z``, ``ψ̇ = (sφ ω_y + cφ ω_z) / cos θ``
    (singular at ``cos θ = 0``)."""
    phi, theta = float(attitude[0]), float(attitude[1])
    wx, wy, wz = (float(v) for v in body_rate)
    sf, cf = math.sin(phi), math.cos(phi)
    yaw_part = (sf * wy + cf * wz) / math.cos(theta)
    return np.array([wx + yaw_part * math.sin(theta), cf * wy - sf * wz, yaw_part])


def state_from_rotorpy(state: Mapping[str, Any]) -> Dict[str, np.ndarray]:
    """Our state (``position``, ``velocity``, ``attitude`` ZYX, ``attitude_rate`` Euler-angle rates) from a
    RotorPy state dict (``x``, ``v``, ``q`` ``[i, j, k, w]``, ``w`` body rate)."""
    attitude = euler_from_quaternion(state["q"])
    return {
        "position": np.asarray(state["x"], dtype=float),
        "velocity": np.asarray(state["v"], dtype=float),
        "attitude": attitude,
        "attitude_rate": euler_rate_from_body_rate(attitude, state["w"]),
    }


def reference_from_flat(flat_output: Mapping[str, Any]) -> Dict[str, Any]:
    """Our reference from RotorPy's flat outputs: ``x → position``, ``x_dot → velocity``, ``x_ddot →
    acceleration``, ``yaw``, ``yaw_dot → yaw_rate``, ``yaw_ddot → yaw_acceleration`` (0 when absent)."""
    return {
        "position": np.asarray(flat_output["x"], dtype=float),
        "velocity": np.asarray(flat_output["x_dot"], dtype=float),
        "acceleration": np.asarray(flat_output["x_ddot"], dtype=float),
        "yaw": float(flat_output.get("yaw", 0.0)),
        "yaw_rate": float(flat_output.get("yaw_dot", 0.0)),
        "yaw_acceleration": float(flat_output.get("yaw_ddot", 0.0)),
    }


def initial_state_on(trajectory: Any, quad_params: Mapping[str, Any], t: float = 0.0) -> Dict[str, np.ndarray]:
    """A RotorPy initial state on ``trajectory`` at time ``t``: its position, velocity and yaw, level, no body
    rate, no wind, rotors at the hover speed — so the first command meets no step."""
    flat = trajectory.update(t)
    n = int(quad_params.get("num_rotors", len(quad_params["rotor_pos"])))
    hover = math.sqrt(float(quad_params["mass"]) * ROTORPY_GRAVITY / (n * float(quad_params["k_eta"])))
    return {
        "x": np.asarray(flat["x"], dtype=float).copy(),
        "v": np.asarray(flat["x_dot"], dtype=float).copy(),
        "q": quaternion_from_euler((0.0, 0.0, float(flat.get("yaw", 0.0)))),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(n, hover),
    }


class RotorPyController:
    """A RotorPy controller running one of our laws (see the module's documentation for the conventions).

    - ``quad_params``: the RotorPy vehicle's parameter dict (``rotorpy.vehicles.hummingbird_params.quad_params``
      …): it gives the rotor allocation and limits, and — unless ``params`` is given — the law's nominal model
      through :func:`params_from_rotorpy` (``aero`` as there).
    - ``controller``: a name of :func:`nnftsmc.controllers`; ``gains``: ``{key: number | [3 numbers]}`` over its
      flight gains for ``rate`` [Hz] (default 100, the lowest rate the adapter supports; see the module's
      *Gains*), or over its defaults for a controller without a flight rule; ``gain_set`` (``"flight"`` or ``"default"``) says which.
    - ``control_abstraction``: the vehicle's, one of :data:`SUPPORTED_ABSTRACTIONS` (default ``"cmd_ctbm"``).
    - ``noise``: the state-estimate error added to RotorPy's state before the law sees it (default none);
      ``sensing``: the estimate the flight gains are designed for (default ``noise``, else ``"ekf-mocap"``);
      see the module's *Sensing*. ``sensing`` on a controller without a flight rule is an error.

    After each :meth:`update`, ``last_output`` is the law's :class:`~nnftsmc.ControlOutput` (diagnostics: sliding
    variables, network and observer estimates, …) and ``last_saturated`` whether the rotors saturate.
    """

    def __init__(
        self,
        quad_params: Mapping[str, Any],
        controller: str = "nn-nftsmc",
        *,
        gains: Optional[_Gains] = None,
        params: Optional[QuadrotorParams] = None,
        aero: bool = True,
        control_abstraction: str = "cmd_ctbm",
        rate: float = DESIGN_RATE,
        noise: Any = None,
        sensing: Any = None,
    ) -> None:
        if control_abstraction not in SUPPORTED_ABSTRACTIONS:
            raise ValueError(
                f"control_abstraction: {control_abstraction!r} is not served (our laws command thrust and body "
                f"moments; use one of {', '.join(SUPPORTED_ABSTRACTIONS)})"
            )
        self.params = params if params is not None else params_from_rotorpy(quad_params, aero=aero)
        self.sensor = Sensor(dict(noise) if isinstance(noise, Mapping) else noise)
        if sensing is None and noise is not None:
            sensing = self.sensor.noise
        if sensing is not None and controller not in flight_controllers():
            raise ValueError(
                f"sensing: {controller!r} has no flight rule to design for a sensing (flight rules: "
                f"{', '.join(flight_controllers())})"
            )
        # the core's rule (simulate's gain_set="auto" on the rigid body): the flight rule where the law has one,
        # designed for the expected sensing (default the estimator DEFAULT_SENSING), else the law's defaults
        design = DEFAULT_SENSING if sensing is None else (dict(sensing) if isinstance(sensing, Mapping) else sensing)
        base, self.gain_set = run_gains(controller, "rigid-body", params=self.params,
                                        gains=dict(gains) if gains is not None else None, noise=design, rate=rate)
        self.controller = Controller(controller, self.params, base)
        self.control_abstraction = control_abstraction
        # RotorPy's own allocation for this vehicle: [T, M] = f_to_TM @ rotor thrusts.
        self._thrust_moment_to_forces = np.asarray(Multirotor(dict(quad_params)).TM_to_f, dtype=float)
        self._k_eta = float(quad_params["k_eta"])
        self._speed_min = float(quad_params["rotor_speed_min"])
        self._speed_max = float(quad_params["rotor_speed_max"])
        self._last_t: Optional[float] = None
        self.last_output: Optional[ControlOutput] = None
        self.last_saturated = False

    @property
    def name(self) -> str:
        """The law's name."""
        return self.controller.name

    def reset(self) -> None:
        """Forgets the law's internal state (adapted weights, observers, integrators)."""
        self.controller.reset()
        self.sensor.reset()
        self._last_t = None
        self.last_output = None
        self.last_saturated = False

    def update(self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]) -> Dict[str, Any]:
        """One control step: RotorPy's time [s], state and flat outputs in, its command dict out."""
        if self._last_t is not None and t < self._last_t:
            self.reset()
        dt = 0.0 if self._last_t is None else float(t) - self._last_t
        self._last_t = float(t)
        ours = state_from_rotorpy(state)
        if not self.sensor.is_perfect:
            ours = self.sensor.measure(ours, dt)
        out = self.controller.update(float(t), ours, reference_from_flat(flat_output))
        thrust = float(out.thrust)
        moment = np.array(out.torque, dtype=float)
        forces = self._thrust_moment_to_forces @ np.concatenate(([thrust], moment))
        speeds = np.sign(forces) * np.sqrt(np.abs(forces) / self._k_eta)
        self.last_saturated = bool(
            np.any(forces < 0.0) or np.any(speeds < self._speed_min) or np.any(speeds > self._speed_max)
        )
        self.controller.set_saturated(self.last_saturated)
        self.last_output = out
        return {
            "cmd_thrust": thrust,
            "cmd_moment": moment,
            "cmd_motor_speeds": speeds,
            "cmd_motor_thrusts": forces,
            "cmd_q": quaternion_from_euler(out.attitude_command),
        }

    def __repr__(self) -> str:
        return f"RotorPyController({self.name!r}, control_abstraction={self.control_abstraction!r})"


# --- se3-tuned: RotorPy's SE3Control with gains from the project's tuning search (issue 18, item 4) --------------
#
# RotorPy's SE3Control flies fixed default gains (kp_pos (6.5, 6.5, 15), kd_pos (4, 4, 9), kp_att 544 / kd_att
# 46.64 on the Hummingbird, from its parameter dict). ``se3_tuned`` gives it the gains the project's own search
# (:mod:`nnftsmc.tuning`: the objective J and the coordinate search, unchanged) finds per vehicle and rate, so
# that the peer is tuned as carefully as ours; the results are cached in ``se3_tuned.json`` beside this module.

#: The file :func:`se3_tuned` reads (written by :func:`write_se3_table`, ``python -m nnftsmc.integrations.rotorpy``).
SE3_TABLE = __import__("pathlib").Path(__file__).with_name("se3_tuned.json")

#: The searched SE3Control gains, in search order: ``kp_pos``/``kd_pos`` are the horizontal (x, y) position and
#: velocity gains, the vertical ones keep SE3Control's default ratio to them (15/6.5 and 9/4); ``kp_att`` and
#: ``kd_att`` its attitude and body-rate gains. Bounds: a factor 20 either side of RotorPy's Hummingbird values.
SE3_SEARCH_SPACE = None  # filled below (needs nnftsmc.tuning.Gain)

#: SE3Control's default vertical-to-horizontal gain ratios (position, velocity), kept by the search.
SE3_VERTICAL_RATIO = (15.0 / 6.5, 9.0 / 4.0)

#: The tuning flights: (name, trajectory kind, size as a share of the vehicle's scale, frequency [Hz] or
#: duration). Not the study's cells: a 0.75-scale circle at 0.25 Hz and a diagonal 0.5-scale raw step.
SE3_TUNING_FLIGHTS = (("circle", 0.75, 0.25), ("step", 0.5, 0.0))

#: Duration of a tuning flight [s], and the window the steady-state RMS is taken over (the last seconds).
SE3_TUNING_DURATION = 5.0
SE3_STEADY_WINDOW = 2.5

#: A tuning flight whose position error ever exceeds this [m] (or whose state is not finite) fails it.
SE3_FAILURE_BOUND = 1.0

#: The sensing the search flies (the flight rule's default estimator, as ours are designed for), and its seed.
SE3_TUNING_SENSING = "ekf-mocap"
SE3_TUNING_SEED = 3


def body_rate_from_euler_rate(attitude: Sequence[float], euler_rate: Sequence[float]) -> np.ndarray:
    """The body rate ``ω = W(η) η̇`` [rad/s] of ZYX Euler-angle rates (the inverse of
    :func:`euler_rate_from_body_rate`): ``ω_x = φ̇ − sθ ψ̇``, ``ω_y = cφ θ̇ + sφ cθ ψ̇``,
    ``ω_z = −sφ θ̇ + cφ cθ ψ̇``."""
    phi, theta = float(attitude[0]), float(attitude[1])
    dphi, dtheta, dpsi = (float(v) for v in euler_rate)
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return np.array([dphi - st * dpsi, cf * dtheta + sf * ct * dpsi, -sf * dtheta + cf * ct * dpsi])


class MeasuredController:
    """Any RotorPy controller (``SE3Control`` …) given a state estimate instead of RotorPy's exact state: the
    error of ``noise`` (:class:`nnftsmc.Sensor`, as :class:`RotorPyController`'s ``noise=``) is added on our
    state (position, velocity, ZYX attitude, Euler-angle rates) and converted back (quaternion, body rate), so
    both kinds of controller meet the same estimate errors. ``update`` passes on the wrapped controller's
    command dict; an update at an earlier time resets the sensor (a new run)."""

    def __init__(self, controller: Any, noise: Any = None) -> None:
        self.controller = controller
        self.sensor = Sensor(dict(noise) if isinstance(noise, Mapping) else noise)
        self._last_t: Optional[float] = None

    def update(self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]) -> Dict[str, Any]:
        if self._last_t is not None and t < self._last_t:
            self.sensor.reset()
            self._last_t = None
        dt = 0.0 if self._last_t is None else float(t) - self._last_t
        self._last_t = float(t)
        if self.sensor.is_perfect:
            return self.controller.update(t, state, flat_output)
        m = self.sensor.measure(state_from_rotorpy(state), dt)
        measured = dict(state)
        measured.update(
            x=np.asarray(m["position"], dtype=float),
            v=np.asarray(m["velocity"], dtype=float),
            q=quaternion_from_euler(m["attitude"]),
            w=body_rate_from_euler_rate(m["attitude"], m["attitude_rate"]),
        )
        return self.controller.update(t, measured, flat_output)


def _se3_space() -> Any:
    from ..tuning import Gain

    return (
        Gain("kp_pos", 6.5 / 20, 6.5 * 20, 6.5, "1/s²"),
        Gain("kd_pos", 4.0 / 20, 4.0 * 20, 4.0, "1/s"),
        Gain("kp_att", 544.0 / 20, 544.0 * 20, 544.0, "1/s²"),
        Gain("kd_att", 46.64 / 20, 46.64 * 20, 46.64, "1/s"),
    )


SE3_SEARCH_SPACE = _se3_space()


def se3_default_gains(quad_params: Mapping[str, Any]) -> Dict[str, float]:
    """SE3Control's own gains for ``quad_params`` as search keys (the start of :func:`tune_se3`)."""
    from rotorpy.controllers.quadrotor_control import SE3Control

    c = SE3Control(dict(quad_params))
    return {
        "kp_pos": float(np.asarray(c.kp_pos)[0]),
        "kd_pos": float(np.asarray(c.kd_pos)[0]),
        "kp_att": float(c.kp_att),
        "kd_att": float(c.kd_att),
    }


def make_se3(quad_params: Mapping[str, Any], gains: Optional[Mapping[str, float]] = None) -> Any:
    """RotorPy's ``SE3Control(quad_params)`` with the search keys ``gains`` (:data:`SE3_SEARCH_SPACE`) set
    over its defaults."""
    from rotorpy.controllers.quadrotor_control import SE3Control

    c = SE3Control(dict(quad_params))
    g = {**se3_default_gains(quad_params), **dict(gains or {})}
    for key, value in g.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"gains.{key}: must be a positive finite number, got {value!r}")
    zp, zd = SE3_VERTICAL_RATIO
    c.kp_pos = np.array([g["kp_pos"], g["kp_pos"], zp * g["kp_pos"]])
    c.kd_pos = np.array([g["kd_pos"], g["kd_pos"], zd * g["kd_pos"]])
    c.kp_att = float(g["kp_att"])
    c.kd_att = float(g["kd_att"])
    c.kp_vel = 0.1 * c.kp_pos
    return c


def _tuning_trajectory(kind: str, size: float, freq: float) -> Any:
    if kind == "circle":
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj

        return ThreeDCircularTraj(radius=np.array([size, size, 0.0]), freq=np.array([freq, freq, 0.0]))
    from rotorpy.trajectories.hover_traj import HoverTraj

    return HoverTraj(x0=np.array([size, size, 0.0]))


def se3_flight_metrics(result: Mapping[str, Any], steady_window: float = SE3_STEADY_WINDOW) -> Dict[str, object]:
    """The objective's metrics (:func:`nnftsmc.tuning.cost`) of a RotorPy run: ``steady`` the RMS of
    ``‖x − x_d‖`` over the last ``steady_window`` s, ``rmse`` over the whole run, ``itae`` ``∫ t Σ|e_i| dt``,
    ``tv_u`` / ``tv_tau`` the total variation per second of the thrust and of the three moments summed;
    ``status`` ``"completed"`` unless the state went non-finite or the error passed :data:`SE3_FAILURE_BOUND`."""
    t = np.asarray(result["time"], dtype=float)
    x = np.asarray(result["state"]["x"], dtype=float)
    e = x - np.asarray(result["flat"]["x"], dtype=float)
    norm = np.linalg.norm(e, axis=1)
    if not np.all(np.isfinite(norm)) or result["exit"].name != "TIMEOUT":
        return {"status": f"ended: {result['exit'].name}"}
    if float(np.max(norm)) > SE3_FAILURE_BOUND:
        return {"status": f"error {float(np.max(norm)):.3g} m > {SE3_FAILURE_BOUND} m"}
    span = float(t[-1] - t[0])
    dt = np.diff(t)
    thrust = np.asarray(result["control"]["cmd_thrust"], dtype=float).reshape(-1)
    moment = np.asarray(result["control"]["cmd_moment"], dtype=float).reshape(len(t), -1)
    late = t >= t[-1] - steady_window - 1e-9
    return {
        "status": "completed",
        "steady": float(np.sqrt(np.mean(norm[late] ** 2))),
        "rmse": float(np.sqrt(np.mean(norm**2))),
        "itae": float(np.sum(t[1:] * np.sum(np.abs(e[1:]), axis=1) * dt)),
        "tv_u": float(np.sum(np.abs(np.diff(thrust))) / span),
        "tv_tau": float(np.sum(np.abs(np.diff(moment, axis=0))) / span),
    }


def evaluate_se3(
    quad_params: Mapping[str, Any],
    gains: Mapping[str, float],
    rate: float = DESIGN_RATE,
    *,
    scale: float = 1.0,
    sensing: Any = SE3_TUNING_SENSING,
    duration: float = SE3_TUNING_DURATION,
) -> Any:
    """``gains`` (search keys) flown in SE3Control on :data:`SE3_TUNING_FLIGHTS` (sizes × ``scale`` [m]) at
    ``rate`` [Hz], given the estimate ``sensing`` (seed :data:`SE3_TUNING_SEED`), aerodynamics on, calm air: a
    :class:`nnftsmc.tuning.Evaluation` with the project's objective ``J`` (:func:`nnftsmc.tuning.cost`)."""
    from rotorpy.environments import Environment

    from ..tuning import Evaluation, cost

    noise: Any = None
    if sensing is not None:
        noise = dict(_noise_model(sensing))
        noise["seed"] = SE3_TUNING_SEED
    runs: Dict[Any, Dict[str, object]] = {}
    for name, size, freq in SE3_TUNING_FLIGHTS:
        traj = _tuning_trajectory(name, size * scale, freq)
        start = initial_state_on(_tuning_trajectory("circle", size * scale, freq) if name == "circle" else
                                 _hover_at_origin(), quad_params)
        try:
            controller = MeasuredController(make_se3(quad_params, gains), noise)
        except ValueError as e:
            runs[name] = {"status": f"rejected: {e}"}
            return Evaluation(dict(gains), math.inf, runs)
        vehicle = Multirotor(dict(quad_params), initial_state=start, control_abstraction="cmd_ctbm")
        env = Environment(vehicle=vehicle, controller=controller, trajectory=traj, sim_rate=rate)
        try:
            with np.errstate(all="ignore"):
                result = env.run(t_final=duration, terminate=False)
        except Exception as e:  # noqa: BLE001 - a step that raises fails the flight
            runs[name] = {"status": f"raised {type(e).__name__}"}
            return Evaluation(dict(gains), math.inf, runs)
        runs[name] = se3_flight_metrics(result)
        if runs[name]["status"] != "completed":
            break
    return Evaluation(dict(gains), cost(runs), runs)


def _hover_at_origin() -> Any:
    from rotorpy.trajectories.hover_traj import HoverTraj

    return HoverTraj(x0=np.zeros(3))


def _noise_model(sensing: Any) -> Dict[str, Any]:
    from .._nnftsmc import noise_model

    return noise_model(dict(sensing) if isinstance(sensing, Mapping) else sensing)


def tune_se3(
    quad_params: Mapping[str, Any],
    rate: float = DESIGN_RATE,
    *,
    scale: float = 1.0,
    sensing: Any = SE3_TUNING_SENSING,
    on_evaluation: Any = None,
) -> Any:
    """The project's coordinate search (:func:`nnftsmc.tuning.coordinate_search`: the same factors, sweeps and
    improvement threshold) over SE3Control's :data:`SE3_SEARCH_SPACE` for one vehicle at ``rate``, from
    SE3Control's own gains, with :func:`evaluate_se3` as the objective (``scale`` [m]: the vehicle's size of
    trajectory, 1 m for the Hummingbird, 0.5 m for the Crazyflie). Returns the
    :class:`nnftsmc.tuning.TuningResult`."""
    from ..tuning import coordinate_search

    start = se3_default_gains(quad_params)
    return coordinate_search(
        start,
        space=SE3_SEARCH_SPACE,
        on_evaluation=on_evaluation,
        evaluator=lambda g: evaluate_se3(quad_params, g, rate, scale=scale, sensing=sensing),
    )


#: The vehicles of the cached table: name → (RotorPy parameter module, the size of its manoeuvres [m]).
SE3_VEHICLES = {
    "hummingbird": ("hummingbird_params", 1.0),
    "crazyflie": ("crazyflie_params", 0.5),
    "crazyflie-brushless": ("crazyfliebrushless_params", 0.5),
    "px4-sih": ("px4_sihsim_quadx_params", 1.0),
}


def se3_vehicles(names: Optional[Sequence[str]] = None) -> Dict[str, Tuple[Mapping[str, Any], float]]:
    """``{name: (quad_params, scale)}`` of :data:`SE3_VEHICLES` (all, or ``names``), for :func:`write_se3_table`."""
    import importlib

    out = {}
    for name in names if names is not None else SE3_VEHICLES:
        if name not in SE3_VEHICLES:
            raise ValueError(f"vehicle: {name!r} is not one of {', '.join(SE3_VEHICLES)}")
        module, scale = SE3_VEHICLES[name]
        out[name] = (importlib.import_module(f"rotorpy.vehicles.{module}").quad_params, scale)
    return out


def _se3_key(vehicle: str, rate: float) -> str:
    return f"{vehicle}@{float(rate):g}"


def load_se3_table(path: Any = None) -> Dict[str, Any]:
    """The cached table of :func:`write_se3_table`: ``{"vehicle@rate": {"gains": …, "mass": …, "cost": …,
    "default_cost": …, "evaluations": …}}`` (empty when the file does not exist)."""
    import json

    p = __import__("pathlib").Path(path) if path is not None else SE3_TABLE
    if not p.exists():
        return {}
    return dict(json.loads(p.read_text())["entries"])


def se3_tuned_gains(vehicle: str, rate: float = DESIGN_RATE, quad_params: Optional[Mapping[str, Any]] = None,
                    path: Any = None) -> Dict[str, float]:
    """The cached tuned gains of ``vehicle`` at ``rate`` (:data:`SE3_TABLE`); ``ValueError`` naming the cached
    entries when there is none, or when ``quad_params``' mass is not the one the entry was tuned for."""
    table = load_se3_table(path)
    key = _se3_key(vehicle, rate)
    if key not in table:
        raise ValueError(
            f"vehicle: no tuned SE3Control gains for {key!r} (cached: {', '.join(sorted(table)) or 'none'}; "
            "tune with nnftsmc.integrations.rotorpy.tune_se3)"
        )
    entry = table[key]
    if quad_params is not None and abs(float(quad_params["mass"]) - float(entry["mass"])) > 1e-9 * float(entry["mass"]):
        raise ValueError(
            f"quad_params: mass {quad_params['mass']} is not the {entry['mass']} kg the {key!r} gains were tuned for"
        )
    return {k: float(v) for k, v in entry["gains"].items()}


def se3_tuned(quad_params: Mapping[str, Any], vehicle: str, rate: float = DESIGN_RATE, path: Any = None) -> Any:
    """RotorPy's ``SE3Control`` with the tuned gains of ``vehicle`` at ``rate`` (:func:`se3_tuned_gains`) —
    the ``se3-tuned`` peer of the flight study."""
    return make_se3(quad_params, se3_tuned_gains(vehicle, rate, quad_params, path))


def se3_tuned_for(quad_params: Mapping[str, Any], rate: float = DESIGN_RATE, path: Any = None) -> Any:
    """:func:`se3_tuned` for whichever vehicle of the cached table has ``quad_params``' mass at ``rate`` — the
    factory ``PEERS['se3-tuned']`` of the flight study (``f(quad_params, rate)``); ``ValueError`` naming the
    cached entries when none matches."""
    table = load_se3_table(path)
    mass = float(quad_params["mass"])
    for key, entry in sorted(table.items()):
        vehicle, _, at = key.rpartition("@")
        if float(at) == float(rate) and abs(mass - float(entry["mass"])) <= 1e-9 * float(entry["mass"]):
            return se3_tuned(quad_params, vehicle, rate, path)
    raise ValueError(
        f"quad_params: no tuned SE3Control gains for a {mass} kg vehicle at {float(rate):g} Hz (cached: "
        f"{', '.join(sorted(table)) or 'none'}; tune with python -m nnftsmc.integrations.rotorpy tune-se3)"
    )


#: RotorPy controllers that are peers, not laws of ours, by name → factory ``f(quad_params, rate)``: what the
#: flight study (``benches/flight.py study``) flies beside RotorPy's ``SE3Control``. ``se3-tuned`` is there when
#: the cached table (:data:`SE3_TABLE`) is.
PEERS: Dict[str, Any] = {"se3-tuned": se3_tuned_for} if SE3_TABLE.exists() else {}


def write_se3_table(vehicles: Mapping[str, Tuple[Mapping[str, Any], float]], rates: Sequence[float],
                    path: Any = None, log: Any = print) -> Dict[str, Any]:
    """Runs :func:`tune_se3` for every ``{name: (quad_params, scale)}`` at every rate and writes the table
    (merged into an existing file)."""
    import json
    import time

    p = __import__("pathlib").Path(path) if path is not None else SE3_TABLE
    table = load_se3_table(p)
    for name, (quad_params, scale) in vehicles.items():
        for rate in rates:
            t0 = time.perf_counter()
            r = tune_se3(quad_params, rate, scale=scale)
            table[_se3_key(name, rate)] = {
                "gains": r.best.gains,
                "default_gains": r.start.gains,
                "mass": float(quad_params["mass"]),
                "cost": r.best.cost,
                "default_cost": r.start.cost,
                "evaluations": r.evaluations,
                "steady_mm": {k: 1e3 * float(v["steady"]) for k, v in r.best.runs.items()},
                "default_steady_mm": {k: 1e3 * float(v["steady"]) for k, v in r.start.runs.items()},
            }
            log(f"{name} @ {rate:g} Hz: J {r.start.cost:.3f} -> {r.best.cost:.3f} in {r.evaluations} evaluations "
                f"({time.perf_counter() - t0:.0f} s): {r.best.gains}")
            p.write_text(json.dumps({"about": "SE3Control gains from nnftsmc.integrations.rotorpy.tune_se3 "
                                     "(docs/FLIGHT.md, se3-tuned)", "entries": table}, indent=1, sort_keys=True)
                         + "\n")
    return table


def _main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m nnftsmc.integrations.rotorpy tune-se3 [--vehicles a,b] [--rates 100,500] [--out FILE]``:
    (re)writes the cached se3-tuned table (:func:`write_se3_table`)."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m nnftsmc.integrations.rotorpy")
    ap.add_argument("command", choices=("tune-se3",))
    ap.add_argument("--vehicles", default=",".join(SE3_VEHICLES))
    ap.add_argument("--rates", default="100,500")
    ap.add_argument("--out", default=str(SE3_TABLE))
    a = ap.parse_args(argv)
    write_se3_table(se3_vehicles(a.vehicles.split(",")), [float(r) for r in a.rates.split(",")], path=a.out,
                    log=lambda m: print(m, flush=True))
    return 0


if __name__ == "__main__":  # pragma: no cover - a long run, the command of docs/FLIGHT.md
    raise SystemExit(_main())
