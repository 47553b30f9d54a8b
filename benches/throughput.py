"""Learning throughput side by side, in one run: simulated vehicle-seconds per wall-clock second of the vector
environment (``TrackingVectorEnv``) at several sizes, against the single ``TrackingEnv``, against RotorPy's
sequential ``Environment`` with ``SE3Control`` and — quoted, and measured when torch is installed — RotorPy's
batched CPU simulation. Prints a Markdown table (docs/PERFORMANCE.md, "Learning throughput") and the issue's
goals.

    python benches/throughput.py [--seconds 3] [--sizes 1 64 1024] [--rotorpy-batched 1024]

What is timed (wall clock: the point is the use of every core; the load average is printed before and after,
since the machine is shared; the vehicle-seconds per CPU second of this process, all its threads summed, are
printed beside it — on a loaded machine they show what each core achieved while it ran):

- ``TrackingEnv`` (one vehicle, ``env.step`` from Python), residual and direct mode: 10 plant steps of 1 ms per
  environment step, so 0.01 vehicle-seconds a step;
- ``TrackingVectorEnv(N, copy=False)`` in residual mode (the NN-NFTSMC base law at every plant step plus the
  action), N = ``--sizes``, every core, plus N = the largest size on 1 and on 2 threads and in direct mode —
  0.01 N vehicle-seconds a step, automatic resets included. Actions are fixed random numbers in ``±0.1``;
- the same two at RotorPy's own step (:data:`RIGID_100HZ`): the rigid body at 100 Hz with its flight gains,
  one plant step per environment step (0.01 vehicle-seconds), the single environment against ``N`` = the
  largest size — the comparison with RotorPy's batched figure at equal step;
- RotorPy's ``Environment.run`` (its ``Multirotor``, Crazyflie parameters, ``SE3Control``, a circle) at
  ``sim_rate`` 100 Hz (its default) and 1 kHz (our step): simulated seconds per wall second;
- RotorPy 3's batched CPU figure as the issue quotes it (≈ 12 k frames/s; a frame is one drone-step, as
  RotorPy's ``simulate_batch`` counts its FPS), converted to vehicle-seconds at its 100 Hz step (120 vehicle-s/s)
  and at 1 kHz (12); with torch installed, ``rotorpy.simulate.simulate_batch`` of ``--rotorpy-batched`` drones
  (``BatchedMultirotor``, ``BatchedSE3Control``, hover, RK4, 100 Hz, on the CPU) is measured too.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Callable, Dict, List, Optional, Tuple

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from nnftsmc.integrations.gym import TrackingEnv, TrackingVectorEnv
from nnftsmc.report.stamp import machine_line

DT = 1e-3
REPEAT = 10
#: RotorPy 3's batched-CPU figure as issue 21 quotes it (frames, i.e. drone-steps, per second)
ROTORPY_BATCHED_CPU_FPS = 12_000.0


def load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


#: vehicle-seconds per CPU second (all threads of this process) of each measurement, by its wall figure
CPU: Dict[float, float] = {}


def rate(step: Callable[[], None], simulated_per_call: float, seconds: float) -> float:
    """Simulated vehicle-seconds per wall second of ``step`` called until ``seconds`` have passed (the figure
    per CPU second of this process goes to :data:`CPU`)."""
    step()  # warm-up
    calls = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        step()
        calls += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            value = calls * simulated_per_call / elapsed
            CPU[value] = calls * simulated_per_call / max(time.process_time() - c0, 1e-9)
            return value


#: The environments' configuration: the paper plant at 1 kHz, ten plant steps an environment step.
PAPER_1KHZ: Dict[str, object] = {"dt": DT, "action_repeat": REPEAT}
#: RotorPy's step: the rigid body at 100 Hz (its flight gains), one plant step an environment step.
RIGID_100HZ: Dict[str, object] = {"plant": "rigid-body", "dt": 0.01, "action_repeat": 1}


def _step_seconds(config: Dict[str, object]) -> float:
    return float(config["dt"]) * int(config["action_repeat"])  # type: ignore[arg-type]


def single(mode: str, seconds: float, config: Dict[str, object] = PAPER_1KHZ) -> float:
    env = TrackingEnv(3, mode=mode, **config)
    env.reset(seed=0)
    action = np.random.default_rng(0).uniform(-0.1, 0.1, 4).astype(np.float32)

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return rate(step, _step_seconds(config), seconds)


def vector(n: int, mode: str, threads: Optional[int], seconds: float,
           config: Dict[str, object] = PAPER_1KHZ) -> float:
    env = TrackingVectorEnv(n, 3, mode=mode, threads=threads, copy=False, **config)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (n, 4)).astype(np.float32)
    return rate(lambda: env.step(actions), n * _step_seconds(config), seconds)


def rotorpy_sequential(sim_rate: int, seconds: float) -> Optional[float]:
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.environments import Environment
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    env = Environment(
        vehicle=Multirotor(quad_params),
        controller=SE3Control(quad_params),
        trajectory=ThreeDCircularTraj(radius=np.array([0.5, 0.5, 0.0])),
        sim_rate=sim_rate,
    )
    # simulated time for about `seconds` of wall time (RotorPy runs ≈ 2-10 k steps/s here)
    t_final = max(0.5, seconds * 3000.0 / sim_rate)
    t0 = time.perf_counter()
    env.run(t_final=t_final, plot=False, animate_bool=False, verbose=False)
    return t_final / (time.perf_counter() - t0)


def rotorpy_batched(n: int, seconds: float) -> Optional[Tuple[float, float]]:
    """``(frames/s, vehicle-s/s)`` of RotorPy's batched CPU simulation of ``n`` hovering drones at 100 Hz."""
    try:
        import torch
        from rotorpy.controllers.quadrotor_control import BatchedSE3Control
        from rotorpy.sensors.imu import BatchedImu
        from rotorpy.simulate import simulate_batch
        from rotorpy.trajectories.hover_traj import BatchedHoverTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import BatchedMultirotor, BatchedMultirotorParams
        from rotorpy.wind.default_winds import BatchedNoWind
    except ImportError:
        return None
    device = torch.device("cpu")
    params = BatchedMultirotorParams([quad_params] * n, n, device)
    hover_speed = 1788.53  # rad/s, RotorPy's batched example's Crazyflie hover rotor speed
    x0 = {
        "x": torch.zeros(n, 3, device=device).double(),
        "v": torch.zeros(n, 3, device=device).double(),
        "q": torch.tensor([0, 0, 0, 1], device=device).repeat(n, 1).double(),
        "w": torch.zeros(n, 3, device=device).double(),
        "wind": torch.zeros(n, 3, device=device).double(),
        "rotor_speeds": torch.tensor([hover_speed] * 4, device=device).repeat(n, 1).double(),
    }
    vehicles = BatchedMultirotor(params, n, x0, device=device, integrator="rk4")
    controller = BatchedSE3Control(params, n, device=device)
    trajectory = BatchedHoverTraj(n, x0=np.zeros((n, 3)), device=device)
    t_step = 0.01
    t_final = 1.0
    t0 = time.perf_counter()
    simulate_batch(
        None, x0, vehicles, controller, trajectory, BatchedNoWind(n), BatchedImu(n, device=device),
        np.full(n, t_final), t_step, 0.25, terminate=False, check_collisions=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    frames = n * t_final / t_step
    return frames / wall, n * t_final / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="wall seconds per measurement")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--rotorpy-batched", type=int, default=1024, help="drones of the batched RotorPy run (0: skip)")
    args = ap.parse_args()
    s = args.seconds
    print(f"machine: {machine_line()}")
    print(f"load average before: {load()}")
    big = max(args.sizes)
    rows: List[Tuple[str, Optional[float]]] = []
    base = single("residual", s)
    rows.append(("`TrackingEnv`, residual (one vehicle, Python loop)", base))
    rows.append(("`TrackingEnv`, direct", single("direct", s)))
    by_size: Dict[int, float] = {}
    for n in args.sizes:
        by_size[n] = vector(n, "residual", None, s)
        rows.append((f"`TrackingVectorEnv(N={n})`, residual, every core", by_size[n]))
    one = vector(big, "residual", 1, s)
    two = vector(big, "residual", 2, s)
    rows.append((f"`TrackingVectorEnv(N={big})`, residual, 1 thread", one))
    rows.append((f"`TrackingVectorEnv(N={big})`, residual, 2 threads", two))
    rows.append((f"`TrackingVectorEnv(N={big})`, direct, every core", vector(big, "direct", None, s)))
    # at RotorPy's 100 Hz step: the rigid body with the flight gains, one plant step an environment step
    base100 = single("residual", s, RIGID_100HZ)
    rows.append(("`TrackingEnv`, residual, rigid body at 100 Hz (flight gains)", base100))
    big100 = vector(big, "residual", None, s, RIGID_100HZ)
    rows.append((f"`TrackingVectorEnv(N={big})`, residual, rigid body at 100 Hz, every core", big100))
    rp100 = rotorpy_sequential(100, s)
    rp1k = rotorpy_sequential(1000, s)
    rows.append(("RotorPy `Environment` + `SE3Control`, 100 Hz (sequential)", rp100))
    rows.append(("RotorPy `Environment` + `SE3Control`, 1 kHz (sequential)", rp1k))
    quoted100 = ROTORPY_BATCHED_CPU_FPS * 0.01
    rows.append(("RotorPy 3 batched CPU, quoted 12 k frames/s at 100 Hz", quoted100))
    rows.append(("RotorPy 3 batched CPU, quoted 12 k frames/s at 1 kHz", ROTORPY_BATCHED_CPU_FPS * 1e-3))
    batched = rotorpy_batched(args.rotorpy_batched, s) if args.rotorpy_batched > 0 else None
    if batched is not None:
        rows.append(
            (f"RotorPy `simulate_batch`, {args.rotorpy_batched} drones, CPU, 100 Hz (measured: "
             f"{batched[0]:,.0f} frames/s)", batched[1])
        )  # fmt: skip
    print(f"load average after: {load()}\n")
    print("| What | vehicle-s per wall s | × single `TrackingEnv` | vehicle-s per CPU s |")
    print("|---|---:|---:|---:|")
    for name, value in rows:
        if value is None:
            print(f"| {name} | not installed | | |")
        else:
            cpu = f"{CPU[value]:,.1f}" if value in CPU else ""
            print(f"| {name} | {value:,.1f} | {value / base:,.1f} | {cpu} |")
    best = max(by_size.values())
    print()
    print(f"goal ≥ 100× single TrackingEnv: {best / base:,.0f}× (N={max(by_size, key=by_size.get)})")
    print(f"goal ≥ 20× RotorPy's quoted batched CPU figure: {best / quoted100:,.1f}× at its 100 Hz step, "
          f"{best / (ROTORPY_BATCHED_CPU_FPS * 1e-3):,.0f}× counted at 1 kHz")  # fmt: skip
    if batched is not None:
        print(f"  against RotorPy's batched CPU run measured here: {best / batched[1]:,.1f}×")
    print(f"  in frames (drone-steps) per second: {best / DT:,.0f} against 12,000 ({best / DT / 12_000:,.0f}×)")
    print(f"goal ≥ 1.8× on two threads: {two / one:.2f}× (N={big})")
    print(f"at RotorPy's 100 Hz step (rigid body, flight gains, N={big}): {big100 / base100:,.0f}× the single "
          f"TrackingEnv of the same configuration, {big100 / quoted100:,.1f}× RotorPy's quoted batched CPU figure")


if __name__ == "__main__":
    main()
