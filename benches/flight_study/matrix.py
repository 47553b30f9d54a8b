"""What the RotorPy flight study flies: vehicles, trajectories, winds, sensing, rates, controllers, and the grids
of the study and of its figures. Every builder of a flight's pieces lives here (one place; ``fly`` only runs them).

Names (used on the command line, in the JSON records and on the pages):

- **vehicles** (:data:`VEHICLES`): RotorPy 3.0's ``hummingbird`` (0.5 kg, T/W ≈ 10, 5 ms motors), ``crazyflie``
  (30 g, T/W ≈ 2, 72 ms), ``crazyflie-brushless`` (44 g, T/W ≈ 3.6, 50 ms) and ``px4-sih`` (PX4's SIH quad:
  1 kg, T/W 2, 50 ms), with RotorPy's aerodynamics on.
- **trajectories** (:data:`TRAJECTORIES`): ``circle`` (the slow circle of issue 11: 0.2 Hz), ``forward`` (the
  same with RotorPy's forward yaw), ``step`` (a raw set-point step), ``circle-fast`` (the circle at the vehicle's
  fast centripetal acceleration :attr:`Vehicle.fast_acceleration`), ``figure8`` (a figure-eight with its heading
  along the velocity, :class:`FigureEight`), ``minsnap`` (RotorPy's ``MinSnap`` through six waypoints,
  :func:`minsnap_path`) and, for the speed figure, ``circle@K`` (the circle at K × the fast acceleration).
- **winds** (:data:`WINDS`): ``none``, ``constant``, ``gusty`` (issue 11's sinusoids) and ``turbulent`` (a seeded
  first-order Gauss–Markov turbulence about a mean, :class:`TurbulentWind`).
- **sensing** (:data:`SENSING`): ``perfect`` and every preset of :data:`nnftsmc.NOISE_PRESETS`; ``NAME*K`` is the
  preset with every standard deviation and bias × K (the noise figure).
- **controllers** (:data:`STUDY_CONTROLLERS`): ``nn-nftsmc``, ``indi``, ``px4`` (ours, through
  :class:`nnftsmc.integrations.rotorpy.RotorPyController`, their flight rules), ``se3`` (RotorPy's
  ``SE3Control``, default gains) and ``se3-tuned`` (``SE3Control`` with tuned gains, when
  :func:`peer_factory` finds it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import nnftsmc

try:
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.trajectories.minsnap import MinSnap
    from rotorpy.vehicles import crazyflie_params, crazyfliebrushless_params, hummingbird_params
    from rotorpy.vehicles import px4_sihsim_quadx_params
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import ConstantWind, NoWind
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("benches/flight.py needs RotorPy: pip install 'nnftsmc[rotorpy]'") from e

from nnftsmc.integrations import rotorpy as rotorpy_integration
from nnftsmc.integrations.rotorpy import (
    MeasuredController,
    RotorPyController,
    initial_state_on,
    quaternion_from_euler,
    state_from_rotorpy,
)

#: The law under study and the baseline of issue 11's verdicts (RotorPy's ``SE3Control``).
STUDIED = "nn-nftsmc"
BASELINE = "se3"
#: RotorPy's ``SE3Control`` with tuned gains: flown when :func:`peer_factory` finds it.
SE3_TUNED = "se3-tuned"
#: The prefix that names our laws explicitly (our ``se3`` shares its name with RotorPy's baseline).
OURS_PREFIX = "nnftsmc:"

TRANSIENT = 2.0  # s: errors are measured after it
COMPLETION_BOUND = 0.5  # m: a flight completes when ‖x − x_d‖ stays below it after the transient
GRAVITY = 9.81  # m/s² (RotorPy's)

CIRCLE_CENTER = (0.0, 0.0, 1.0)  # m
CIRCLE_FREQUENCY = 0.2  # Hz: the slow circle, every vehicle
STEP_START = (0.0, 0.0, 1.0)  # m: where the step's vehicle hovers at t = 0
STEP_DIRECTION = (2.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0)  # unit vector: the step moves x, y and z at once
CONSTANT_WIND = (2.0, 0.0, 0.0)  # m/s
GUSTY_MEAN = (1.5, 0.0, 0.0)  # m/s
#: The gusts of :class:`GustyWind`: ``(frequency [Hz], amplitude (x, y, z) [m/s], phase (x, y, z) [rad])``.
#: Every component is above 0.5 Hz; the three frequencies share a 10 s period.
GUSTS = (
    (0.7, (1.0, 0.8, 0.3), (0.0, 1.0, 2.0)),
    (1.1, (0.7, 0.9, 0.2), (0.5, 2.5, 4.0)),
    (1.7, (0.5, 0.6, 0.15), (1.5, 0.3, 3.0)),
)
#: The ``turbulent`` wind: mean [m/s], standard deviation per axis [m/s], correlation time [s], seed, and the
#: grid [s] it is drawn on (linear interpolation between: the same field whatever the simulation rate).
TURBULENCE_MEAN = (1.5, 0.0, 0.0)
TURBULENCE_SIGMA = (1.0, 1.0, 0.4)
TURBULENCE_TIME = 0.5
TURBULENCE_SEED = 7
TURBULENCE_GRID = 0.01

#: The fast circle's centripetal acceleration: ``FAST_FRACTION · g · √((T/W)² − 1)`` (that fraction of the
#: horizontal acceleration the vehicle's full thrust could hold level), at most ``FAST_CAP · g``.
FAST_FRACTION = 0.3
FAST_CAP = 1.5
#: The figure-eight's peak acceleration and the min-snap path's average speed, relative to the fast circle's.
FIGURE8_ACCEL_FRACTION = 0.5
MINSNAP_SPEED_FRACTION = 0.4
#: The min-snap path's waypoints, in units of the vehicle's circle radius, about :data:`CIRCLE_CENTER`.
MINSNAP_WAYPOINTS = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.2), (1.0, 1.0, 0.4), (0.0, 1.0, 0.2), (-1.0, 0.5, 0.0),
                     (0.0, 0.0, 0.0))

#: The speed figure's circles: fractions of the fast centripetal acceleration.
SPEED_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
#: The noise figure's scales of the default estimator's errors (``ekf-mocap``).
NOISE_SCALES = (0, 1, 2, 3, 4)
NOISE_FIGURE_PRESET = "ekf-mocap"


@dataclass(frozen=True)
class Vehicle:
    """A RotorPy vehicle of the study and the size of its manoeuvres."""

    label: str
    quad_params: Mapping[str, Any]
    circle_radius: float  # m
    step_distance: float  # m

    @property
    def thrust_to_weight(self) -> float:
        """All rotors at their top speed over the weight."""
        p = self.quad_params
        n = int(p.get("num_rotors", len(p["rotor_pos"])))
        return n * float(p["k_eta"]) * float(p["rotor_speed_max"]) ** 2 / (float(p["mass"]) * GRAVITY)

    @property
    def fast_acceleration(self) -> float:
        """The fast circle's centripetal acceleration [m/s²] (see :data:`FAST_FRACTION`)."""
        level = GRAVITY * math.sqrt(max(self.thrust_to_weight**2 - 1.0, 0.0))
        return min(FAST_FRACTION * level, FAST_CAP * GRAVITY)


VEHICLES = {
    "hummingbird": Vehicle("Hummingbird", hummingbird_params.quad_params, circle_radius=1.0, step_distance=1.0),
    "crazyflie": Vehicle("Crazyflie", crazyflie_params.quad_params, circle_radius=0.5, step_distance=0.3),
    "crazyflie-brushless": Vehicle(
        "Crazyflie brushless", crazyfliebrushless_params.quad_params, circle_radius=0.5, step_distance=0.3
    ),
    "px4-sih": Vehicle("PX4 SIH quad", px4_sihsim_quadx_params.quad_params, circle_radius=1.0, step_distance=1.0),
}
#: Every trajectory name (``circle@K`` besides); issue 11's three first, in the order its pages sort them.
TRAJECTORIES = ("circle", "forward", "step", "circle-fast", "figure8", "minsnap")
WINDS = ("none", "constant", "gusty", "turbulent")
SENSING = ("perfect",) + tuple(p for p in nnftsmc.NOISE_PRESETS if p != "perfect")
RATES = (100, 200, 500)
DURATION = 10.0  # s

#: Issue 11's matrix (``benches/flight.py`` without a sub-command): its defaults, unchanged.
LEGACY = {
    "vehicles": ("hummingbird", "crazyflie"),
    "trajectories": ("circle", "forward", "step"),
    "winds": ("none", "constant", "gusty"),
    "rates": RATES,
    "controllers": (STUDIED, BASELINE),
}
#: The study of issue 18: its full grid.
STUDY_CONTROLLERS = (STUDIED, "indi", "px4", BASELINE, SE3_TUNED)
STUDY_TRAJECTORIES = ("circle", "circle-fast", "figure8", "minsnap", "step")
FULL_GRID = {
    "vehicles": tuple(VEHICLES),
    "trajectories": STUDY_TRAJECTORIES,
    "winds": ("none", "constant", "turbulent"),
    "sensing": SENSING,
    "rates": (100, 500),
    "controllers": STUDY_CONTROLLERS,
}
#: The reduced grid: slices of the full one that together cover every value of every dimension at least once
#: (what a shared 2-core machine flies in well under an hour; the full grid is :data:`FULL_GRID`).
REDUCED_GRID = (
    # 500 Hz
    dict(FULL_GRID, vehicles=("hummingbird",), trajectories=("circle",), winds=("none",), sensing=("ekf-mocap",),
         rates=(500,)),
    # the other presets
    dict(FULL_GRID, vehicles=("hummingbird",), trajectories=("circle",), winds=("none",), sensing=("mocap", "ekf-gnss"),
         rates=(100,)),
    # the winds
    dict(FULL_GRID, vehicles=("hummingbird",), trajectories=("circle",), winds=("constant", "turbulent"),
         sensing=("ekf-mocap",), rates=(100,)),
    # every vehicle, trajectory and controller under the default estimator; calm; 100 Hz
    dict(FULL_GRID, winds=("none",), sensing=("ekf-mocap",), rates=(100,)),
    # a perfect state: the slow and the fast circle (the speed figure's ends)
    dict(FULL_GRID, trajectories=("circle", "circle-fast"), winds=("none",), sensing=("perfect",), rates=(100,)),
)


# --- sensing ---------------------------------------------------------------------------------------------------


def parse_sensing(name: str) -> Tuple[str, float]:
    """``"ekf-mocap*2"`` → ``("ekf-mocap", 2.0)``; a bare preset has scale 1. Unknown presets raise ``ValueError``."""
    preset, _, scale = name.partition("*")
    if preset not in SENSING:
        raise ValueError(f"sensing: {preset!r} is not one of {', '.join(SENSING)}")
    try:
        k = float(scale) if scale else 1.0
    except ValueError:
        raise ValueError(f"sensing: the scale of {name!r} is not a number") from None
    if not (math.isfinite(k) and k >= 0):
        raise ValueError(f"sensing: the scale of {name!r} must be finite and ≥ 0")
    return preset, k


def noise_of(name: str) -> Optional[Dict[str, Any]]:
    """The noise dict of a sensing name (every standard deviation and bias × the scale; correlation times kept),
    None for a perfect state (``perfect``, or any preset × 0)."""
    preset, k = parse_sensing(name)
    if preset == "perfect" or k == 0:
        return None
    noise = dict(nnftsmc.Sensor(preset).noise)
    scaled: Dict[str, Any] = {}
    for channel, spec in noise.items():
        if channel == "seed":
            scaled[channel] = spec
        elif isinstance(spec, Mapping):
            scaled[channel] = {key: (v if key == "correlation_time" else v * k) for key, v in spec.items()}
        else:
            scaled[channel] = float(spec) * k
    return scaled


#: A RotorPy controller of someone else's (``SE3Control``) given the state estimate our laws are given (the same
#: :class:`nnftsmc.Sensor` draws on our state, converted back to RotorPy's): the adapter's own wrapper.
EstimatedState = MeasuredController
body_rate_from_euler_rate = rotorpy_integration.body_rate_from_euler_rate


# --- controllers -----------------------------------------------------------------------------------------------


def peer_factory(name: str) -> Optional[Callable[[Mapping[str, Any], float], Any]]:
    """A RotorPy controller factory ``f(quad_params, rate)`` for a peer that is not a law of ours, or None when
    this installation has none by that name: ``se3`` is RotorPy's ``SE3Control`` (its default gains, whatever
    the rate); other peers are looked up in ``nnftsmc.integrations.rotorpy.PEERS`` (a mapping name → factory),
    where ``se3-tuned`` lives (:func:`nnftsmc.integrations.rotorpy.se3_tuned_for`)."""
    if name == BASELINE:
        return lambda quad_params, rate: SE3Control(quad_params)
    peers = getattr(rotorpy_integration, "PEERS", None)
    if isinstance(peers, Mapping) and callable(peers.get(name)):
        return peers[name]
    return None


def controller_names() -> List[str]:
    """Every name :func:`make_controller` accepts (``se3-tuned`` only where :func:`peer_factory` finds it)."""
    ours = nnftsmc.controllers()
    extra = [SE3_TUNED] if peer_factory(SE3_TUNED) is not None else []
    return [BASELINE] + extra + [n for n in ours if n != BASELINE] + [OURS_PREFIX + n for n in ours]


def known_controller_names() -> List[str]:
    """Every name the command line takes: :func:`controller_names` and ``se3-tuned`` even where it is missing
    (skipped then, with a message)."""
    names = controller_names()
    return names if SE3_TUNED in names else names[:1] + [SE3_TUNED] + names[1:]


def canonical_controller(name: str) -> str:
    """``nnftsmc:NAME`` → ``NAME`` unless ``NAME`` is the baseline's name; unknown names raise ``ValueError``."""
    if name not in known_controller_names():
        raise ValueError(f"controller: {name!r} is not one of {', '.join(controller_names())}")
    if name.startswith(OURS_PREFIX) and name[len(OURS_PREFIX) :] != BASELINE:
        return name[len(OURS_PREFIX) :]
    return name


def is_peer(name: str) -> bool:
    """A controller that is not a law of ours (RotorPy's ``SE3Control`` and its tuned version)."""
    return canonical_controller(name) in (BASELINE, SE3_TUNED)


def make_controller(
    name: str, quad_params: Mapping[str, Any], sensing: str = "perfect", design: Optional[str] = None,
    rate: float = 100.0, *, gains: Optional[Mapping[str, Any]] = None, law_rate: Optional[float] = None,
) -> Any:
    """The controller of a flight: a peer (:func:`peer_factory`) given the estimate of ``sensing`` through
    :class:`EstimatedState`; otherwise our law, built as a user does: ``RotorPyController(quad_params, name)``
    for a perfect state, ``RotorPyController(quad_params, name, noise=...)`` under an estimate (its flight rule
    then designs for that estimate), ``sensing=design`` when ``design`` names another one. ``rate`` [Hz] is the
    loop rate the peer's gains are for (``se3-tuned``'s table has one entry per vehicle and rate); our laws take
    theirs from the first two updates, as a user's do, their flight gains designed for the adapter's rate
    unless ``law_rate`` [Hz] names one (``benches/agility.py`` designs for the rate it flies). ``gains``: over our
    law's flight gains (``RotorPyController``'s ``gains``)."""
    name = canonical_controller(name)
    noise = noise_of(sensing)
    if is_peer(name):
        factory = peer_factory(name)
        if factory is None:
            raise ValueError(f"controller: {name!r} is not available in this installation (see peer_factory)")
        peer = factory(quad_params, rate)
        return peer if noise is None else EstimatedState(peer, noise)
    law = name[len(OURS_PREFIX) :] if name.startswith(OURS_PREFIX) else name
    kwargs: Dict[str, Any] = {}
    if noise is not None:
        kwargs["noise"] = noise
    if design is not None:
        design_noise = noise_of(design)
        kwargs["sensing"] = "perfect" if design_noise is None else design_noise
    if gains is not None:
        kwargs["gains"] = dict(gains)
    if law_rate is not None:
        kwargs["rate"] = law_rate
    return RotorPyController(quad_params, law, control_abstraction="cmd_ctbm", **kwargs)


# --- trajectories ----------------------------------------------------------------------------------------------


class FigureEight:
    """A horizontal figure-eight at constant altitude with its heading along the velocity (forward yaw):
    ``x = A sin ωt``, ``y = (B/2) sin 2ωt`` about ``center``, ``ψ = atan2(ẏ, ẋ)`` (wrapped into (−π, π], its
    rate and acceleration analytic). The speed never vanishes (ẋ = 0 only where ẏ = ∓Bω), so the heading is
    smooth; it turns fastest, at ``A ω / B`` rad/s, at the lobes' ends."""

    def __init__(self, center: Sequence[float], a: float, b: float, omega: float) -> None:
        if not (a > 0 and b > 0 and omega > 0):
            raise ValueError(f"FigureEight: a, b and omega must be positive, got {a}, {b}, {omega}")
        self.center = np.array(center, dtype=float)
        self.a, self.b, self.omega = float(a), float(b), float(omega)

    def derivatives(self, t: float) -> List[np.ndarray]:
        """Position and its first four derivatives at ``t``."""
        w, s = self.omega, self.omega * float(t)
        out = []
        for n in range(5):
            # d^n/dt^n sin(k w t) = (k w)^n sin(k w t + n π/2)
            x = self.a * w**n * math.sin(s + n * math.pi / 2)
            y = 0.5 * self.b * (2 * w) ** n * math.sin(2 * s + n * math.pi / 2)
            out.append(np.array([x, y, 0.0]))
        out[0] = out[0] + self.center
        return out

    def update(self, t: float) -> Dict[str, Any]:
        x, v, acc, jerk, snap = self.derivatives(t)
        speed2 = v[0] ** 2 + v[1] ** 2
        cross = v[0] * acc[1] - v[1] * acc[0]
        yaw_dot = cross / speed2
        cross_dot = v[0] * jerk[1] - v[1] * jerk[0]
        speed2_dot = 2.0 * (v[0] * acc[0] + v[1] * acc[1])
        yaw_ddot = (cross_dot * speed2 - cross * speed2_dot) / speed2**2
        yaw = math.atan2(v[1], v[0])
        return {"x": x, "x_dot": v, "x_ddot": acc, "x_dddot": jerk, "x_ddddot": snap,
                "yaw": yaw, "yaw_dot": yaw_dot, "yaw_ddot": yaw_ddot}


def circle_frequency(vehicle: str, trajectory: str) -> float:
    """The circle's frequency [Hz]: 0.2 Hz for ``circle`` and ``forward``; for ``circle-fast`` and ``circle@K``
    the one giving (K ×) the vehicle's fast centripetal acceleration on its radius."""
    v = VEHICLES[vehicle]
    if trajectory in ("circle", "forward"):
        return CIRCLE_FREQUENCY
    k = 1.0 if trajectory == "circle-fast" else float(trajectory.split("@", 1)[1])
    return math.sqrt(k * v.fast_acceleration / v.circle_radius) / (2.0 * math.pi)


def figure8_of(vehicle: str) -> FigureEight:
    """The vehicle's figure-eight: ``A`` its circle radius, ``B = A / 2``, ``ω`` giving a peak acceleration of
    :data:`FIGURE8_ACCEL_FRACTION` × its fast one (|a| ≤ √2 A ω² with these proportions)."""
    v = VEHICLES[vehicle]
    a = v.circle_radius
    omega = math.sqrt(FIGURE8_ACCEL_FRACTION * v.fast_acceleration / (math.sqrt(2.0) * a))
    return FigureEight(CIRCLE_CENTER, a, a / 2.0, omega)


def minsnap_speed(vehicle: str) -> float:
    """The min-snap path's average speed [m/s]: :data:`MINSNAP_SPEED_FRACTION` × √(a_fast · r)."""
    v = VEHICLES[vehicle]
    return MINSNAP_SPEED_FRACTION * math.sqrt(v.fast_acceleration * v.circle_radius)


def minsnap(points: Any, v_avg: float, v_max: float) -> Any:
    """RotorPy's ``MinSnap`` through ``points`` [m] at the average speed ``v_avg`` [m/s] (at most ``v_max``),
    zero yaw, starting and ending at rest (it hovers at the last point after). The one min-snap builder of the
    benches (``benches/agility.py`` flies its own waypoints through it)."""
    return MinSnap(np.asarray(points, dtype=float), v_avg=v_avg, v_max=v_max, verbose=False)


def minsnap_path(vehicle: str) -> Any:
    """:func:`minsnap` through :data:`MINSNAP_WAYPOINTS` (× the vehicle's circle radius) at :func:`minsnap_speed`."""
    v = VEHICLES[vehicle]
    points = np.array(CIRCLE_CENTER) + v.circle_radius * np.array(MINSNAP_WAYPOINTS)
    speed = minsnap_speed(vehicle)
    return minsnap(points, speed, 3.0 * speed)


def is_trajectory(name: str) -> bool:
    if name in TRAJECTORIES:
        return True
    if name.startswith("circle@"):
        try:
            return 0 < float(name.split("@", 1)[1]) <= 4
        except ValueError:
            return False
    return False


def circle(radius: float, frequency: float, yaw_traj: Optional[str] = None) -> Any:
    """RotorPy's ``ThreeDCircularTraj``: a horizontal circle of ``radius`` [m] about :data:`CIRCLE_CENTER` at
    ``frequency`` [Hz], fixed yaw unless ``yaw_traj`` (``"forward"``: stateful, one object per flight). The one
    circle builder of the benches (``benches/agility.py`` flies its circles through it)."""
    return ThreeDCircularTraj(
        center=np.array(CIRCLE_CENTER),
        radius=np.array([radius, radius, 0.0]),
        freq=np.array([frequency, frequency, 0.0]),
        yaw_traj=yaw_traj,
    )


def make_trajectory(vehicle: str, trajectory: str) -> Any:
    """A fresh RotorPy trajectory (``forward``'s yaw is stateful: one object per flight)."""
    v = VEHICLES[vehicle]
    if trajectory in ("circle", "forward", "circle-fast") or (is_trajectory(trajectory) and "@" in trajectory):
        f = circle_frequency(vehicle, trajectory)
        return circle(v.circle_radius, f, "forward" if trajectory == "forward" else None)
    if trajectory == "step":
        target = np.array(STEP_START) + v.step_distance * np.array(STEP_DIRECTION)
        return HoverTraj(x0=target)
    if trajectory == "figure8":
        return figure8_of(vehicle)
    if trajectory == "minsnap":
        return minsnap_path(vehicle)
    raise ValueError(f"trajectory: {trajectory!r} is not one of {', '.join(TRAJECTORIES)} or circle@K")


def describe_trajectory(vehicle: str, trajectory: str) -> str:
    """A few words on what the trajectory asks of the vehicle (for the pages)."""
    v = VEHICLES[vehicle]
    if trajectory == "step":
        return f"raw step {v.step_distance:g} m"
    if trajectory == "figure8":
        e = figure8_of(vehicle)
        return (f"figure-eight {2 * e.a:g} × {e.b:g} m, period {2 * math.pi / e.omega:.2g} s, heading rate up to "
                f"{e.a * e.omega / e.b:.2g} rad/s")
    if trajectory == "minsnap":
        return f"min-snap, 6 waypoints, v_avg {minsnap_speed(vehicle):.2g} m/s"
    f = circle_frequency(vehicle, trajectory)
    accel = (2 * math.pi * f) ** 2 * v.circle_radius
    return f"r {v.circle_radius:g} m, {f:.2g} Hz, {accel / GRAVITY:.2g} g"


def make_initial_state(vehicle: str, trajectory: str) -> Dict[str, np.ndarray]:
    """On the trajectory at t = 0; for the step, hovering at its start, so the step is raw."""
    quad_params = VEHICLES[vehicle].quad_params
    start = HoverTraj(x0=np.array(STEP_START)) if trajectory == "step" else make_trajectory(vehicle, trajectory)
    return initial_state_on(start, quad_params)


# --- winds -----------------------------------------------------------------------------------------------------


class GustyWind:
    """A deterministic gusty wind for RotorPy, uniform in space (world frame, m/s):
    ``w(t) = w̄ + Σ_k a_k ∘ sin(2π f_k t + φ_k)``.

    RotorPy's wind interface is ``update(t, position) -> (3,) array``: ``simulate`` calls it once per step, at the
    step's end time and the vehicle's position at its start, and the vehicle holds it over the step; it enters
    the dynamics only through the airspeed ``v − w`` of the aerodynamic terms (rotor drag, induced inflow,
    translational lift, parasitic drag).
    """

    def __init__(self, mean: Sequence[float], gusts: Iterable[Tuple[float, Sequence[float], Sequence[float]]]):
        self.mean = np.array(mean, dtype=float)
        gusts = list(gusts)
        self.frequencies = np.array([f for f, _, _ in gusts], dtype=float)
        self.amplitudes = np.array([a for _, a, _ in gusts], dtype=float).reshape(-1, 3)
        self.phases = np.array([p for _, _, p in gusts], dtype=float).reshape(-1, 3)
        if self.mean.shape != (3,) or not np.all(np.isfinite(self.mean)):
            raise ValueError(f"mean: three finite components [m/s], got {mean!r}")
        if not (np.all(np.isfinite(self.frequencies)) and np.all(self.frequencies > 0)):
            raise ValueError(f"gusts: frequencies must be positive and finite [Hz], got {self.frequencies}")
        if not (np.all(np.isfinite(self.amplitudes)) and np.all(np.isfinite(self.phases))):
            raise ValueError("gusts: amplitudes and phases must be finite")

    def update(self, t: float, position: Any = None) -> np.ndarray:
        """The wind at time ``t`` [s] (``position`` is unused: the field is uniform)."""
        angles = 2.0 * math.pi * self.frequencies[:, None] * float(t) + self.phases
        return self.mean + np.sum(self.amplitudes * np.sin(angles), axis=0)


class TurbulentWind:
    """Seeded turbulence for RotorPy, uniform in space (world frame, m/s): a mean plus a first-order Gauss–Markov
    process per axis, ``g_{k+1} = a g_k + σ √(1 − a²) n_k``, ``a = exp(−Δ/τ)``, ``n_k`` standard normal from
    ``numpy.random.default_rng(seed)``, started in its stationary distribution and drawn on a fixed grid ``Δ``
    up to ``horizon``, linearly interpolated between (so the same field blows at every simulation rate, and
    ``update`` may be called in any order). Its spectrum is Dryden's longitudinal one (first order, corner
    1/(2πτ) Hz)."""

    def __init__(self, mean: Sequence[float], sigma: Sequence[float], correlation_time: float, seed: int,
                 grid: float = TURBULENCE_GRID, horizon: float = 120.0) -> None:
        self.mean = np.array(mean, dtype=float)
        self.sigma = np.array(sigma, dtype=float)
        if self.mean.shape != (3,) or not np.all(np.isfinite(self.mean)):
            raise ValueError(f"mean: three finite components [m/s], got {mean!r}")
        if self.sigma.shape != (3,) or not (np.all(np.isfinite(self.sigma)) and np.all(self.sigma >= 0)):
            raise ValueError(f"sigma: three finite components ≥ 0 [m/s], got {sigma!r}")
        if not (math.isfinite(correlation_time) and correlation_time > 0):
            raise ValueError(f"correlation_time: must be positive and finite [s], got {correlation_time}")
        if not (math.isfinite(grid) and grid > 0 and math.isfinite(horizon) and horizon > grid):
            raise ValueError(f"grid, horizon: positive, horizon > grid [s], got {grid}, {horizon}")
        self.correlation_time, self.seed, self.grid = float(correlation_time), int(seed), float(grid)
        n = int(math.ceil(horizon / grid)) + 1
        rng = np.random.default_rng(self.seed)
        a = math.exp(-grid / correlation_time)
        draws = rng.standard_normal((n, 3))
        g = np.empty((n, 3))
        g[0] = self.sigma * draws[0]
        for k in range(1, n):
            g[k] = a * g[k - 1] + self.sigma * math.sqrt(1.0 - a * a) * draws[k]
        self.samples = g

    def update(self, t: float, position: Any = None) -> np.ndarray:
        """The wind at time ``t`` [s] (held at the horizon's value beyond it; ``position`` is unused)."""
        u = min(max(float(t), 0.0) / self.grid, len(self.samples) - 1.0)
        k = min(int(u), len(self.samples) - 2)
        frac = u - k
        return self.mean + (1.0 - frac) * self.samples[k] + frac * self.samples[k + 1]


def make_wind(wind: str) -> Any:
    """A RotorPy wind profile (``update(t, position)``) by name."""
    if wind == "none":
        return NoWind()
    if wind == "constant":
        return ConstantWind(*CONSTANT_WIND)
    if wind == "gusty":
        return GustyWind(GUSTY_MEAN, GUSTS)
    if wind == "turbulent":
        return TurbulentWind(TURBULENCE_MEAN, TURBULENCE_SIGMA, TURBULENCE_TIME, TURBULENCE_SEED)
    raise ValueError(f"wind: {wind!r} is not one of {', '.join(WINDS)}")


# --- the environment and the grids -----------------------------------------------------------------------------


def build_environment(
    vehicle: str, trajectory: str, wind: str, rate: int, controller: Any, *, abstraction: str = "cmd_ctbm"
) -> Any:
    """RotorPy's ``Environment`` for one flight; ``controller`` is a name (perfect state) or a controller."""
    quad_params = VEHICLES[vehicle].quad_params
    if isinstance(controller, str):
        controller = make_controller(controller, quad_params)
    multirotor = Multirotor(
        quad_params, initial_state=make_initial_state(vehicle, trajectory), control_abstraction=abstraction
    )
    return Environment(
        vehicle=multirotor,
        controller=controller,
        trajectory=make_trajectory(vehicle, trajectory),
        wind_profile=make_wind(wind),
        sim_rate=rate,
    )


#: A flight of the study: (vehicle, trajectory, wind, sensing, rate, controller, duration, design).
Task = Tuple[str, str, str, str, int, str, float, Optional[str]]


def grid_tasks(grid: Mapping[str, Sequence[Any]], duration: float = DURATION, design: Optional[str] = None
               ) -> List[Task]:
    """Every flight of one grid (a mapping of each dimension to its values), in a fixed order."""
    return [
        (v, t, w, s, int(r), canonical_controller(c), float(duration), design)
        for v in grid["vehicles"]
        for t in grid["trajectories"]
        for w in grid["winds"]
        for s in grid["sensing"]
        for r in grid["rates"]
        for c in grid["controllers"]
    ]


def union_tasks(grids: Iterable[Mapping[str, Sequence[Any]]], duration: float = DURATION) -> List[Task]:
    """The flights of several grids, each once, in order of first appearance."""
    return list(dict.fromkeys(t for g in grids for t in grid_tasks(g, duration)))


def figure_tasks(vehicles: Sequence[str], controllers: Sequence[str], duration: float = DURATION,
                 noise_scales: Sequence[float] = NOISE_SCALES, speed_fractions: Sequence[float] = SPEED_FRACTIONS
                 ) -> List[Task]:
    """The figures' flights (100 Hz, calm). Noise: the slow circle under the default estimator × each of
    :data:`NOISE_SCALES`, our laws designed for the unscaled estimator — at × 0 and × 1 that is the study's own
    ``perfect`` and ``ekf-mocap`` flight (the same task), beyond it ``sensing=ekf-mocap*K`` with
    ``design=ekf-mocap``. Speed: on a perfect state, the slow circle, the circles of :data:`SPEED_FRACTIONS` and
    ``circle-fast`` (× 1)."""
    tasks: List[Task] = []
    for v in vehicles:
        for c in controllers:
            c = canonical_controller(c)
            for k in noise_scales:
                if k == 0:
                    tasks.append((v, "circle", "none", "perfect", 100, c, duration, None))
                elif k == 1:
                    tasks.append((v, "circle", "none", NOISE_FIGURE_PRESET, 100, c, duration, None))
                else:
                    design = None if is_peer(c) else NOISE_FIGURE_PRESET
                    tasks.append((v, "circle", "none", f"{NOISE_FIGURE_PRESET}*{k:g}", 100, c, duration, design))
            for k in speed_fractions:
                t = "circle-fast" if k == 1 else f"circle@{k:g}"
                tasks.append((v, t, "none", "perfect", 100, c, duration, None))
            tasks.append((v, "circle", "none", "perfect", 100, c, duration, None))
    return list(dict.fromkeys(tasks))


def task_of(flight: Mapping[str, Any]) -> Task:
    """The task a study flight's record was flown from."""
    return (flight["vehicle"], flight["trajectory"], flight["wind"], flight.get("sensing", "perfect"),
            int(flight["rate"]), flight["controller"], float(flight["duration"]), flight.get("design"))


def figure_point(flight: Mapping[str, Any]) -> List[Tuple[str, float]]:
    """Where a flight's record sits on the figures: ``[("noise", k)]``, ``[("speed", v [m/s])]``, both (the
    slow circle on a perfect state), or none."""
    if flight["wind"] != "none" or int(flight["rate"]) != 100:
        return []
    out: List[Tuple[str, float]] = []
    sensing, design, trajectory = flight.get("sensing", "perfect"), flight.get("design"), flight["trajectory"]
    if trajectory == "circle":
        preset, k = parse_sensing(sensing)
        if sensing == "perfect" and design is None:
            k = 0.0
            out.append(("noise", k))
        elif preset == NOISE_FIGURE_PRESET and (design is None and "*" not in sensing
                                                or design == NOISE_FIGURE_PRESET or is_peer(flight["controller"])):
            out.append(("noise", k))
    if sensing == "perfect" and design is None and (trajectory in ("circle", "circle-fast") or "@" in trajectory):
        v = VEHICLES[flight["vehicle"]]
        out.append(("speed", 2 * math.pi * circle_frequency(flight["vehicle"], trajectory) * v.circle_radius))
    return out


def unavailable_cells(tasks: Sequence[Task]) -> List[Tuple[str, str, int]]:
    """The ``(controller, vehicle, rate)`` of the study's tasks whose peer factory has no controller for that
    vehicle and rate (``se3-tuned`` where the cached table has no entry: its ``ValueError``); sorted, distinct."""
    out = set()
    for task in tasks:
        vehicle, rate, name = task[0], int(task[4]), task[5]
        if not is_peer(name) or (name, vehicle, rate) in out:
            continue
        factory = peer_factory(name)
        try:
            factory(VEHICLES[vehicle].quad_params, float(rate))
        except ValueError:
            out.add((name, vehicle, rate))
    return sorted(out)


def available(controllers: Sequence[str]) -> Tuple[List[str], List[str]]:
    """``(flown, skipped)``: the controllers this installation can build, and those it cannot (``se3-tuned``
    where :func:`peer_factory` finds none)."""
    names = controller_names()
    flown = [canonical_controller(c) for c in controllers if c in names]
    skipped = [c for c in controllers if c not in names]
    return flown, skipped
