"""Side-by-side timings from Python: the Rust core against the same NN-NFTSMC + RK4 loop written plainly in NumPy
(below, in this file) and, when it is installed, RotorPy's closed loop. Prints each figure and the ratios.

    python benches/compare.py [--repeat 5] [--numpy-seconds 4] [--rotorpy-seconds 1] [--batch-runs 16]

What is timed (medians of ``--repeat`` runs, one process; single-thread figures by this process's CPU time, which
is the wall time on an idle machine and leaves out other work on a shared one — ``--wall`` for wall clock; the
batch by wall clock, since its point is the use of more cores):

- ``nnftsmc.simulate(3)``: the seed's sim 3 (80 s at 1 kHz, NN-NFTSMC on the paper plant), result arrays
  and metrics included;
- the NumPy loop: the cascade (eq. 7–10), both NN-NFTSMC loops (surface eq. 15, TANH-NTD observer eq. 28,
  RBF network and adaptive laws eq. 29–36, the control law eq. 35), the attitude-command differentiator and
  the paper plant with RK4, one step at a time on arrays of three channels, for the first
  ``--numpy-seconds`` of sim 3; its positions are checked against the core's (they agree to round-off), and
  its per-step time is scaled to the 80 000 steps of sim 3. The reference and disturbance signals are
  precomputed for it by the core, so its figure leaves out their cost (in its favour);
- ``Controller.update`` called from Python, per call (state and reference as dicts of tuples);
- RotorPy (``Environment.run``: its SE(3) controller and multirotor, ``sim_rate`` 1 kHz), per step;
- ``nnftsmc.simulate_batch`` of ``--batch-runs`` sim-3 runs (mass errors spread over ±25 %), metrics only,
  on 1 thread and on 2.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from typing import Callable, Dict, Tuple

os.environ.setdefault("MPLBACKEND", "Agg")
# numpy's BLAS threads would spin beside the timed loops; nothing here uses BLAS
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import nnftsmc
from nnftsmc import _nnftsmc
from nnftsmc.report.stamp import machine_line

DT = 1e-3
SIM3_STEPS = 80_000


#: The clock of single-thread figures: this process's CPU time, which on an idle machine is the wall time and
#: on a shared one leaves out the time other work took the core (``--wall`` switches to wall-clock time).
clock = time.process_time


def median_time(fn: Callable[[], object], repeat: int, timer: Callable[[], float] = None) -> float:
    """Median time of ``fn()`` by ``timer`` (default ``clock``), the result kept alive until the clock has
    stopped (freeing it is not part of producing it)."""
    timer = timer or clock
    times = []
    for _ in range(repeat):
        t0 = timer()
        result = fn()
        times.append(timer() - t0)
        del result
    return statistics.median(times)


# ----------------------------------------------------------------------------------------------------------
# The NumPy loop: the library's equations, written plainly (vectors of three channels, one step at a time).
# ----------------------------------------------------------------------------------------------------------


def tanh_law(r: float, a1: float, a2: float, b1: float, b2: float, eps: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``−R² [a1 tanh(b1 ε) + a2 tanh(b2 z / R)]`` (the TANH-NTD law)."""
    return -r * r * (a1 * np.tanh(b1 * eps) + a2 * np.tanh(b2 * z / r))


class TrackingDifferentiator:
    def __init__(self, g: Dict[str, float]) -> None:
        self.g = g
        self.started = False
        self.z1 = np.zeros(3)
        self.z2 = np.zeros(3)
        self.z2_dot = np.zeros(3)

    def step(self, v: np.ndarray, dt: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.started:
            self.z1, self.z2, self.z2_dot, self.started = v.copy(), np.zeros(3), np.zeros(3), True
            return self.z1, self.z2, self.z2_dot
        g = self.g
        self.z2_dot = tanh_law(g["r"], g["a1"], g["a2"], g["b1"], g["b2"], self.z1 - v, self.z2)
        self.z2 = self.z2 + self.z2_dot * dt
        self.z1 = self.z1 + self.z2 * dt
        return self.z1, self.z2, self.z2_dot


class NnLoop:
    """One NN-NFTSMC loop (eq. 35) with its observer, network and adaptive gain."""

    def __init__(self, gains: Dict[str, object], prefix: str, neurons: int = 5) -> None:
        g = lambda k: gains[f"{prefix}.{k}"]  # noqa: E731
        self.alpha, self.beta = np.array(g("alpha")), np.array(g("beta"))
        self.gamma1, self.gamma2 = float(g("gamma1")), float(g("gamma2"))
        self.k1 = np.array(g("k1"))
        self.obs = {k: float(g(f"observer.{k}")) for k in ("r", "a1", "a2", "b1", "b2")}
        self.lr = float(g("rbf.learning_rate"))
        self.width = float(g("rbf.width"))
        self.spans = (float(g("rbf.error_span")), float(g("rbf.rate_span")))
        self.eta_rate, self.eta0 = float(g("eta.rate")), float(g("eta.initial"))
        self.xi = np.linspace(-1.0, 1.0, neurons)[:, None]
        self.weights = np.zeros((neurons, 3))
        self.eta = np.full(3, self.eta0)
        self.v_hat = np.zeros(3)
        self.d_hat = np.zeros(3)
        self.started = False
        self.last_model = np.zeros(3)

    def step(self, e, ed, rate, ref_acc, model_acc, applied, dt):
        # surface (eq. 15) and the terms of its derivative
        pe = np.abs(e) ** (self.gamma1 - 1.0)
        pd = np.abs(ed) ** (self.gamma2 - 1.0)
        sig = np.divide(ed, pd, out=np.zeros(3), where=pd > 0)
        s = e + self.alpha * pe * e + self.beta * pd * ed
        rate_gain = self.beta * self.gamma2 * pd
        equivalent_term = (1.0 + self.alpha * self.gamma1 * pe) * sig / (self.beta * self.gamma2)
        # TANH-NTD observer (eq. 28)
        if not self.started:
            self.v_hat, self.started = rate.copy(), True
        else:
            o = self.obs
            d_dot = tanh_law(o["r"], o["a1"], o["a2"], o["b1"], o["b2"], self.v_hat - rate, self.d_hat)
            self.v_hat = self.v_hat + (self.last_model + applied + self.d_hat) * dt
            self.d_hat = self.d_hat + d_dot * dt
        # RBF basis at [e/E, ė/Ė] (eq. 29), adaptive laws (eq. 36)
        u, w = e / self.spans[0], ed / self.spans[1]
        h = np.exp(-((u - self.xi) ** 2 + (w - self.xi) ** 2) / self.width**2)
        if dt > 0:
            self.weights = self.weights + dt * self.lr * h * (rate_gain * s)
            self.eta = np.maximum(self.eta + dt * self.eta_rate * np.sum(self.beta * np.abs(s) * pd), 0.0)
        d_nn = np.sum(self.weights * h, axis=0)
        eq = -(model_acc + d_nn + self.d_hat - ref_acc + equivalent_term)
        sw = -(self.k1 * s + self.eta * np.sign(s))
        self.last_model = model_acc + d_nn
        return eq + sw


class NumpyNnNftsmc:
    """The cascade (eq. 7–10) with NN-NFTSMC in both loops."""

    def __init__(self, p: Dict[str, object], gains: Dict[str, object]) -> None:
        self.m, self.g = float(p["mass"]), float(p["gravity"])
        self.J = np.array(p["inertia"])
        self.drag = np.array(p["translational_drag"]) / self.m
        self.kfa, self.klin = np.array(p["angular_drag_quadratic"]), np.array(p["angular_drag_linear"])
        self.tan_tilt, self.min_lift = math.tan(float(gains["max_tilt"])), float(gains["min_lift"])
        self.position = NnLoop(gains, "position")
        self.attitude = NnLoop(gains, "attitude")
        self.filter = TrackingDifferentiator({k: float(gains[f"attitude_filter.{k}"]) for k in ("r", "a1", "a2", "b1", "b2")})
        self.last_t = None
        self.last_thrust = 0.0
        self.applied_attitude = np.zeros(3)

    def update(self, t, pos, vel, att, att_rate, r_pos, r_vel, r_acc, yaw, yaw_rate, yaw_acc):
        dt = t - self.last_t if self.last_t is not None and t > self.last_t else 0.0
        self.last_t = t
        if dt > 0:
            sf, cf, st, ct, sp, cp = np.sin(att[0]), np.cos(att[0]), np.sin(att[1]), np.cos(att[1]), np.sin(att[2]), np.cos(att[2])
            a = self.last_thrust / self.m
            applied = np.array([(cf * st * cp + sf * sp) * a, (cf * st * sp - sf * cp) * a, cf * ct * a - self.g])
        else:
            applied = np.zeros(3)
        v = self.position.step(pos - r_pos, vel - r_vel, vel, r_acc, -self.drag * vel, applied, dt)
        # thrust and commanded angles (eq. 9–10) after the lift floor and the tilt limit
        lift = max(v[2] + self.g, self.min_lift * self.g)
        vx, vy = v[0], v[1]
        horizontal, max_h = math.hypot(vx, vy), lift * self.tan_tilt
        if horizontal > max_h:
            vx, vy = vx * max_h / horizontal, vy * max_h / horizontal
        norm = math.sqrt(vx * vx + vy * vy + lift * lift)
        sy, cy = math.sin(yaw), math.cos(yaw)
        theta_d = math.atan((vx * cy + vy * sy) / lift)
        phi_d = math.asin(max(-1.0, min(1.0, (vx * sy - vy * cy) / norm)))
        thrust = self.m * norm
        self.last_thrust = thrust
        angle, rate, acc = self.filter.step(np.array([phi_d, theta_d, 0.0]), dt)
        error = att - np.array([angle[0], angle[1], yaw])
        if abs(error[2]) > math.pi:
            error[2] = math.atan2(math.sin(error[2]), math.cos(error[2]))
        gyro = -np.cross(att_rate, self.J * att_rate)
        friction = self.kfa * att_rate * np.abs(att_rate) + self.klin * att_rate
        tau_acc = self.attitude.step(
            error,
            att_rate - np.array([rate[0], rate[1], yaw_rate]),
            att_rate,
            np.array([acc[0], acc[1], yaw_acc]),
            (gyro - friction) / self.J,
            self.applied_attitude,
            dt,
        )
        self.applied_attitude = tau_acc
        return thrust, self.J * tau_acc


class NumpyEulerPlant:
    """The paper plant (SPEC §1.1) with RK4 under a zero-order hold."""

    def __init__(self, p: Dict[str, object]) -> None:
        self.m, self.g = float(p["mass"]), float(p["gravity"])
        I = np.array(p["inertia"])
        self.I = I
        self.kt = np.array(p["translational_drag"]) / self.m
        self.coupling = np.array([(I[1] - I[2]) / I[0], (I[2] - I[0]) / I[1], (I[0] - I[1]) / I[2]])
        self.kq = np.array(p["angular_drag_quadratic"]) / I
        self.kl = np.array(p["angular_drag_linear"]) / I
        self.jr = float(p["rotor_inertia"])
        self.b, self.d, self.l = float(p["thrust_coefficient"]), float(p["drag_coefficient"]), float(p["arm_length"])
        self.x = np.zeros(12)

    def f(self, x, a, ang, lin, omega_r):
        sf, cf, st, ct, sp, cp = np.sin(x[6]), np.cos(x[6]), np.sin(x[7]), np.cos(x[7]), np.sin(x[8]), np.cos(x[8])
        rates = x[9:12]
        dphi, dtheta, dpsi = rates
        acc = np.array([(cf * st * cp + sf * sp) * a, (cf * st * sp - sf * cp) * a, cf * ct * a - self.g]) - self.kt * x[3:6] + lin
        ang_acc = (
            self.coupling * np.array([dtheta * dpsi, dphi * dpsi, dphi * dtheta])
            - (self.kq * np.abs(rates) + self.kl) * rates
            + np.array([-self.jr / self.I[0] * omega_r * dtheta, self.jr / self.I[1] * omega_r * dphi, 0.0])
            + ang
        )
        return np.concatenate([x[3:6], acc, rates, ang_acc])

    def step(self, thrust, torque, lin, ang, dt):
        u = thrust / (4 * self.b)
        roll, pitch, yaw = torque[0] / (2 * self.l * self.b), torque[1] / (2 * self.l * self.b), torque[2] / (4 * self.d)
        w = np.sqrt(np.maximum([u - pitch - yaw, u - roll + yaw, u + pitch - yaw, u + roll + yaw], 0.0))
        omega_r = w[0] - w[1] + w[2] - w[3]
        a, ang = thrust / self.m, torque / self.I + ang
        x = self.x
        k1 = self.f(x, a, ang, lin, omega_r)
        k2 = self.f(x + 0.5 * dt * k1, a, ang, lin, omega_r)
        k3 = self.f(x + 0.5 * dt * k2, a, ang, lin, omega_r)
        k4 = self.f(x + dt * k3, a, ang, lin, omega_r)
        self.x = x + (k1 + 2 * (k2 + k3) + k4) * (dt / 6.0)


def numpy_sim3(steps: int) -> Tuple[np.ndarray, float]:
    """The NumPy loop over the first ``steps`` steps of sim 3; positions ``(steps, 3)`` and the seconds taken."""
    sc = nnftsmc.scenarios.paper(3)
    nominal = nnftsmc.QuadrotorParams.preset("A")
    true = nominal.with_uncertainty(sc.mass_error, sc.inertia_error)
    ctrl = NumpyNnNftsmc(nominal.to_dict(), nnftsmc.default_gains("nn-nftsmc"))
    plant = NumpyEulerPlant(true.to_dict())
    plant.x[0:3], plant.x[6:9] = sc.initial.position, sc.initial.attitude
    t = np.arange(steps) * DT
    ref = _nnftsmc.reference(sc.to_dict(), t)
    dist = _nnftsmc.disturbance(sc.to_dict(), t)
    assert dist["kind"] == "acceleration"
    positions = np.empty((steps, 3))
    t0 = clock()
    for k in range(steps):
        x = plant.x
        positions[k] = x[0:3]
        thrust, torque = ctrl.update(
            t[k], x[0:3], x[3:6], x[6:9], x[9:12],
            ref["position"][k], ref["velocity"][k], ref["acceleration"][k],
            ref["yaw"][k], ref["yaw_rate"][k], ref["yaw_acceleration"][k],
        )  # fmt: skip
        plant.step(thrust, torque, dist["linear"][k], dist["angular"][k], DT)
    return positions, clock() - t0


# ----------------------------------------------------------------------------------------------------------


def update_from_python(calls: int) -> float:
    """Seconds per ``Controller.update`` call, replaying the states of sim 3's first ``calls`` steps."""
    run = nnftsmc.simulate(3, duration=calls * DT)
    states = [
        {"position": tuple(run.position[k]), "velocity": tuple(run.velocity[k]),
         "attitude": tuple(run.attitude[k]), "attitude_rate": tuple(run.attitude_rate[k])}
        for k in range(len(run.t))
    ]  # fmt: skip
    sc = nnftsmc.scenarios.paper(3).to_dict()
    r = _nnftsmc.reference(sc, run.t)
    refs = [
        {"position": tuple(r["position"][k]), "velocity": tuple(r["velocity"][k]),
         "acceleration": tuple(r["acceleration"][k]), "yaw": float(r["yaw"][k])}
        for k in range(len(run.t))
    ]  # fmt: skip
    times = [float(x) for x in run.t]
    ctrl = nnftsmc.Controller("nn-nftsmc")
    update = ctrl.update
    t0 = clock()
    for k in range(len(times)):
        update(times[k], states[k], refs[k])
    return (clock() - t0) / len(times)


def rotorpy_per_step(seconds: float) -> float:
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    env = Environment(
        vehicle=Multirotor(quad_params),
        controller=SE3Control(quad_params),
        trajectory=ThreeDCircularTraj(radius=np.array([0.5, 0.5, 0.0])),
        sim_rate=int(round(1 / DT)),
    )
    t0 = clock()
    out = env.run(t_final=seconds, plot=False, animate_bool=False, verbose=False)
    return (clock() - t0) / len(out["time"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--numpy-seconds", type=float, default=4.0)
    ap.add_argument("--rotorpy-seconds", type=float, default=1.0)
    ap.add_argument("--batch-runs", type=int, default=16)
    ap.add_argument("--update-calls", type=int, default=20_000)
    ap.add_argument("--wall", action="store_true", help="time single-thread figures by wall clock, not CPU time")
    args = ap.parse_args()
    global clock
    if args.wall:
        clock = time.perf_counter
    print(f"machine: {machine_line()}; load average {os.getloadavg()[0]:.2f}")

    sim3 = median_time(lambda: nnftsmc.simulate(3), args.repeat)
    rust_step = sim3 / SIM3_STEPS
    print(f"nnftsmc.simulate(3), arrays included:        {sim3 * 1e3:9.1f} ms   ({rust_step * 1e6:.3f} µs/step)")

    steps = int(round(args.numpy_seconds / DT))
    np_positions, np_time = min((numpy_sim3(steps) for _ in range(max(1, args.repeat // 2))), key=lambda r: r[1])
    np_step = np_time / steps
    core = nnftsmc.simulate(3, duration=steps * DT).position
    drift = float(np.max(np.abs(np_positions - core)))
    print(
        f"NumPy loop, first {args.numpy_seconds:g} s of sim 3:          {np_step * 1e6:9.1f} µs/step "
        f"(80 s: {np_step * SIM3_STEPS:.1f} s; positions within {drift:.1e} m of the core's)"
    )

    upd = update_from_python(args.update_calls)
    print(f"Controller.update from Python:               {upd * 1e6:9.2f} µs/call")

    try:
        rp = rotorpy_per_step(args.rotorpy_seconds)
        print(f"RotorPy closed loop (SE3Control, 1 kHz):     {rp * 1e6:9.1f} µs/step")
    except ImportError:
        rp = None
        print("RotorPy: not installed (pip install rotorpy)")

    sc = nnftsmc.scenarios.paper(3)
    draws = [sc.replace(mass_error=-0.25 + 0.5 * i / max(1, args.batch_runs - 1)) for i in range(args.batch_runs)]
    one = two = None
    if args.batch_runs > 0:
        times = {1: [], 2: []}
        for _ in range(max(3, args.repeat)):
            for k in (1, 2):
                times[k].append(median_time(lambda: nnftsmc.simulate_batch(draws, threads=k), 1, time.perf_counter))
        one, two = statistics.median(times[1]), statistics.median(times[2])
        print(
            f"simulate_batch, {args.batch_runs} sim-3 runs (metrics only), wall clock:  1 thread {one:.3f} s, "
            f"2 threads {two:.3f} s (load average now {os.getloadavg()[0]:.2f})"
        )

    print("\nratios (higher = nnftsmc faster):")
    print(f"  NumPy loop / core, per closed-loop step:    {np_step / rust_step:8.0f}x   (target ≥ 100x)")
    if rp is not None:
        print(f"  RotorPy / core, per closed-loop step:       {rp / rust_step:8.0f}x")
    print(f"  whole sim 3 from Python:                    {sim3:8.3f} s   (target ≤ 0.1 s)")
    print(f"  Controller.update from Python:              {upd * 1e6:8.2f} µs  (target ≤ 2 µs)")
    if one is not None:
        print(f"  batch speed-up, 2 threads over 1:           {one / two:8.2f}x   (target ≥ 1.8x on 2 cores)")


if __name__ == "__main__":
    main()
