"""Scenarios: what to fly, against what, from where — the paper's three simulations and your own TOML files.

A scenario is plain data (:class:`Scenario`); the Rust core evaluates it. The paper's simulations ship as
``paper1.toml``, ``paper2.toml`` and ``paper3.toml`` in this package (SPEC §3): ``paper(n)`` loads them, and
``load(path)`` loads a file of yours in the same schema.

TOML schema
-----------
Every number may also be written as a string holding an arithmetic expression in ``pi`` (``"4*pi"``,
``"pi/2 + 1"``, ``"5 - pi"``): ``+ - * / **``, parentheses, numbers and ``pi`` only. Units are SI. Unknown keys
are errors (a typo never silently zeroes a value); a malformed file raises ``ValueError`` naming the file and
the key.

.. code-block:: toml

    name = "my-case"               # optional, defaults to the file name without .toml
    description = "..."            # optional
    duration = 30.0                # [s], required, > 0
    mass_error = 0.1               # Δm/m0 of the true plant, default 0
    inertia_error = 0.1            # ΔJ/J0: one number for the three axes or [ex, ey, ez], default 0
    setpoint = false               # true: the reference is a set-point sequence, smoothed by a tanh tracking
                                   # differentiator before the controller sees it; metrics use the raw one
    steady_state_window = 10.0     # [s] final window of the steady-state metrics, default duration / 4

    [initial]                      # each default [0, 0, 0]
    position = [0.5, 0.5, 0.5]     # (x, y, z) [m], world frame, z up
    velocity = [0.0, 0.0, 0.0]     # [m/s]
    attitude = [0.0, 0.0, 0.5]     # (φ, θ, ψ) [rad], ZYX Euler angles
    attitude_rate = [0.0, 0.0, 0.0]  # (φ̇, θ̇, ψ̇) [rad/s]

    [reference]                    # x, y, z [m] and yaw [rad]; a missing one is 0
    z = 1.0                        # a number: constant
    x = { sin = { amplitude = 0.3, frequency = "pi/6" } }   # one segment
    y = [                          # segments, in increasing `start` (at most MAX_SEGMENTS = 16)
        { start = 0.0, value = 0.0 },
        { start = 5.0, poly = [-1.0, 0.2] },                # 0.2 t - 1 from t = 5 s on
        { start = 10.0, exp = { amplitude = 1.0, rate = -0.2, shift = 2.0 } },
    ]

    [disturbance]
    kind = "force"                 # "force": linear in N, angular in N m (divided by the true m, J);
                                   # "acceleration": linear in m/s², angular in rad/s²
    linear = { x = 0.1, y = 0.1, z = 0.1 }           # x, y, z: signals as above, missing ones 0
    angular = { roll = 0.0, pitch = 0.0, yaw = { cos = { amplitude = 0.5, frequency = 0.7 } } }

    [uncertainty]                  # inside the plant's dynamics (both plants); every key optional, default none
    quadratic_drag = 0.02          # c [N/(m/s)²]: world-frame force −c_i |v_i| v_i; one number or [cx, cy, cz]
    parasitic_drag = [0.01, 0.01, 0.03]  # c_D [N/(m/s)²]: body-frame force −‖v_b‖ c_D ∘ v_b (RotorPy's), rotated
    ground_effect = { gain = 0.2, height = 0.1 }  # thrust × (1 + gain exp(−max(z, 0)/height)); height [m],
                                                  # default 0.1; gain 0 = off
    rotor_loss = { time = 5.0, rotor = 0, fraction = 0.3 }  # from time [s] on, rotor 0..3 gives (1 − fraction)
                                                  # of its thrust and yaw torque; fraction in [0, 1], 0 = off
    payload = { time = 8.0, mass_fraction = 0.2 } # from time [s] on the true mass is m (1 + mass_fraction),
                                                  # inertia unchanged; > −1 (negative: dropped), 0 = off

A segment holds from its ``start`` [s] (default 0) until the next segment's start; the first one also before
its start, the last one forever. It is the sum of the parts it names, in absolute time ``t``:

- ``value = c`` (a constant) or ``poly = [c0, c1, c2]`` (``c0 + c1 t + c2 t²``; shorter lists allowed);
- ``sin = { amplitude = A, frequency = ω, phase = φ }`` → ``A sin(ω t + φ)`` (``phase`` default 0), or
  ``cos = {...}`` → ``A cos(ω t + φ)`` (one of the two per segment);
- ``exp = { amplitude = B, rate = k, shift = c }`` → ``B exp(k t + c)`` (``amplitude`` default 1, ``shift`` 0).

The ``[uncertainty]`` table (:class:`Uncertainty`) acts inside the plant's right-hand side, where disturbance
signals cannot: drag and ground effect depend on the state at every RK4 stage (``z`` is up, the ground at
``z = 0``); rotor loss and payload switch on at the first step whose time is ``≥`` their ``time`` and stay on.
On the "paper" plant, which receives ``(U, τ)``, rotor loss maps the command to the four rotors with the
vehicle's mixer, scales the lost rotor and maps back. The formulas and their recorded choices are the core's
``nnftsmc_core::uncertainty``.
"""

from __future__ import annotations

import ast
import math
import operator
import os
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _nnftsmc

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised only on Python < 3.11
    import tomli as tomllib

__all__ = [
    "Segment",
    "Signal",
    "Trajectory",
    "InitialState",
    "DisturbanceProfile",
    "GroundEffect",
    "RotorLoss",
    "Payload",
    "Uncertainty",
    "Scenario",
    "paper",
    "load",
    "loads",
    "builtin",
    "PAPER",
]

#: The paper's simulations.
PAPER = (1, 2, 3)

Vec3 = Tuple[float, float, float]


@dataclass(frozen=True)
class Segment:
    """``c0 + c1 t + c2 t² + A sin(ω t + φ) + B exp(k t + c)`` from ``start`` [s] on (absolute time ``t``)."""

    start: float = 0.0
    poly: Vec3 = (0.0, 0.0, 0.0)
    """``(c0, c1, c2)``."""
    sin: Vec3 = (0.0, 0.0, 0.0)
    """``(A, ω [rad/s], φ [rad])``; a cosine is ``φ = π/2``."""
    exp: Vec3 = (0.0, 0.0, 0.0)
    """``(B, k [1/s], c)``."""

    # The fields above are the typed view of the core's segment layout (_nnftsmc.SEGMENT_LAYOUT): to_dict and
    # from_dict take its keys from there.

    def to_dict(self) -> Dict[str, Any]:
        return {key: _plain(getattr(self, key)) for (key,), _, _ in _nnftsmc.SEGMENT_LAYOUT}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Segment":
        """From a segment's dict: ``start`` required, an absent triple 0."""
        read = {"number": float, "triple": _triple}
        layout = _nnftsmc.SEGMENT_LAYOUT
        return cls(**{key: read[shape](d[key]) for (key,), shape, optional in layout if key in d or not optional})

    @classmethod
    def constant(cls, value: float, start: float = 0.0) -> "Segment":
        return cls(start=start, poly=(float(value), 0.0, 0.0))


#: A piecewise signal: segments in increasing ``start``.
Signal = Tuple[Segment, ...]


def _triple(v: Iterable[float]) -> Vec3:
    x, y, z = (float(c) for c in v)
    return (x, y, z)


def _plain(value: Any) -> Any:
    """A value as the dict layout holds it: a segment as :meth:`Segment.to_dict`, a sequence (a tuple, or a list
    or array given in its place) as a new list."""
    if isinstance(value, Segment):
        return value.to_dict()
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(v) for v in value]
    return value


#: The scenario's layout as the core defines it (``nnftsmc_core::scenario::Scenario::layout``, exported as
#: ``SCENARIO_LAYOUT``): ``(path, shape, optional)`` for each value, in its order. :meth:`Scenario.to_dict`,
#: :meth:`Scenario.from_dict`, :class:`Uncertainty`'s and the TOML reader walk it; the dataclasses below are its
#: typed views, one field a key (tests/test_scenarios.py checks that they agree).
_LAYOUT: Tuple[Tuple[Tuple[str, ...], str, bool], ...] = _nnftsmc.SCENARIO_LAYOUT

#: The dataclass field that holds a table of the layout where the two names differ.
_FIELD = {"reference": "trajectory"}


def _keys(table: Tuple[str, ...]) -> Tuple[str, ...]:
    """The keys of the layout's table at ``table`` (``()`` for the top level), in its order."""
    keys: Dict[str, None] = {}
    for path, _, _ in _LAYOUT:
        if len(path) > len(table) and path[: len(table)] == table:
            keys[path[len(table)]] = None
    return tuple(keys)


def _below(table: Tuple[str, ...]) -> Iterable[Tuple[Tuple[str, ...], str]]:
    """``(path from table, shape)`` of each value of the layout below ``table``, in its order."""
    for path, shape, _ in _LAYOUT:
        if path[: len(table)] == table:
            yield path[len(table) :], shape


def _layout_dict(view: Any, table: Tuple[str, ...] = ()) -> Dict[str, Any]:
    """The dict layout of the table at ``table`` from its dataclass view: every value of the layout, in its
    order (a segment as :meth:`Segment.to_dict`, a sequence as a list)."""
    out: Dict[str, Any] = {}
    for path, _ in _below(table):
        target, value = out, view
        for key in path[:-1]:
            target = target.setdefault(key, {})
            value = getattr(value, _FIELD.get(key, key))
        target[path[-1]] = _plain(getattr(value, _FIELD.get(path[-1], path[-1])))
    return out


def _put(tree: Dict[str, Any], path: Tuple[str, ...], value: Any) -> None:
    """``value`` into a tree of dataclass field names at the layout's ``path``."""
    for key in path[:-1]:
        tree = tree.setdefault(_FIELD.get(key, key), {})
    tree[_FIELD.get(path[-1], path[-1])] = value


def _build(default: Any, tree: Mapping[str, Any]) -> Any:
    """``default`` (a dataclass) with the fields of ``tree`` replaced, a nested tree replacing a nested
    dataclass's fields."""
    parts = {k: _build(getattr(default, k), v) if isinstance(v, dict) else v for k, v in tree.items()}
    return replace(default, **parts)


def _from_normalised(default: Any, d: Mapping[str, Any], table: Tuple[str, ...] = ()) -> Any:
    """``default``, the view of the layout's table at ``table``, with every value of ``d`` (that table in the
    binding's normalised layout: every key present)."""
    tree: Dict[str, Any] = {}
    for path, shape in _below(table):
        value: Any = d
        for key in path:
            value = value[key]
        _put(tree, path, _NORMALISED[shape](value) if shape in _NORMALISED else value)
    return _build(default, tree)


def _signal_from_list(items: Sequence[Mapping[str, Any]]) -> Signal:
    return tuple(Segment.from_dict(s) for s in items)


def _constant(value: float) -> Signal:
    return (Segment.constant(value),)


#: How a value of each shape of the layout reads from the normalised dict layout (the others as they are).
_NORMALISED = {
    "vector": _triple,
    "broadcast": _triple,
    "signal": _signal_from_list,
    "signals": lambda v: tuple(_signal_from_list(s) for s in v),
}


@dataclass(frozen=True)
class Trajectory:
    """Reference signals: position ``x, y, z`` [m] and ``yaw`` ψ_d [rad]."""

    x: Signal = field(default_factory=lambda: _constant(0.0))
    y: Signal = field(default_factory=lambda: _constant(0.0))
    z: Signal = field(default_factory=lambda: _constant(0.0))
    yaw: Signal = field(default_factory=lambda: _constant(0.0))


@dataclass(frozen=True)
class InitialState:
    """The plant's state at ``t = 0``."""

    position: Vec3 = (0.0, 0.0, 0.0)
    """``(x, y, z)`` [m]."""
    velocity: Vec3 = (0.0, 0.0, 0.0)
    """[m/s]."""
    attitude: Vec3 = (0.0, 0.0, 0.0)
    """``(φ, θ, ψ)`` [rad]."""
    attitude_rate: Vec3 = (0.0, 0.0, 0.0)
    """``(φ̇, θ̇, ψ̇)`` [rad/s]."""


@dataclass(frozen=True)
class DisturbanceProfile:
    """External disturbance as signals: ``linear`` on ``(x, y, z)``, ``angular`` on ``(φ, θ, ψ)``."""

    kind: str = "force"
    """``"force"`` (N, N m) or ``"acceleration"`` (m/s², rad/s²)."""
    linear: Tuple[Signal, Signal, Signal] = field(default_factory=lambda: (_constant(0.0),) * 3)
    angular: Tuple[Signal, Signal, Signal] = field(default_factory=lambda: (_constant(0.0),) * 3)


@dataclass(frozen=True)
class GroundEffect:
    """Thrust × ``(1 + gain exp(−max(z, 0) / height))`` near the ground; ``gain = 0`` is off."""

    gain: float = 0.0
    height: float = 0.1
    """[m]."""


@dataclass(frozen=True)
class RotorLoss:
    """From ``time`` [s] on, rotor ``rotor`` (0..3) gives ``1 − fraction`` of its thrust and yaw torque."""

    time: float = 0.0
    rotor: int = 0
    fraction: float = 0.0
    """In ``[0, 1]``; 0 is off."""


@dataclass(frozen=True)
class Payload:
    """From ``time`` [s] on, the true mass is ``m (1 + mass_fraction)`` (inertia unchanged); 0 is off."""

    time: float = 0.0
    mass_fraction: float = 0.0


@dataclass(frozen=True)
class Uncertainty:
    """Uncertainty inside the plant's dynamics (the module docs' ``[uncertainty]`` table); the default is none."""

    quadratic_drag: Vec3 = (0.0, 0.0, 0.0)
    """``c`` [N/(m/s)²] per world axis: force ``−c_i |v_i| v_i``."""
    parasitic_drag: Vec3 = (0.0, 0.0, 0.0)
    """``c_D`` [N/(m/s)²] per body axis: body-frame force ``−‖v_b‖ c_D ∘ v_b``, rotated to the world."""
    ground_effect: GroundEffect = field(default_factory=GroundEffect)
    rotor_loss: RotorLoss = field(default_factory=RotorLoss)
    payload: Payload = field(default_factory=Payload)

    # The fields above are the typed view of the layout's `uncertainty` table (_LAYOUT): to_dict, from_dict and
    # the TOML reader take its keys and shapes from there.

    def to_dict(self) -> Dict[str, Any]:
        return _layout_dict(self, ("uncertainty",))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Uncertainty":
        """From the binding's normalised layout (every key present, see :meth:`to_dict`)."""
        return _from_normalised(cls(), d, ("uncertainty",))  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Scenario:
    """One simulation case. Plain data: :meth:`to_dict` is what the core reads (and validates)."""

    name: str
    duration: float
    """[s]."""
    trajectory: Trajectory = field(default_factory=Trajectory)
    initial: InitialState = field(default_factory=InitialState)
    disturbance: DisturbanceProfile = field(default_factory=DisturbanceProfile)
    mass_error: float = 0.0
    """``Δm / m0`` of the true plant."""
    inertia_error: Vec3 = (0.0, 0.0, 0.0)
    """``ΔJ / J0`` per axis."""
    setpoint: bool = False
    """The reference is a set-point sequence (smoothed before the controller; metrics use the raw one)."""
    steady_state_window: float = 0.0
    """[s] final window of the steady-state metrics."""
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    """Drag, ground effect, rotor loss, payload inside the plant's dynamics (default none)."""
    description: str = ""

    def to_dict(self) -> Dict[str, Any]:
        """The plain-data layout the binding takes (see ``nnftsmc._nnftsmc.check_scenario``): every value of the
        core's layout, in its order."""
        return _layout_dict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], name: str, description: str = "") -> "Scenario":
        """The inverse of :meth:`to_dict` (validated by the core first)."""
        d = _nnftsmc.check_scenario(dict(d))
        blank = cls(name=name, description=description, duration=d["duration"])
        return _from_normalised(blank, d)  # type: ignore[no-any-return]

    def validate(self) -> "Scenario":
        """Raises ``ValueError`` naming the first invalid value; returns ``self``."""
        _nnftsmc.check_scenario(self.to_dict())
        # The uncertainty must leave a positive mass and inertia; the core's rule, applied to any valid set.
        _nnftsmc.QuadrotorParams.preset("A").with_uncertainty(self.mass_error, self.inertia_error)
        return self

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)

    def reference(self, t: Union[float, Sequence[float], np.ndarray]) -> Dict[str, np.ndarray]:
        """The reference at times ``t`` as the core evaluates it: ``position``, ``velocity``, ``acceleration``
        (``(n, 3)``), ``yaw``, ``yaw_rate``, ``yaw_acceleration`` (``(n,)``). Raw set-points for set-point
        scenarios."""
        return _nnftsmc.reference(self.to_dict(), np.atleast_1d(np.asarray(t)))

    def disturbance_at(self, t: Union[float, Sequence[float], np.ndarray]) -> Dict[str, Any]:
        """The disturbance at times ``t``: ``kind``, ``linear`` and ``angular`` (``(n, 3)``)."""
        return _nnftsmc.disturbance(self.to_dict(), np.atleast_1d(np.asarray(t)))


# --- the paper's scenarios ---------------------------------------------------------------------------------

_HERE = Path(__file__).resolve().parent


def paper(n: int, *, first_altitude: Optional[float] = None) -> Scenario:
    """The paper's simulation ``n`` (1, 2 or 3) from the TOML file shipped in this package (SPEC §3).

    ``first_altitude`` (sim 2 only) replaces ``z_d`` on ``[0, 42)`` s: the seed prints 1 m, the source it cites
    0.5 m.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n not in PAPER:
        raise ValueError(f"n: the paper has simulations 1, 2 and 3, not {n!r}")
    s = load(_HERE / f"paper{n}.toml")
    if first_altitude is not None:
        if n != 2:
            raise ValueError("first_altitude: only simulation 2 has it")
        z = s.trajectory.z
        first = replace(z[0], poly=(float(first_altitude), 0.0, 0.0))
        s = s.replace(trajectory=replace(s.trajectory, z=(first,) + z[1:])).validate()
    return s


def builtin(n: int) -> Scenario:
    """The paper's simulation ``n`` as the Rust core defines it (``nnftsmc_core::scenario::paper``). The TOML
    files must agree with it; the tests check that."""
    return Scenario.from_dict(_nnftsmc.paper_scenario(n), name=f"paper{n}", description="built into the core")


# --- TOML loading ------------------------------------------------------------------------------------------


#: The axes a TOML file names the three signals of a ``signals`` value by (the dict layout lists them).
_AXES = {("disturbance", "linear"): ("x", "y", "z"), ("disturbance", "angular"): ("roll", "pitch", "yaw")}


class _FileError(ValueError):
    pass


class _Reader:
    """Reads one parsed TOML document, naming the file and the key in every error."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, message: str) -> _FileError:
        # a check of the core's names its parameter already: the key once
        message = message[len(key) + 2 :] if message.startswith(f"{key}: ") else message
        err = _FileError(f"{self.source}: {key}: {message}")
        err.parameter = key  # type: ignore[attr-defined]
        return err

    def table(self, value: Any, key: str, allowed: Iterable[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"expected a table, got {type(value).__name__}")
        allowed = tuple(allowed)
        for k in value:
            if k not in allowed:
                raise self.fail(f"{key}.{k}" if key else k, f"unknown key (known: {', '.join(allowed)})")
        return value

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool):
            raise self.fail(key, "expected a number, got a bool")
        if isinstance(value, (int, float)):
            x = float(value)
        elif isinstance(value, str):
            try:
                x = _evaluate(value)
            # RecursionError: Python's parser gives up on expressions nested deeper than its stack
            except (SyntaxError, ValueError, ZeroDivisionError, OverflowError, RecursionError) as e:
                raise self.fail(key, f"cannot evaluate {_excerpt(value)}: {e}") from None
        else:
            raise self.fail(key, f"expected a number, got {type(value).__name__}")
        if not math.isfinite(x):
            raise self.fail(key, f"must be finite, got {x}")
        return x

    def vector(self, value: Any, key: str, broadcast: bool = False) -> Vec3:
        if broadcast and not isinstance(value, (list, tuple)):
            x = self.number(value, key)
            return (x, x, x)
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.fail(key, f"expected 3 numbers, got {value!r}")
        x, y, z = (self.number(v, f"{key}[{i}]") for i, v in enumerate(value))
        return (x, y, z)

    def segment(self, value: Any, key: str) -> Segment:
        t = self.table(value, key, ("start", "value", "poly", "sin", "cos", "exp"))
        if "value" in t and "poly" in t:
            raise self.fail(key, "give either `value` or `poly`, not both")
        if "sin" in t and "cos" in t:
            raise self.fail(key, "give either `sin` or `cos`, not both (one sinusoid per segment)")
        poly = (0.0, 0.0, 0.0)
        if "value" in t:
            poly = (self.number(t["value"], f"{key}.value"), 0.0, 0.0)
        if "poly" in t:
            p = t["poly"]
            if not isinstance(p, list) or not 1 <= len(p) <= 3:
                raise self.fail(f"{key}.poly", f"expected 1 to 3 coefficients [c0, c1, c2], got {p!r}")
            coeffs = [self.number(c, f"{key}.poly[{i}]") for i, c in enumerate(p)]
            poly = _triple(coeffs + [0.0] * (3 - len(coeffs)))
        sin = (0.0, 0.0, 0.0)
        for which in ("sin", "cos"):
            if which in t:
                k = f"{key}.{which}"
                s = self.table(t[which], k, ("amplitude", "frequency", "phase"))
                for required in ("amplitude", "frequency"):
                    if required not in s:
                        raise self.fail(k, f"missing `{required}`")
                phase = self.number(s.get("phase", 0.0), f"{k}.phase")
                if which == "cos":
                    phase += math.pi / 2.0
                sin = (self.number(s["amplitude"], f"{k}.amplitude"), self.number(s["frequency"], f"{k}.frequency"), phase)
        exp = (0.0, 0.0, 0.0)
        if "exp" in t:
            k = f"{key}.exp"
            e = self.table(t["exp"], k, ("amplitude", "rate", "shift"))
            if "rate" not in e:
                raise self.fail(k, "missing `rate`")
            exp = (
                self.number(e.get("amplitude", 1.0), f"{k}.amplitude"),
                self.number(e["rate"], f"{k}.rate"),
                self.number(e.get("shift", 0.0), f"{k}.shift"),
            )
        return Segment(start=self.number(t.get("start", 0.0), f"{key}.start"), poly=poly, sin=sin, exp=exp)

    def signal(self, value: Any, key: str) -> Signal:
        if isinstance(value, list):
            if not value:
                raise self.fail(key, "expected at least one segment")
            segments = tuple(self.segment(v, f"{key}[{i}]") for i, v in enumerate(value))
        elif isinstance(value, Mapping):
            segments = (self.segment(value, key),)
        else:
            segments = (Segment.constant(self.number(value, key)),)
        if len(segments) > _nnftsmc.MAX_SEGMENTS:
            raise self.fail(key, f"{len(segments)} segments, at most {_nnftsmc.MAX_SEGMENTS}")
        starts = [s.start for s in segments]
        if any(b <= a for a, b in zip(starts, starts[1:])):
            raise self.fail(key, f"segment starts must increase, got {starts}")
        return segments

    def signals(self, value: Any, key: str, names: Tuple[str, str, str]) -> Tuple[Signal, Signal, Signal]:
        t = self.table(value, key, names)
        a, b, c = (self.signal(t.get(n, 0.0), f"{key}.{n}") for n in names)
        return (a, b, c)

    def rotor(self, value: Any, key: str) -> int:
        """A rotor index (the core checks the range)."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"expected a rotor index 0, 1, 2 or 3, got {value!r}")
        return value

    def flag(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, "expected true or false")
        return value

    def value(self, path: Tuple[str, ...], shape: str, raw: Any) -> Any:
        """``raw``, the value of the layout's ``path``, read as its ``shape`` in the TOML file's forms: a signal
        as a number, a segment or segments, three signals as a table of their axes, a vector of the
        ``broadcast`` shape also as one number."""
        key = ".".join(path)
        if shape == "vector":
            return self.vector(raw, key)
        if shape == "broadcast":
            return self.vector(raw, key, broadcast=True)
        if shape == "signals":
            return self.signals(raw, key, _AXES[path])
        if shape == "kind":
            if not isinstance(raw, str):
                raise self.fail(key, f"expected a string naming the kind, got {raw!r}")
            return raw  # the core knows the kinds' names: validating the scenario names a wrong one
        read = {"number": self.number, "flag": self.flag, "signal": self.signal, "rotor": self.rotor}
        return read[shape](raw, key)

    def scenario(self, doc: Mapping[str, Any], default_name: str) -> Scenario:
        """The scenario of a TOML document: the core's layout (:data:`_LAYOUT`) in the file's forms, every value
        optional but ``duration`` (an absent one keeps :class:`Scenario`'s default; ``steady_state_window``
        defaults to ``duration / 4``)."""
        top = self.table(doc, "", ("name", "description", *_keys(())))
        if "duration" not in top:
            raise self.fail("duration", "missing (the simulated time in s)")
        duration = self.number(top["duration"], "duration")
        if duration <= 0:
            raise self.fail("duration", f"must be positive, got {duration}")
        for k in ("name", "description"):
            if k in top and not isinstance(top[k], str):
                raise self.fail(k, "expected a string")
        given: Dict[str, Any] = {"steady_state_window": duration / 4.0}
        for path, shape, _ in _LAYOUT:
            holder = top
            for depth in range(1, len(path)):
                table = path[:depth]
                holder = self.table(holder.get(table[-1], {}), ".".join(table), _keys(table))
            if path[-1] in holder:
                _put(given, path, self.value(path, shape, holder[path[-1]]))
        blank = Scenario(name=top.get("name", default_name), description=top.get("description", ""), duration=duration)
        s = _build(blank, given)
        try:
            return s.validate()  # type: ignore[no-any-return]
        except ValueError as e:
            raise self.fail(getattr(e, "parameter", "scenario"), str(e)) from None


def loads(text: str, *, name: str = "scenario", source: str = "<string>") -> Scenario:
    """A scenario from TOML text (see the module docs for the schema)."""
    reader = _Reader(source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise reader.fail("toml", str(e)) from None
    return reader.scenario(doc, name)


def load(path: Union[str, "os.PathLike[str]"]) -> Scenario:
    """A scenario from a TOML file (see the module docs for the schema). Raises ``ValueError`` naming the file
    and the key when the file is malformed, ``FileNotFoundError`` when it does not exist."""
    p = Path(path)
    return loads(p.read_text(encoding="utf-8"), name=p.stem, source=str(p))


# --- numbers as expressions in pi --------------------------------------------------------------------------

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}


#: Most characters of an expression an error message quotes.
_QUOTED = 60


def _excerpt(text: str) -> str:
    """``text`` quoted for an error message, cut to :data:`_QUOTED` characters (a 10 000-character expression
    would bury the message)."""
    if len(text) <= _QUOTED:
        return repr(text)
    return f"{text[:_QUOTED]!r}... ({len(text)} characters)"


def _real(value: object) -> float:
    # a negative number to a fractional power is complex in Python: not a number of the schema
    if isinstance(value, complex):
        raise ValueError(f"the value is complex ({value:.6g})")
    return float(value)  # type: ignore[arg-type]


def _evaluate(text: str) -> float:
    """``text`` as arithmetic over numbers and ``pi``; nothing else is evaluated. Raises ``ValueError`` (or the
    ``SyntaxError``, ``ZeroDivisionError``, ``OverflowError``, ``RecursionError`` Python's arithmetic and parser
    give) for anything that is not a real number."""

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _real(_BINARY[type(node.op)](ev(node.left), ev(node.right)))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _real(_UNARY[type(node.op)](ev(node.operand)))
        raise ValueError("only numbers, pi, + - * / ** and parentheses are allowed")

    return ev(ast.parse(text.strip(), mode="eval"))
