"""Agile flight to the vehicle's authority (issue 18, item 3): fast circles, min-snap waypoint paths and a
forward-yaw figure-eight whose heading turns faster than the yaw torque allows, on RotorPy, for every
controller of the study (ours ``nn-nftsmc``, ``indi`` and ``px4`` through :class:`RotorPyController` with their
flight rules, RotorPy's own ``SE3Control`` with its default gains as ``se3``).

    python benches/agility.py                              # every case, table on stdout
    python benches/agility.py --cases circle-hummingbird --controllers nn-nftsmc,se3
    python benches/agility.py --png docs/figures/agility.png --json docs/figures/agility.json --out docs/FLIGHT_AGILITY.md
    python benches/agility.py --gains '{"measured_heading": 0}'   # our law with a gain changed (an ablation)

Every flight: RotorPy 3.0 ``Multirotor`` (aerodynamics on, ``cmd_ctbm``), 100 Hz (``--rate``), calm air, a
perfect state, started on the trajectory (:func:`initial_state_on`), 10 s (``--duration``); the RMS and the
largest position error are over t ≥ 2 s. A flight *completes* when RotorPy's run times out (no crash, every
state finite) and the error stays below 0.5 m after 2 s.

The cases (their builders are importable: :func:`circle`, :func:`minsnap_path`, :func:`figure_eight`; the circle,
the min-snap path, the controllers and the flight's assessment are the flight study's, :mod:`flight_study.matrix`
and :func:`flight_study.fly.assess_flight`, with this sweep's sizes):

- ``circle-hummingbird``: ``ThreeDCircularTraj``, radius 1 m at 1 m altitude, fixed yaw, centripetal
  acceleration 0.2–1.55 g (:data:`HUMMINGBIRD_G`; the frequency is ``√(a/r)/2π``);
- ``circle-crazyflie``: the same with radius 0.5 m, 0.1–0.6 g (:data:`CRAZYFLIE_G`);
- ``minsnap``: RotorPy's ``MinSnap`` through the six waypoints :data:`WAYPOINTS` (a 3-D loop with height
  changes) at ``v_avg`` 0.8–3 m/s (:data:`MINSNAP_SPEEDS`) on the Hummingbird, zero yaw;
- ``figure-eight``: RotorPy's ``TwoDLissajous`` (x = A sin ωt, y = B sin 2ωt, A = 2 m, B = 1 m) with
  ``yaw_traj="forward"`` on RotorPy's PX4 SIH quad (``px4_sihsim_quadx_params``: 1 kg, T/W 2, τ_m 50 ms) at the
  periods :data:`FIGURE_EIGHT_PERIODS`; each row gives the largest yaw acceleration the heading asks for
  against what the yaw torque gives at hover (``α_ψ = 4 k_m Δ / Izz``, ``Δ = min(ω_h², ω_max² − ω_h²)``).
  "Yaw last": where the heading asks for more, it may lag, the position must hold.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

try:
    from rotorpy.environments import Environment
    from rotorpy.trajectories.lissajous_traj import TwoDLissajous
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import NoWind
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("benches/agility.py needs RotorPy: pip install 'nnftsmc[rotorpy]'") from e

sys.path.insert(0, str(Path(__file__).resolve().parent))
from flight_study import matrix  # noqa: E402
from flight_study.fly import assess_flight  # noqa: E402
from flight_study.matrix import CIRCLE_CENTER, COMPLETION_BOUND, DURATION, TRANSIENT  # noqa: E402,F401
from nnftsmc.integrations.rotorpy import initial_state_on  # noqa: E402
from nnftsmc.report.stamp import load_average, machine, machine_lines, utc_now  # noqa: E402

REPO = Path(__file__).resolve().parent.parent  # the checkout whose commit the page names
G = matrix.GRAVITY  # RotorPy's gravity [m/s²]
RATE = 100  # Hz

VEHICLES: Dict[str, Mapping[str, Any]] = {
    name: matrix.VEHICLES[name].quad_params for name in ("hummingbird", "crazyflie", "px4-sih")
}
CONTROLLERS = ("nn-nftsmc", "se3", "indi", "px4")

HUMMINGBIRD_G = (0.2, 0.64, 1.0, 1.3, 1.55)
CRAZYFLIE_G = (0.1, 0.32, 0.5, 0.6)
#: A 3-D loop through six waypoints [m] (start and end at rest).
WAYPOINTS = (
    (0.0, 0.0, 1.0),
    (2.0, 0.0, 1.5),
    (3.0, 2.0, 1.0),
    (1.0, 3.0, 2.0),
    (-1.0, 2.0, 1.0),
    (0.0, 0.0, 1.0),
)
MINSNAP_SPEEDS = (0.8, 1.5, 2.2, 3.0)  # m/s
FIGURE_EIGHT_SIZE = (2.0, 1.0)  # m: A along x, B along y
FIGURE_EIGHT_PERIODS = (8.0, 5.0)  # s


def circle(radius: float, g_load: float) -> Any:
    """A fixed-yaw circle of ``radius`` [m] at 1 m altitude whose centripetal acceleration is ``g_load`` g."""
    return matrix.circle(radius, math.sqrt(g_load * G / radius) / (2.0 * math.pi))


def minsnap_path(vehicle: str, v_avg: float) -> Any:
    """RotorPy's ``MinSnap`` through :data:`WAYPOINTS` at the average speed ``v_avg`` [m/s], zero yaw.

    ``vehicle`` is accepted for the builders' common signature (the path is the same for every vehicle)."""
    if vehicle not in VEHICLES:
        raise ValueError(f"vehicle: {vehicle!r} is not one of {', '.join(VEHICLES)}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return matrix.minsnap(WAYPOINTS, v_avg, max(3.0, 2.0 * v_avg))


def figure_eight(period: float, size: Sequence[float] = FIGURE_EIGHT_SIZE, height: float = 1.0) -> Any:
    """RotorPy's ``TwoDLissajous`` figure-eight (x = A sin ωt, y = B sin 2ωt, ω = 2π/``period``) with the
    forward-facing yaw (``yaw_traj="forward"``: a stateful yaw, one object per flight)."""
    w = 2.0 * math.pi / period
    return TwoDLissajous(A=size[0], B=size[1], a=w, b=2.0 * w, height=height, yaw_traj="forward")


def yaw_authority(quad_params: Mapping[str, Any]) -> float:
    """The yaw angular acceleration [rad/s²] the rotors give at hover: ``4 k_m Δ / Izz``."""
    hover = quad_params["mass"] * G / (4.0 * quad_params["k_eta"])
    room = min(hover - quad_params["rotor_speed_min"] ** 2, quad_params["rotor_speed_max"] ** 2 - hover)
    return 4.0 * quad_params["k_m"] * room / quad_params["Izz"]


def largest_yaw_acceleration(make: Any, duration: float, dt: float = 0.01) -> float:
    """The largest ``|ψ̈|`` [rad/s²] a trajectory's yaw asks for over ``duration`` (its ``yaw_ddot`` when given,
    else the difference of ``yaw_dot``)."""
    traj = make()
    t = np.arange(0.0, duration, dt)
    rates = np.array([float(traj.update(s).get("yaw_dot", 0.0)) for s in t])
    return float(np.max(np.abs(np.diff(rates)) / dt)) if len(rates) > 1 else 0.0


def fly(
    vehicle: str,
    make: Any,
    controller: str,
    *,
    rate: int = RATE,
    duration: float = DURATION,
    gains: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """One flight: ``make()`` builds the trajectory (called twice: the start and the flown one)."""
    qp = VEHICLES[vehicle]
    wall = time.perf_counter()
    record: Dict[str, Any] = {"vehicle": vehicle, "controller": controller}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            # the study's controllers on a perfect state; our law designed for the rate flown, gains over NN-NFTSMC's
            ctl = matrix.make_controller(controller, qp, rate=rate, law_rate=rate,
                                         gains=(gains or {}) if controller == "nn-nftsmc" else None)
            env = Environment(
                vehicle=Multirotor(qp, initial_state=initial_state_on(make(), qp), control_abstraction="cmd_ctbm"),
                controller=ctl,
                trajectory=make(),
                wind_profile=NoWind(),
                sim_rate=rate,
            )
            result = env.run(t_final=duration, terminate=False)
        except Exception as e:  # noqa: BLE001 - a failed step is the flight's outcome
            record.update({"completes": False, "rms": None, "max": None, "error": f"{type(e).__name__}: {e}"})
            return record
    t = np.asarray(result["time"])
    state = result["state"]
    assessed = assess_flight(t, state, result["flat"]["x"], result["exit"].name)
    ok = assessed["finite"] and assessed["rms_after"] is not None
    rms = assessed["rms_after"] if ok else None
    mx = assessed["max_after"] if ok else None
    yaw_err = None
    if "yaw" in result["flat"] and ok:
        from nnftsmc.integrations.rotorpy import euler_from_quaternion

        psi = np.array([euler_from_quaternion(q)[2] for q in state["q"]])
        d = np.angle(np.exp(1j * (psi - np.asarray(result["flat"]["yaw"], dtype=float))))
        yaw_err = float(np.degrees(np.max(np.abs(d[t >= TRANSIENT - 1e-9]))))
    record.update(
        {
            "completes": assessed["completes"],
            "rms": rms,
            "max": mx,
            "max_yaw_error_deg": yaw_err,
            "error": None,
            "wall_time": time.perf_counter() - wall,
        }
    )
    return record


def cases(selected: Sequence[str]) -> List[Dict[str, Any]]:
    """The flights of the selected cases: ``(case, vehicle, label, speed, builder)``."""
    out: List[Dict[str, Any]] = []
    if "circle-hummingbird" in selected:
        for a in HUMMINGBIRD_G:
            out.append(dict(case="circle-hummingbird", vehicle="hummingbird", label=f"{a:.2f} g", speed=a,
                            make=lambda a=a: circle(1.0, a)))
    if "circle-crazyflie" in selected:
        for a in CRAZYFLIE_G:
            out.append(dict(case="circle-crazyflie", vehicle="crazyflie", label=f"{a:.2f} g", speed=a,
                            make=lambda a=a: circle(0.5, a)))
    if "minsnap" in selected:
        for v in MINSNAP_SPEEDS:
            path = minsnap_path("hummingbird", v)  # solved once: MinSnap is deterministic and read-only
            out.append(dict(case="minsnap", vehicle="hummingbird", label=f"{v:.1f} m/s", speed=v,
                            make=lambda p=path: p))
    if "figure-eight" in selected:
        alpha = yaw_authority(VEHICLES["px4-sih"])
        for period in FIGURE_EIGHT_PERIODS:
            make = lambda p=period: figure_eight(p)  # noqa: E731
            need = largest_yaw_acceleration(make, period)
            out.append(dict(case="figure-eight", vehicle="px4-sih",
                            label=f"T {period:.0f} s, max ψ̈ {need:.1f} vs {alpha:.1f} rad/s²", speed=2 * math.pi / period,
                            make=make))
    return out


CASES = ("circle-hummingbird", "circle-crazyflie", "minsnap", "figure-eight")


def _mm(v: Optional[float]) -> str:
    return "—" if v is None else f"{1000 * v:.1f}"


def table(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str]) -> str:
    """A Markdown table: one line per case and speed, RMS [mm] per controller (``lost`` when it does not
    complete, with its RMS when it has one)."""
    head = "| case | speed | " + " | ".join(controllers) + " |"
    lines = [head, "|" + "---|" * (2 + len(controllers))]
    for r in rows:
        cells = []
        for c in controllers:
            f = r["flights"][c]
            cell = _mm(f["rms"])
            if not f["completes"]:
                cell = f"lost ({cell})" if f["rms"] is not None else "lost"
            cells.append(cell)
        lines.append(f"| {r['case']} | {r['label']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], path: str) -> None:
    """RMS against speed, one panel per case, every controller (a lost flight is drawn at the top edge)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [c for c in CASES if any(r["case"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    units = {"circle-hummingbird": "centripetal [g]", "circle-crazyflie": "centripetal [g]",
             "minsnap": "v_avg [m/s]", "figure-eight": "ω [rad/s]"}
    for ax, case in zip(axes[0], names):
        sel = [r for r in rows if r["case"] == case]
        for c in controllers:
            x = [r["speed"] for r in sel]
            y = [1000 * r["flights"][c]["rms"] if r["flights"][c]["completes"] else 2000.0 for r in sel]
            ax.semilogy(x, y, marker="o", label=c)
        ax.axhline(500.0, color="grey", lw=0.6, ls="--")
        ax.set_title(case)
        ax.set_xlabel(units[case])
        ax.set_ylabel("RMS after 2 s [mm] (lost: 2000)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def losses(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], ours: str = "nn-nftsmc") -> List[str]:
    """Every row where ``ours`` does not complete while a peer does, or completes with a larger RMS than the best
    peer that completes: one line each, with the numbers."""
    out = []
    for r in rows:
        f = r["flights"]
        peers = [(c, f[c]) for c in controllers if c != ours and c in f and f[c]["completes"]]
        if ours not in f or not peers:
            continue
        best_name, best = min(peers, key=lambda p: p[1]["rms"])
        if not f[ours]["completes"]:
            out.append(f"- {r['case']} {r['label']}: {ours} lost, {best_name} {_mm(best['rms'])} mm")
        elif f[ours]["rms"] > best["rms"]:
            out.append(f"- {r['case']} {r['label']}: {ours} {_mm(f[ours]['rms'])} mm against {best_name} "
                       f"{_mm(best['rms'])} mm (× {f[ours]['rms'] / best['rms']:.2f})")
    return out


ABOUT = """\
**The flights.** RotorPy 3.0 `Multirotor` (aerodynamics on, `cmd_ctbm`), 100 Hz, calm air, a perfect state,
started on the trajectory, 10 s; RMS and largest error of ‖x − x_d‖ after 2 s. A flight *completes* when RotorPy's
run times out with every state finite and the error below 0.5 m after 2 s. Cases: the Hummingbird's 1 m circle at
0.2–1.55 g centripetal (fixed yaw), the Crazyflie's 0.5 m circle at 0.1–0.6 g, RotorPy's `MinSnap` through six
waypoints (a 3-D loop with height changes) at v_avg 0.8–3 m/s on the Hummingbird, and RotorPy's PX4 SIH quad
(`px4_sihsim_quadx_params`: 1 kg, T/W 2, τ_m 50 ms) on a forward-yaw figure-eight (`TwoDLissajous`, 2 m × 1 m) whose
heading asks for up to 1.6 times the yaw acceleration its rotors give at hover (the row label gives both).
Controllers: NN-NFTSMC, INDI and PX4's cascade through `RotorPyController` with their flight rules (the adapter's
defaults: gains designed for `ekf-mocap`), RotorPy's `SE3Control` with its default gains. The builders (`circle`,
`minsnap_path`, `figure_eight`) are importable from `benches/agility.py`.

**What failed before, and the mechanism (logged).** (1) On the Hummingbird's 1.0 g circle the start's 45° tilt
step took the torque, the allocation clamped yaw last and the heading drifted 40–80° off its constant reference;
eq. 10 solved in the *reference* heading then pointed the thrust vector up to 80° away from where the position loop
wanted it, and the error grew to metres (1.6 m) instead of the lag. (2) At 1.55 g our X frame had the plus frame's
rotor spins, the yaw mirror image of RotorPy's (and PX4's) vehicles, so the cascade bounded its commands into an
envelope that was not the vehicle's and, at the edge of the authority, asked a RotorPy rotor for negative thrust
(2.6 m). (3) On the PX4 SIH figure-eight the heading that cannot follow swung 100–170° off; with the tilt in the
measured heading the same thrust vector is then fast-turning roll and pitch angles, which the commanded-angle
differentiator lagged behind (0.69 m, lost).

**What changed** (`CascadeGains.measured_heading`, on in the flight rule, off in the paper's cascade): eq. 10 is
solved in the *measured* heading, so the commanded thrust vector is realised whatever the heading error and a
heading that cannot follow lags while the position holds ("yaw last"); the commanded-angle differentiator's state
turns with the measured heading and the turn's own rate `ψ̇ (θ_d, −φ_d)` is fed forward; the X frame spins as
RotorPy's and PX4's quadrotors (front-left clockwise). Tried and dropped: a body-frame reduced-attitude error for
roll and pitch (1.55 g: 1.1 m); a heading governor limiting the yaw reference's acceleration to a share of the
authority (figure-eight, 0.3 of it: 327 mm; 0.5: 2.6 m) — the turning differentiator is what held the position.

**Rigid-body plant** (`crates/nnftsmc-core/tests/agility.rs`, X frame, 100 Hz, motor lag, priority allocation;
`NNFTSMC_PRINT=1 cargo test -p nnftsmc-core --test agility -- --nocapture` prints the figures): a heading beyond
the yaw authority lags while the position holds; a demand beyond the authority is cut, overshoots less than 5 % of
the distance and settles without wind-up (the observer's estimate returns); a circle beyond reach stays bounded
and recovers to within 1.5 × the reachable circle's RMS once the demand returns within reach."""


def render(meta: Mapping[str, Any], rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], png: Optional[str]
           ) -> str:
    """The Markdown page of a sweep: what was flown, the table, the figure, where NN-NFTSMC loses, fixed text."""
    lost = losses(rows, controllers)
    out = [
        "# Agile flight to the authority (issue 18, item 3)",
        "",
        f"<!-- Written by `{meta['command']}`; regenerate with `python benches/agility.py --from-json FILE "
        "--out PAGE`. -->",
        "",
        "## What was flown (computed)",
        "",
        f"- **Run**: {meta['date']}; {len(rows) * len(controllers)} flights, {meta['wall_time']:.0f} s wall on "
        f"{meta['jobs']} process(es); load average before {meta.get('load_before')}, after {meta.get('load_after')}.",
        *machine_lines(meta["machine"]),
        "",
        "## RMS of ‖x − x_d‖ after 2 s [mm] (computed)",
        "",
        "`lost (RMS)`: the flight did not complete (it left the 0.5 m bound, or RotorPy's run ended early).",
        "",
        table(rows, controllers),
        "",
    ]
    if png:
        out += [f"![RMS against speed, every controller]({png})", ""]
    out += ["## Where NN-NFTSMC loses (computed)", ""]
    out += lost if lost else ["Nowhere: it completes every flight and has the smallest RMS of those that complete."]
    out += ["", "## About this sweep (fixed text)", "", ABOUT]
    return "\n".join(out)


_JOB: Dict[str, Any] = {}


def _run(job: Any) -> Any:
    i, c = job
    r = _JOB["rows"][i]
    return i, c, fly(r["vehicle"], r["make"], c, rate=_JOB["rate"], duration=_JOB["duration"], gains=_JOB["gains"])


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--rate", type=int, default=RATE)
    ap.add_argument("--duration", type=float, default=DURATION)
    ap.add_argument("--gains", default="{}", help="JSON dict of gains over nn-nftsmc's flight gains")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--png")
    ap.add_argument("--json")
    ap.add_argument("--out", help="also write the Markdown page here (e.g. docs/FLIGHT_AGILITY.md)")
    ap.add_argument("--from-json", help="regenerate the page (--out) from a --json file: nothing is flown")
    args = ap.parse_args(argv)
    if args.from_json:
        if not args.out:
            print("--from-json needs --out", file=sys.stderr)
            return 2
        with open(args.from_json) as fh:
            saved = json.load(fh)
        page = render(saved["meta"], saved["rows"], saved["meta"]["controllers"], saved["meta"].get("png"))
        with open(args.out, "w") as fh:
            fh.write(page + "\n")
        return 0
    selected = [c for c in args.cases.split(",") if c]
    controllers = [c for c in args.controllers.split(",") if c]
    bad = [c for c in selected if c not in CASES] + [c for c in controllers if c not in CONTROLLERS]
    if bad:
        print(f"unknown: {', '.join(bad)} (cases: {', '.join(CASES)}; controllers: {', '.join(CONTROLLERS)})",
              file=sys.stderr)
        return 2
    gains = json.loads(args.gains)
    rows = cases(selected)
    meta: Dict[str, Any] = {"command": "python benches/agility.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                            "date": utc_now(), "load_before": load_average(), "jobs": args.jobs,
                            "controllers": controllers, "rate": args.rate, "duration": args.duration, "gains": gains}
    start = time.perf_counter()
    _JOB.update(rows=rows, rate=args.rate, duration=args.duration, gains=gains)
    jobs = [(i, c) for i in range(len(rows)) for c in controllers]
    if args.jobs > 1:
        import concurrent.futures
        import multiprocessing

        ctx = multiprocessing.get_context("fork")  # the builders are closures: the workers inherit them
        with concurrent.futures.ProcessPoolExecutor(args.jobs, mp_context=ctx) as pool:
            results = list(pool.map(_run, jobs))
    else:
        results = [_run(j) for j in jobs]
    for r in rows:
        r["flights"] = {}
    for i, c, f in results:
        rows[i]["flights"][c] = f
    meta.update(wall_time=time.perf_counter() - start, load_after=load_average(), machine=machine(REPO))
    print(table(rows, controllers))
    saved = [{k: v for k, v in r.items() if k != "make"} for r in rows]
    png = None
    if args.png:
        plot(rows, controllers, args.png)
        if args.out:
            png = os.path.relpath(args.png, os.path.dirname(os.path.abspath(args.out)))
    meta["png"] = png
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"meta": meta, "rows": saved}, fh, indent=1)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(render(meta, saved, controllers, png) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
