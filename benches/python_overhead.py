"""What Python adds to a run (docs/PERFORMANCE.md, "Python at the core's speed"): the CPU time of
``nnftsmc.simulate(3)`` (every step recorded into the 19 arrays and the result built) against the Rust
``sim::run`` of the same run (the ``stepcost sim3`` example: NN-NFTSMC on the paper plant, samples discarded),
and of ``nnftsmc.simulate_batch`` against the core's ``batch::run_parallel`` (``stepcost batch``), per run.

    cargo build --release -p nnftsmc-benches --example stepcost
    python benches/python_overhead.py [--rounds 7] [--runs 3] [--batch 8]

The two sides alternate within one process, round after round, so both see the same machine load; each round
times ``--runs`` runs of each. CPU time, not wall: the Rust side is the child's (``RUSAGE_CHILDREN``) with the
example's set-up (the same command with 0 runs) subtracted, the Python side this process's (every thread,
``time.process_time``). Prints the median per run of each side and the ratio of the medians.
``STEPCOST=path`` selects another build of the example.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, List

import nnftsmc


def _child_cpu(cmd: List[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _own_cpu(work: Callable[[], None]) -> float:
    start = time.process_time()
    work()
    return time.process_time() - start


def main(argv: List[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--runs", type=int, default=3, help="runs of each side per round")
    ap.add_argument("--batch", type=int, default=8, help="runs of the batch comparison per round (one thread)")
    args = ap.parse_args(argv)
    root = Path(__file__).resolve().parent.parent
    target = Path(os.environ.get("CARGO_TARGET_DIR", root / "target"))
    stepcost = os.environ.get("STEPCOST", str(target / "release" / "examples" / "stepcost"))
    if not os.path.exists(stepcost):
        print(f"{stepcost}: build it first: cargo build --release -p nnftsmc-benches --example stepcost", file=sys.stderr)
        return 2

    def simulate() -> None:
        for _ in range(args.runs):
            r = nnftsmc.simulate(3)
            del r  # its arrays' buffer goes back for the next run, as in any loop over runs

    def batch() -> None:
        nnftsmc.simulate_batch([3] * args.batch, threads=1)

    simulate(), batch()  # warm: imports, the scenario, the buffer pool
    rust, py, rust_b, py_b = [], [], [], []
    for _ in range(args.rounds):
        setup = _child_cpu([stepcost, "sim3", "0"])
        rust.append((_child_cpu([stepcost, "sim3", str(args.runs)]) - setup) / args.runs)
        py.append(_own_cpu(simulate) / args.runs)
        setup_b = _child_cpu([stepcost, "batch", "0", "1"])
        rust_b.append((_child_cpu([stepcost, "batch", str(args.batch), "1"]) - setup_b) / args.batch)
        py_b.append(_own_cpu(batch) / args.batch)
    med = statistics.median
    print(f"load average {os.getloadavg()[0]:.2f}; {args.rounds} rounds, medians of CPU time per run of sim 3 at 1 kHz")
    print(f"simulate(3)          {1e3 * med(py):7.1f} ms   sim::run           {1e3 * med(rust):7.1f} ms   ratio {med(py) / med(rust):.3f}")
    print(f"simulate_batch, 1 t  {1e3 * med(py_b):7.1f} ms   batch::run_parallel {1e3 * med(rust_b):6.1f} ms   ratio {med(py_b) / med(rust_b):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
