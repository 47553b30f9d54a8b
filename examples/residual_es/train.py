"""A residual policy on top of the NN-NFTSMC, trained on the vector environment with evolution strategies — on a
CPU, in minutes, with numpy alone (no torch).

    python examples/residual_es/train.py [--iterations 60] [--out examples/residual_es]

1. **Which disturbance does the base law handle worst?** The NN-NFTSMC (flight gains, rigid-body plant) flies
   a 1 m circle at 0.5 rad/s and 1 m altitude under each of eight disturbance classes of comparable size (none;
   a constant 2 m/s² wind; a horizontal sinusoidal gust of 2 m/s² at 3 and at 8 rad/s; a vertical one at 3 rad/s;
   a 2 rad/s² roll-torque disturbance; a 20 % payload picked up at 1 s; a 20 % loss of one rotor at 1 s). The
   class with the largest RMS position error is trained on.
2. **The policy**: ``a = tanh(W (obs / scale) + b)``, 64 numbers, added to the law's command by the residual
   mode (``residual_scale`` 0.1: at most 10 % of hover thrust and of the torque scale).
3. **Training**: OpenAI-style evolution strategies — antithetic Gaussian perturbations of ``(W, b)``
   (σ = 0.05), centred-rank fitness, Adam steps. Each iteration flies ``2 × pairs × draws`` vehicles of 3 s in
   one ``TrackingVectorEnv``; the disturbance of the class is drawn afresh every iteration (frequency,
   direction and phase at random), the same draws for both members of a pair. Fitness: minus the RMS position
   error over ``t ∈ [0.5, 3]`` s (a terminated episode scores its error as 2 m from then on).
4. **Evaluation**: base law (zero residual) and the learned policy on 64 draws never trained on, 6 s each.

Writes ``learning_curve.png`` (validation RMS error per iteration against the base law's) and
``result.json`` (the numbers the docs quote) into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from nnftsmc.integrations.gym import TrackingVectorEnv
from nnftsmc.scenarios import DisturbanceProfile, InitialState, Payload, RotorLoss, Scenario, Segment, Trajectory
from nnftsmc.scenarios import Uncertainty

PLANT = "rigid-body"
RADIUS, OMEGA, ALTITUDE = 1.0, 0.5, 1.0
G = 2.0  # disturbance size: m/s², rad/s²
#: observation scales: m, m/s, m/s², rad, rad/s
SCALE = np.array([0.01] * 3 + [0.05] * 3 + [1.0] * 3 + [0.02] * 3 + [0.2] * 3, dtype=np.float32)
SETTLE = 0.5  # s left out of the error (the start)


def C(v: float):
    return (Segment.constant(v),)


def circle(duration: float) -> Scenario:
    traj = Trajectory(
        x=(Segment(sin=(RADIUS, OMEGA, math.pi / 2)),), y=(Segment(sin=(RADIUS, OMEGA, 0.0)),), z=C(ALTITUDE)
    )
    start = InitialState(position=(RADIUS, 0.0, ALTITUDE), velocity=(0.0, RADIUS * OMEGA, 0.0))
    return Scenario(name="circle", duration=duration, trajectory=traj, initial=start)


def linear(sc: Scenario, x, y, z, kind: str = "acceleration") -> Scenario:
    return sc.replace(disturbance=DisturbanceProfile(kind=kind, linear=(x, y, z), angular=(C(0.0),) * 3))


def classes(duration: float) -> Dict[str, Scenario]:
    sc = circle(duration)
    gust = lambda w: (Segment(sin=(G, w, 0.0)),)  # noqa: E731
    return {
        "none": sc,
        "constant wind 2 m/s²": linear(sc, C(G), C(0.0), C(0.0)),
        "horizontal gust 3 rad/s": linear(sc, gust(3.0), C(0.0), C(0.0)),
        "horizontal gust 8 rad/s": linear(sc, gust(8.0), C(0.0), C(0.0)),
        "vertical gust 3 rad/s": linear(sc, C(0.0), C(0.0), gust(3.0)),
        "roll torque 2 rad/s²": sc.replace(
            disturbance=DisturbanceProfile(kind="acceleration", linear=(C(0.0),) * 3, angular=(C(G), C(0.0), C(0.0)))
        ),
        "payload +20 % at 1 s": sc.replace(uncertainty=Uncertainty(payload=Payload(time=1.0, mass_fraction=0.2))),
        "rotor 0 loses 20 % at 1 s": sc.replace(
            uncertainty=Uncertainty(rotor_loss=RotorLoss(time=1.0, rotor=0, fraction=0.2))
        ),
    }


def draw_gusts(rng: np.random.Generator, n: int, duration: float, low: float, high: float) -> List[Scenario]:
    """``n`` horizontal gusts of the class: 2 m/s², frequency uniform in ``[low, high]`` rad/s, random direction
    and phase."""
    out = []
    for _ in range(n):
        w, heading, phase = rng.uniform(low, high), rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi)
        ax, ay = G * math.cos(heading), G * math.sin(heading)
        out.append(
            linear(circle(duration), (Segment(sin=(ax, w, phase)),), (Segment(sin=(ay, w, phase)),), C(0.0))
        )
    return out


def fly(scenarios: Sequence[Scenario], params: np.ndarray) -> np.ndarray:
    """RMS position error [m] over ``t ≥ SETTLE`` of each scenario flown with its policy ``params[i]`` (64
    numbers: ``W`` 4×15 then ``b``; all zero = the base law alone)."""
    n = len(scenarios)
    env = TrackingVectorEnv(
        n, list(scenarios), mode="residual", plant=PLANT, initial_position_noise=0.0, copy=False
    )
    obs, _ = env.reset(seed=0)
    W = params[:, :60].reshape(n, 4, 15).astype(np.float32)
    b = params[:, 60:].astype(np.float32)
    steps = env.episode_steps // env.action_repeat
    skip = int(round(SETTLE / (env.dt * env.action_repeat)))
    squared = np.zeros(n)
    alive = np.ones(n, dtype=bool)
    actions = np.zeros((n, 4), np.float32)
    for k in range(steps - 1):  # the last step would reset the episodes
        np.tanh(np.einsum("nij,nj->ni", W, obs / SCALE) + b, out=actions)
        obs, _, terminated, _, infos = env.step(actions)
        alive &= ~terminated
        error = np.where(alive, infos["position_error"], 2.0)
        if k >= skip:
            squared += error**2
    return np.sqrt(squared / (steps - 1 - skip))


def centred_ranks(x: np.ndarray) -> np.ndarray:
    r = np.empty(len(x))
    r[np.argsort(x)] = np.arange(len(x))
    return r / (len(x) - 1) - 0.5


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iterations", type=int, default=60)
    ap.add_argument("--pairs", type=int, default=16)
    ap.add_argument("--draws", type=int, default=4)
    ap.add_argument("--sigma", type=float, default=0.05)
    ap.add_argument("--lr", type=float, default=0.02)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = ap.parse_args()
    t_start = time.perf_counter()

    # 1. the base law under each class
    print("base law (NN-NFTSMC, flight gains, rigid body), RMS position error over t ≥ 0.5 s of 6 s:")
    survey = {}
    for name, sc in classes(6.0).items():
        survey[name] = float(fly([sc], np.zeros((1, 64)))[0])
        print(f"  {name:28s} {survey[name] * 1e3:7.2f} mm")
    worst = max(survey, key=survey.get)
    print(f"worst: {worst}")
    # the class around it: horizontal gusts between 2 and 10 rad/s (the survey's two gusts are its samples)
    low, high = 2.0, 10.0
    if "horizontal gust" not in worst:
        print("(the worst class is not a horizontal gust on this build: the example still trains on gusts)")

    rng = np.random.default_rng(0)
    held_out = draw_gusts(np.random.default_rng(12345), 64, 6.0, low, high)
    validation = draw_gusts(np.random.default_rng(999), 16, 3.0, low, high)
    base_held_out = fly(held_out, np.zeros((64, 64)))
    base_validation = float(fly(validation, np.zeros((16, 64))).mean())

    theta = np.zeros(64)
    m, v = np.zeros(64), np.zeros(64)
    curve = [base_validation]
    P, K = args.pairs, args.draws
    for it in range(1, args.iterations + 1):
        eps = rng.standard_normal((P, 64))
        scen = draw_gusts(rng, K, 3.0, low, high)
        params, scenarios = [], []
        for p in range(P):
            for sign in (1.0, -1.0):
                for k in range(K):
                    params.append(theta + sign * args.sigma * eps[p])
                    scenarios.append(scen[k])
        errors = fly(scenarios, np.array(params)).reshape(P, 2, K).mean(axis=2)
        fitness = centred_ranks(-errors.ravel()).reshape(P, 2)
        grad = ((fitness[:, 0] - fitness[:, 1])[:, None] * eps).sum(axis=0) / (2 * P * args.sigma)
        # Adam (ascent)
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad**2
        theta = theta + args.lr * (m / (1 - 0.9**it)) / (np.sqrt(v / (1 - 0.999**it)) + 1e-8)
        curve.append(float(fly(validation, np.tile(theta, (16, 1))).mean()))
        print(
            f"iteration {it:3d}: population {errors.mean() * 1e3:6.2f} mm, validation {curve[-1] * 1e3:6.2f} mm "
            f"(base {base_validation * 1e3:.2f}), {time.perf_counter() - t_start:5.0f} s"
        )

    learned_held_out = fly(held_out, np.tile(theta, (64, 1)))
    better = int((learned_held_out < base_held_out).sum())
    result = {
        "survey_mm": {k: round(x * 1e3, 3) for k, x in survey.items()},
        "worst": worst,
        "class": f"horizontal gust, {G} m/s², {low}-{high} rad/s, random direction and phase",
        "iterations": args.iterations,
        "vehicles_per_iteration": 2 * P * K,
        "held_out_base_mm": round(float(base_held_out.mean()) * 1e3, 3),
        "held_out_learned_mm": round(float(learned_held_out.mean()) * 1e3, 3),
        "held_out_better": f"{better} of {len(held_out)}",
        "seconds": round(time.perf_counter() - t_start, 1),
        "curve_mm": [round(c * 1e3, 3) for c in curve],
    }
    print(json.dumps({k: v for k, v in result.items() if k != "curve_mm"}, indent=1, ensure_ascii=False))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "result.json").write_text(json.dumps(result, indent=1, ensure_ascii=False) + "\n")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    ax.plot(range(len(curve)), np.array(curve) * 1e3, marker="o", ms=3, label="residual policy (validation)")
    ax.axhline(base_validation * 1e3, color="k", ls="--", label="NN-NFTSMC alone")
    ax.set_xlabel("ES iteration")
    ax.set_ylabel("RMS position error [mm]")
    ax.set_title(f"Residual ES on TrackingVectorEnv: gusts {low:g}–{high:g} rad/s, {2 * P * K} vehicles/iter")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "learning_curve.png")
    print(f"wrote {args.out / 'learning_curve.png'}")


if __name__ == "__main__":
    main()
