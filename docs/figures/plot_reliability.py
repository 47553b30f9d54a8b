"""Figures of docs/RELIABILITY.md from the CSV files the core's examples write.

    python docs/figures/plot_reliability.py [--long-flight out/reliability/long_flight.csv]
        [--monte-carlo out/reliability/monte_carlo.csv] [--threshold 0.02] [--out docs/figures]

Needs matplotlib and numpy only (no nnftsmc package). `scripts/reliability` runs the examples and this.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

CONFIG_STYLE = {
    "none": dict(color="tab:red", label="no leakage (paper's laws)"),
    "sigma": dict(color="tab:blue", label="σ-modification"),
    "projection": dict(color="tab:green", label="projection", linestyle="--"),
}


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def minutes(v: np.ndarray, reduce) -> np.ndarray:
    """`reduce` over each minute of the 1 s rows (the last, partial minute dropped)."""
    n = len(v) // 60
    return reduce(v[: 60 * n].reshape(n, 60), axis=1)


def long_flight(path: Path, out: Path) -> Path:
    rows = read(path)
    by: dict[str, dict[str, np.ndarray]] = {}
    for cfg in CONFIG_STYLE:
        sel = [r for r in rows if r["config"] == cfg]
        if not sel:
            continue
        by[cfg] = {k: np.array([float(r[k]) for r in sel]) for k in sel[0] if k != "config"}
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True, constrained_layout=True)
    panels = [
        (axes[0, 0], lambda d: np.max([d["w_x"], d["w_y"], d["w_z"]], axis=0), "max$_i$ ‖Ŵ$_i$‖, position loop"),
        (axes[0, 1], lambda d: np.max([d["w_phi"], d["w_theta"], d["w_psi"]], axis=0), "max$_i$ ‖Ŵ$_i$‖, attitude loop"),
        (axes[1, 0], lambda d: d["eta_position"], "η̂, position loop [m/s²]"),
        (axes[1, 1], lambda d: d["eta_attitude"], "η̂, attitude loop [rad/s²]"),
        (axes[2, 0], lambda d: minutes(d["err_rms"] ** 2, np.mean) ** 0.5, "RMS of the true ‖e‖ per minute [m]"),
        (axes[2, 1], lambda d: minutes(d["err_max"], np.max), "max of the true ‖e‖ per minute [m]"),
    ]
    for ax, f, title in panels:
        for cfg, d in by.items():
            y = f(d)
            t = d["t"] if len(y) == len(d["t"]) else minutes(d["t"], np.max)
            ax.plot(t / 60.0, y, lw=1.0, **CONFIG_STYLE[cfg])
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
    for ax in axes[2]:
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 1e-2)
        ax.set_xlabel("time [min]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("NN-NFTSMC, one hour at 1 kHz with sensor noise (sim 3's circle at 1.5 m)", fontsize=11)
    target = out / "long_flight.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target


def monte_carlo(path: Path, out: Path, threshold: float) -> Path:
    rows = read(path)
    ss: dict[str, list[float]] = defaultdict(list)
    status: dict[str, list[str]] = defaultdict(list)
    for r in rows:
        status[r["controller"]].append(r["status"])
        if r["status"] == "completed":
            ss[r["controller"]].append(float(r["steady_state_rms"]))
    controllers = list(status)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True,
                                   gridspec_kw=dict(width_ratios=[2, 1]))
    for c in controllers:
        v = np.sort(np.array(ss[c]))
        n = len(status[c])
        if len(v):
            ax1.step(v, np.arange(1, len(v) + 1) / n, where="post", label=c)
    ax1.axvline(threshold, color="k", lw=0.8, linestyle=":")
    ax1.text(threshold, 0.02, f" threshold {threshold:g} m", fontsize=8)
    ax1.set_xscale("log")
    ax1.set_xlabel("steady-state RMS of ‖e‖, final 20 s [m]")
    ax1.set_ylabel("fraction of runs (completed, ≤ x)")
    ax1.set_ylim(0, 1.02)
    ax1.grid(True, alpha=0.3, which="both")
    ax1.legend(fontsize=8, loc="upper left")
    ax1.set_title("Distribution of the steady-state error over the Monte Carlo runs", fontsize=10)
    rates = []
    for c in controllers:
        conv = sum(1 for r in rows if r["controller"] == c and r["status"] == "completed"
                   and float(r["steady_state_rms"]) < threshold)
        rates.append(100.0 * conv / len(status[c]))
    bars = ax2.barh(controllers[::-1], rates[::-1], color="tab:gray")
    for b, r in zip(bars, rates[::-1]):
        ax2.text(min(r, 88), b.get_y() + b.get_height() / 2, f" {r:.1f} %", va="center", fontsize=8)
    ax2.set_xlim(0, 100)
    ax2.set_xlabel("converged [%]")
    ax2.set_title("Success rate", fontsize=10)
    n = len(status[controllers[0]]) if controllers else 0
    fig.suptitle(f"Sim 3, {n} perturbed runs per controller (±30 % mass and inertia, disturbances, noise)",
                 fontsize=11)
    target = out / "monte_carlo.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target


def monte_carlo_mass(path: Path, out: Path, threshold: float) -> Path:
    rows = read(path)
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    cols = 3
    nrows = -(-len(controllers) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(12, 3.4 * nrows), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    for ax, c in zip(axes.flat, controllers):
        sel = [r for r in rows if r["controller"] == c]
        done = [r for r in sel if r["status"] == "completed"]
        m = np.array([float(r["mass_error"]) for r in done])
        ss = np.array([float(r["steady_state_rms"]) for r in done])
        ok = ss < threshold
        ax.scatter(100 * m[ok], ss[ok], s=4, color="tab:blue", label="converged")
        ax.scatter(100 * m[~ok], ss[~ok], s=4, color="tab:red", label="not converged")
        ax.axhline(threshold, color="k", lw=0.8, linestyle=":")
        ax.set_yscale("log")
        ax.set_title(f"{c}: {ok.sum()}/{len(sel)} converged", fontsize=10)
        ax.grid(True, alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("mass error Δm/m0 [%]")
    for ax in axes[:, 0]:
        ax.set_ylabel("steady-state RMS ‖e‖ [m]")
    for ax in axes.flat[len(controllers):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Steady-state error against the drawn mass error (inertia errors, disturbances and noise also vary)",
                 fontsize=11)
    target = out / "monte_carlo_mass.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target


def main() -> None:
    here = Path(__file__).resolve().parent
    data = here.parent.parent / "out" / "reliability"
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--long-flight", type=Path, default=data / "long_flight.csv")
    p.add_argument("--monte-carlo", type=Path, default=data / "monte_carlo.csv")
    p.add_argument("--threshold", type=float, default=0.02)
    p.add_argument("--out", type=Path, default=here)
    a = p.parse_args()
    if a.long_flight.exists():
        print(long_flight(a.long_flight, a.out))
    if a.monte_carlo.exists():
        print(monte_carlo(a.monte_carlo, a.out, a.threshold))
        print(monte_carlo_mass(a.monte_carlo, a.out, a.threshold))


if __name__ == "__main__":
    main()
