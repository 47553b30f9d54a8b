"""Issue 11's page (``docs/FLIGHT.md``, ``docs/FLIGHT_PEERS.md``): the computed tables of :func:`verdicts.verdicts`
and the fixed text :data:`ABOUT`. Kept byte for byte: those pages regenerate from their JSON with it."""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

from nnftsmc.report.stamp import machine_lines

from .matrix import (
    BASELINE,
    COMPLETION_BOUND,
    CONSTANT_WIND,
    GUSTS,
    GUSTY_MEAN,
    STUDIED,
    TRAJECTORIES,
    TRANSIENT,
    VEHICLES,
    WINDS,
)
from .verdicts import summary_lines
from .verdicts import CONTROLLERS, RATIO_LIMIT, cell_of, describe_failure, flight_status, summary, verdicts
from .verdicts import length as _length


def _vector(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{c:g}" for c in v) + ")"


ABOUT = f"""\
**Criteria.** A flight *completes* when RotorPy's only exit is the time-out (`TIMEOUT`), every state is finite
and the position error ‖x − x_d‖ stays below {COMPLETION_BOUND} m after the first {TRANSIENT:g} s. A cell
(vehicle, trajectory, wind, rate) passes when every flight in it completes and NN-NFTSMC's RMS of ‖x − x_d‖ after
{TRANSIENT:g} s is at most SE3Control's divided by {1 / RATIO_LIMIT['circle']:g} on `circle` and `forward`, at most
{RATIO_LIMIT['step']:g} times SE3Control's on `step` (a raw set-point step, where both laws meet the same
jump). The first {TRANSIENT:g} s — the start on a trajectory already moving, the step itself — are left out of
every error figure.

**Flights.** Each flight starts on its trajectory (position, velocity and yaw of t = 0, level, rotors at the
hover speed; the step's vehicle hovers at its start point) and runs RotorPy's `Environment.run(t_final,
terminate=False)` with RotorPy's integrator (`solve_ivp` RK45 over each step), its aerodynamics on and the
controllers given the true state. The controllers run once per simulation step. NN-NFTSMC is
`RotorPyController(quad_params)` with its defaults (no gains, no rate given); SE3Control is RotorPy's, with
its default gains (kp_pos 6.5, 6.5, 15; kd_pos 4, 4, 9; the attitude gains of the vehicle's `quad_params`).
Both fly the `cmd_ctbm` abstraction: SE3Control returns every command key, and the vehicle allocates its
`cmd_thrust` and `cmd_moment` with the same matrix SE3Control uses for its own `cmd_motor_speeds`, so it flies
as in RotorPy's default `cmd_motor_speeds` abstraction. Flights are deterministic: neither vehicle has motor
noise, and the noisy IMU and motion-capture readings do not reach the controllers.

**RotorPy's exits (3.0, `rotorpy/simulate.py`).** With `terminate=False` a flight ends at the time-out
(`TIMEOUT`: the clock adds 1/rate per step and stops at the first t ≥ t_final, often one step past it) or at a
safety exit: `OVER_SPEED` (a velocity component above 20 m/s, although its message says 100 m/s), `OVER_SPIN`
(a body-rate component above 100 rad/s) or `COLLISION` (only with obstacles: the default world has none, and
its ±3 m bounds are not enforced). `FLY_AWAY`, `INF_VALUE` and `NAN_VALUE` are defined but never returned: a
vehicle that drifts off below 20 m/s ends in `TIMEOUT`, which is why completion also bounds the error. A
non-finite state or command is not an exit either: SciPy's integrator or rotation refuses it and the step
raises; the study records such a flight as `ERROR` at the time of its last control update. (`simulate`'s own
default, `terminate=None` — `Environment.run` defaults to `False` — would also end a flight as `COMPLETE` once
it hovers at the trajectory's final point: a step flight within seconds.)

**Trajectories and wind (RotorPy 3.0).** `HoverTraj(x0=...)` returns `x0` as the position set-point with zero
derivatives and zero yaw. `yaw_traj="forward"` (RotorPy's `ForwardYaw`) sets yaw = atan2(ẏ, ẋ) in (−π, π],
its rate by a backward difference with wrap-around, its acceleration 0; it is stateful, so every flight builds
its own trajectory. A wind profile is any object with `update(t, position)` returning the world-frame wind
[m/s]; RotorPy calls it once per step (the step's end time, the position at its start) and the vehicle holds
it over the step; it acts only through the airspeed of the aerodynamic terms (rotor drag, induced inflow,
translational lift, parasitic drag). The `constant` wind: {_vector(CONSTANT_WIND)} m/s; the `gusty` wind:
{_vector(GUSTY_MEAN)} m/s plus sinusoids at
{", ".join(f"{f:g}" for f, _, _ in GUSTS)} Hz (amplitudes on x, y, z:
{"; ".join(", ".join(f"{a:g}" for a in amp) for _, amp, _ in GUSTS)} m/s).

**Table entries.** RMS of ‖x − x_d‖ after {TRANSIENT:g} s in mm; *ratio* NN-NFTSMC / SE3Control, given when
both flights ran to the time-out (even if one left the completion bound); a flight that does not complete shows
its exit and time, or its largest error after {TRANSIENT:g} s when it timed out but left the
{COMPLETION_BOUND} m bound. Wall and CPU times of every flight are in the JSON results (`--json`).

**Since issue 18.** The tables above fly a perfect state, our laws designed for it (`RotorPyController(quad_params,
sensing="perfect")`, since the adapter's default now designs for an EKF), with the flight gains of the date they were generated
(before the design for the expected sensing, the tilt in the measured heading and the X frame's spins). The
study of issue 18 — INDI, PX4's cascade and SE3Control default and tuned, every sensing preset, winds and
turbulence, agile trajectories, RMS against noise level and against speed — is
[`docs/FLIGHT_STUDY.md`](FLIGHT_STUDY.md); flight up to the vehicle's authority is
[`docs/FLIGHT_AGILITY.md`](FLIGHT_AGILITY.md). (This section replaced two hand-measured tables of the earlier
design, superseded by those pages.)
"""


def _rms_entry(f: Optional[Mapping[str, Any]]) -> str:
    if f is None:
        return "–"
    if not f["completes"]:
        return flight_status(f)
    return f"{f['rms_after'] * 1e3:.3g}"


def _verdict_entry(cell: Mapping[str, Any]) -> str:
    return "pass" if cell["passes"] else "**fail**"


def vehicle_table(vehicle: str, flights: Sequence[Mapping[str, Any]], cells: Sequence[Mapping[str, Any]]) -> str:
    by_key = {(*cell_of(f), f["controller"]): f for f in flights}
    by_cell = {cell_of(c): c for c in cells}
    rates = sorted({c["rate"] for c in cells if c["vehicle"] == vehicle})
    rows = []
    head = ["trajectory", "wind"]
    for r in rates:
        head += [f"{r} Hz {STUDIED}", f"{BASELINE}", "ratio", "verdict"]
    rows.append("| " + " | ".join(head) + " |")
    rows.append("|" + "---|" * len(head))
    pairs = sorted(
        {(c["trajectory"], c["wind"]) for c in cells if c["vehicle"] == vehicle},
        key=lambda p: (TRAJECTORIES.index(p[0]), WINDS.index(p[1])),
    )
    for trajectory, wind in pairs:
        entries = [f"`{trajectory}`", f"`{wind}`"]
        for r in rates:
            cell = by_cell.get((vehicle, trajectory, wind, r))
            if cell is None:
                entries += ["–"] * 4
                continue
            entries += [
                _rms_entry(by_key.get((vehicle, trajectory, wind, r, STUDIED))),
                _rms_entry(by_key.get((vehicle, trajectory, wind, r, BASELINE))),
                "–" if cell["ratio"] is None else f"{cell['ratio']:.3g}",
                _verdict_entry(cell),
            ]
        rows.append("| " + " | ".join(entries) + " |")
    return "\n".join(rows)


def others_table(vehicle: str, flights: Sequence[Mapping[str, Any]]) -> Optional[str]:
    """RMS [mm] of the controllers beyond the two of the verdicts, when some were flown."""
    others = [f for f in flights if f["vehicle"] == vehicle and f["controller"] not in CONTROLLERS]
    if not others:
        return None
    rates = sorted({f["rate"] for f in others})
    rows = ["| controller | trajectory | wind | " + " | ".join(f"{r} Hz" for r in rates) + " |"]
    rows.append("|" + "---|" * (3 + len(rates)))
    by_key = {(f["controller"], f["trajectory"], f["wind"], f["rate"]): f for f in others}
    keys = sorted({(f["controller"], f["trajectory"], f["wind"]) for f in others},
                  key=lambda k: (k[0], TRAJECTORIES.index(k[1]), WINDS.index(k[2])))
    for c, t, w in keys:
        entries = [_rms_entry(by_key.get((c, t, w, r))) for r in rates]
        rows.append(f"| {c} | `{t}` | `{w}` | " + " | ".join(entries) + " |")
    return "\n".join(rows)


def failed_table(flights: Sequence[Mapping[str, Any]]) -> Optional[str]:
    failed = [f for f in flights if not f["completes"]]
    if not failed:
        return None
    rows = [
        "| vehicle | trajectory | wind | rate | controller | exit | end [s] | max error after 2 s | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for f in failed:
        note = f["error"] or ("; ".join(f["warnings"]) if f["warnings"] else "")
        rows.append(
            f"| {f['vehicle']} | `{f['trajectory']}` | `{f['wind']}` | {f['rate']} | {f['controller']} | {f['exit']} "
            f"| {f['end_time']:.2f} | {_length(f['max_after'])} | {note.replace('|', '/')} |"
        )
    return "\n".join(rows)


def render_report(meta: Mapping[str, Any], flights: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown page: computed header, summary and tables, then :data:`ABOUT` (fixed text)."""
    cells = verdicts(flights)
    m = meta["machine"]
    flown = meta["flown"]
    out = [
        "# RotorPy flight study (issue 11)",
        "",
        f"<!-- Written by `{meta['command']}`; regenerate with `python benches/flight.py --from-json FILE`. -->",
        "",
        "## What was flown (computed)",
        "",
        f"- **Flights**: {len(flights)} — vehicles {', '.join(flown['vehicles'])}; trajectories "
        f"{', '.join(flown['trajectories'])}; winds {', '.join(flown['winds'])}; rates "
        f"{', '.join(str(r) for r in flown['rates'])} Hz; controllers {', '.join(flown['controllers'])}; "
        f"{flown['duration']:g} s each.",
        f"- **Run**: {meta['date']}; {meta['wall_time']:.0f} s wall on {meta['jobs']} process(es), "
        f"{sum(f['cpu_time'] for f in flights):.0f} s of flight CPU time.",
        *machine_lines(m),
        "",
        "## Summary (computed)",
        "",
        *summary_lines(summary(cells)),
    ]
    failing = [c for c in cells if not c["passes"]]
    out += ["", f"Failing cells: {len(failing)} of {len(cells)}." if failing else "Every cell passes."]
    if failing:
        out += [""] + [f"- {describe_failure(c, flights)}" for c in failing]
    for vehicle in flown["vehicles"]:
        out += ["", f"## {VEHICLES[vehicle].label} (computed)"]
        if any(c["vehicle"] == vehicle for c in cells):
            out += ["", f"RMS of ‖x − x_d‖ after {TRANSIENT:g} s [mm]; ratio limit {RATIO_LIMIT['circle']:g} on "
                    f"`circle` and `forward`, {RATIO_LIMIT['step']:g} on `step`.", "",
                    vehicle_table(vehicle, flights, cells)]
        others = others_table(vehicle, flights)
        if others:
            label = VEHICLES[vehicle].label
            out += ["", f"Other controllers on the {label} (RMS after {TRANSIENT:g} s [mm]):", "", others]
    failed = failed_table(flights)
    if failed:
        out += ["", "## Flights that do not complete (computed)", "", failed]
    out += ["", "## About this study (fixed text)", "", ABOUT]
    return "\n".join(out)


