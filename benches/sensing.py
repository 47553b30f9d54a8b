"""RMS against state-estimate noise level on RotorPy (issue 18, item 2): every controller, per vehicle.

Each flight: RotorPy 3.0, the vehicle's 0.2 Hz circle (radius 1 m for the Hummingbird and the PX4 SIH quad,
0.5 m for the Crazyflies), started on the trajectory, 100 Hz (``--rate``), calm air, aerodynamics on, 10 s,
RMS of ‖x − x_d‖ after 2 s. The state each controller is given carries the estimate error of ``ekf-mocap``
(:func:`nnftsmc.noise_model`) with every standard deviation × k, k = 0 … 4, seeded (``--seed``, the same draws
for every controller). The controllers:

- ``nn-nftsmc``, ``indi``, ``px4``: ``RotorPyController(quad_params, name, noise=...)`` — the adapter's
  defaults, so NN-NFTSMC's flight gains are designed for the noise the flight meets (``sensing=`` defaults to
  ``noise=``; at k = 0 for a perfect state); ``--design fixed`` designs them once for ``ekf-mocap`` instead
  (the noise level a flight meets then differs from the design's). INDI's and PX4's rules take no sensing.
- ``se3``: RotorPy's ``SE3Control(quad_params)`` with its default gains; ``se3-tuned``: the same with the
  gains of :func:`nnftsmc.integrations.rotorpy.se3_tuned` (skipped for a vehicle and rate without a cached
  entry). Both get the same estimate errors through
  :class:`~nnftsmc.integrations.rotorpy.MeasuredController`.

A flight whose error passes 0.5 m after the transient, or whose state goes non-finite, is *lost*; its RMS is
still recorded (the figure draws it). Output: ``docs/figures/sensing_<rate>hz.json`` (every flight),
``docs/figures/sensing_<rate>hz.png`` (one panel per vehicle) and a Markdown table on stdout.

.. code-block:: text

    python benches/sensing.py [--vehicles hummingbird,crazyflie,...] [--controllers ...] [--levels 0,1,2,3,4]
                              [--rate 100] [--seed 5] [--design noise|fixed] [--jobs 2] [--out docs/figures]
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

import nnftsmc
from nnftsmc.integrations import rotorpy as adapter

#: Vehicles: name → (label, circle radius [m]); parameters from :data:`adapter.SE3_VEHICLES`.
VEHICLES = {
    "hummingbird": ("Hummingbird", 1.0),
    "crazyflie": ("Crazyflie", 0.5),
    "crazyflie-brushless": ("Crazyflie brushless", 0.5),
    "px4-sih": ("PX4 SIH quad", 1.0),
}
CONTROLLERS = ("nn-nftsmc", "indi", "px4", "se3", "se3-tuned")
LEVELS = (0.0, 1.0, 2.0, 3.0, 4.0)
PRESET = "ekf-mocap"
FREQUENCY = 0.2  # Hz
DURATION = 10.0  # s
TRANSIENT = 2.0  # s
LOST = 0.5  # m


def scaled_noise(k: float, seed: int) -> Optional[Dict[str, Any]]:
    """``ekf-mocap`` with every standard deviation × ``k`` (``None`` at 0: a perfect state)."""
    if k == 0:
        return None
    model = nnftsmc.noise_model(PRESET)
    out: Dict[str, Any] = {
        ch: {key: (v if key == "correlation_time" else k * v) for key, v in d.items()} for ch, d in model.items()
    }
    out["seed"] = seed
    return out


def make_controller(name: str, vehicle: str, quad_params: Any, k: float, seed: int, rate: float, design: str) -> Any:
    noise = scaled_noise(k, seed)
    if name in ("se3", "se3-tuned"):
        se3 = (
            adapter.make_se3(quad_params)
            if name == "se3"
            else adapter.se3_tuned(quad_params, vehicle, rate)
        )
        return adapter.MeasuredController(se3, noise)
    kwargs: Dict[str, Any] = {"noise": noise, "rate": rate}
    if name in ("nn-nftsmc",) and design == "fixed":
        kwargs["sensing"] = PRESET
    return adapter.RotorPyController(quad_params, name, **kwargs)


def fly(job: Tuple[str, str, float, int, float, str]) -> Dict[str, Any]:
    """One flight: (vehicle, controller, k, seed, rate, design) → its record."""
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.multirotor import Multirotor

    vehicle, name, k, seed, rate, design = job
    quad_params, _ = adapter.se3_vehicles([vehicle])[vehicle]
    radius = VEHICLES[vehicle][1]
    record: Dict[str, Any] = {"vehicle": vehicle, "controller": name, "k": k, "seed": seed, "rate": rate,
                              "design": design}
    t0 = time.perf_counter()
    try:
        controller = make_controller(name, vehicle, quad_params, k, seed, rate, design)
    except ValueError as e:  # no cached se3-tuned entry
        record.update(rms_mm=None, lost=None, skipped=str(e))
        return record
    traj = ThreeDCircularTraj(radius=np.array([radius, radius, 0.0]), freq=np.array([FREQUENCY, FREQUENCY, 0.0]))
    multirotor = Multirotor(dict(quad_params), initial_state=adapter.initial_state_on(traj, quad_params),
                            control_abstraction="cmd_ctbm")
    env = Environment(vehicle=multirotor, controller=controller, trajectory=traj, sim_rate=rate)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            with np.errstate(all="ignore"):
                r = env.run(t_final=DURATION, terminate=False)
        except Exception as e:  # noqa: BLE001 - a step that raises loses the flight
            record.update(rms_mm=None, lost=True, error=f"{type(e).__name__}: {e}")
            return record
    t = np.asarray(r["time"])
    err = np.linalg.norm(np.asarray(r["state"]["x"]) - np.asarray(r["flat"]["x"]), axis=1)
    after = err[t >= TRANSIENT - 1e-9]
    finite = bool(np.all(np.isfinite(after)))
    rms = float(math.sqrt(np.mean(after**2))) if finite and after.size else None
    record.update(
        rms_mm=None if rms is None else 1e3 * rms,
        max_mm=None if not finite else 1e3 * float(np.max(after)),
        lost=bool(not finite or float(np.max(after)) > LOST),
        wall_s=time.perf_counter() - t0,
    )
    return record


def table(records: Sequence[Dict[str, Any]], levels: Sequence[float]) -> str:
    """The Markdown table: one row per (vehicle, controller), one column per level; lost flights in bold."""
    cols = " | ".join(f"×{k:g}" for k in levels)
    lines = [f"| vehicle | controller | {cols} |", "|---|---|" + "---|" * len(levels)]
    by = {(r["vehicle"], r["controller"], r["k"]): r for r in records}
    for v in VEHICLES:
        for c in CONTROLLERS:
            row = [by.get((v, c, k)) for k in levels]
            if all(r is None or r.get("skipped") for r in row):
                continue
            cells = []
            for r in row:
                if r is None or r.get("skipped"):
                    cells.append("—")
                elif r["rms_mm"] is None:
                    cells.append("**lost**")
                else:
                    text = f"{r['rms_mm']:.3g}"
                    cells.append(f"**{text} (lost)**" if r["lost"] else text)
            lines.append(f"| {VEHICLES[v][0]} | {c} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(records: Sequence[Dict[str, Any]], levels: Sequence[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vehicles = [v for v in VEHICLES if any(r["vehicle"] == v for r in records)]
    fig, axes = plt.subplots(1, len(vehicles), figsize=(4.2 * len(vehicles), 3.6), squeeze=False)
    for ax, v in zip(axes[0], vehicles):
        for c in CONTROLLERS:
            pts = sorted(
                (r["k"], r["rms_mm"]) for r in records
                if r["vehicle"] == v and r["controller"] == c and r.get("rms_mm") is not None
            )
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=c)
        ax.set_yscale("log")
        ax.set_title(VEHICLES[v][0])
        ax.set_xlabel(f"noise level k ({PRESET} × k)")
        ax.set_xticks(list(levels))
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("RMS after 2 s [mm]")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--vehicles", default=",".join(VEHICLES))
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--levels", default=",".join(f"{k:g}" for k in LEVELS))
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--design", choices=("noise", "fixed"), default="noise")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "figures"))
    a = ap.parse_args(argv)
    vehicles = a.vehicles.split(",")
    for v in vehicles:
        if v not in VEHICLES:
            ap.error(f"--vehicles: {v!r} is not one of {', '.join(VEHICLES)}")
    controllers = a.controllers.split(",")
    levels = [float(k) for k in a.levels.split(",")]
    jobs = [(v, c, k, a.seed, a.rate, a.design) for v in vehicles for c in controllers for k in levels]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"sensing_{a.rate:g}hz" + ("" if a.design == "noise" else "_fixed")
    store = out / f"{stem}.json"
    records: List[Dict[str, Any]] = json.loads(store.read_text())["flights"] if store.exists() else []
    key = lambda r: (r["vehicle"], r["controller"], r["k"], r["seed"])  # noqa: E731
    done = {key(r) for r in records}
    todo = [j for j in jobs if (j[0], j[1], j[2], j[3]) not in done]
    t0 = time.perf_counter()
    with multiprocessing.Pool(a.jobs) if a.jobs > 1 else _Serial() as pool:
        for r in pool.imap_unordered(fly, todo):
            records.append(r)
            print(f"{r['vehicle']} {r['controller']} ×{r['k']:g}: {r.get('rms_mm')} mm"
                  f"{' (lost)' if r.get('lost') else ''}{' skipped' if r.get('skipped') else ''}", file=sys.stderr,
                  flush=True)
            store.write_text(json.dumps({"about": __doc__.split("\n")[0], "flights": records}, indent=1) + "\n")
    print(f"{len(todo)} flights in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    print(table(records, levels))
    figure(records, levels, out / f"{stem}.png")
    return 0


class _Serial:
    def __enter__(self) -> "_Serial":
        return self

    def __exit__(self, *exc: Any) -> None:
        return None

    def imap_unordered(self, f: Any, jobs: Sequence[Any]) -> Any:
        return map(f, jobs)


if __name__ == "__main__":
    sys.exit(main())
