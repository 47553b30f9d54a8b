"""The figures of docs/RELIABILITY.md §5 (long and large runs): how soon Ctrl-C stops each long call, how fast
the memory guard refuses, and what recording one hour at 1 kHz costs held, streamed or written to Parquet.

    python benches/long_runs.py [--times 10] [--skip-hour]

- **Interrupt latency**: each call is started ``--times`` times and sent SIGINT by a timer thread at times
  spread over 0.3–2 s into it (``nnftsmc tune`` and ``nnftsmc reproduce --no-figures``, through ``cli.main``,
  over 0.7–7 s); the figure is the time from ``os.kill`` to the ``KeyboardInterrupt`` reaching the caller (or
  ``cli.main`` returning 130). Median and maximum.
- **Guard**: wall time of the ``ParameterError`` for ``simulate(3, duration=1e7)`` and for a 400-run batch
  keeping trajectories with ``max_memory=10**9``.
- **One hour** of sim 3 at 1 kHz, each way of recording in a fresh process (and ten minutes to Parquet: the
  peak must not grow with the duration): wall time and peak RSS (``VmHWM`` on Linux, else ``ru_maxrss``).

Timings are wall clock: on a shared machine they include other work, so the load average is printed too.
"""

from __future__ import annotations

import argparse
import io
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from typing import Callable, List, Optional

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import nnftsmc
from nnftsmc import cli
from nnftsmc.integrations import sweep


def interrupted_after(delay: float, call: Callable[[], object]) -> Optional[float]:
    """Seconds from a SIGINT sent ``delay`` s into ``call`` to the ``KeyboardInterrupt`` (None: it finished)."""
    sent = {}

    def fire() -> None:
        sent["t"] = time.monotonic()
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(delay, fire)
    timer.start()
    try:
        result = call()
    except KeyboardInterrupt:
        return time.monotonic() - sent["t"]
    timer.join()
    if result == 130:  # cli.main caught it
        return time.monotonic() - sent["t"]
    return None


def cli_main(argv: List[str]) -> Callable[[], int]:
    def run() -> int:
        stderr, sys.stderr = sys.stderr, io.StringIO()
        try:
            return cli.main(argv, out=io.StringIO())
        finally:
            sys.stderr = stderr

    return run


def spread(lo: float, hi: float, n: int) -> List[float]:
    return [lo + (hi - lo) * k / max(n - 1, 1) for k in range(n)]


HOUR = {
    "metrics only (`sample_every=10**9`)": "nnftsmc.simulate(3, duration=3600.0, sample_every=10**9)",
    "every sample held (`simulate(3, duration=3600)`)": "nnftsmc.simulate(3, duration=3600.0)",
    "every sample streamed to a no-op callback": "nnftsmc.simulate(3, duration=3600.0, on_chunk=lambda c: None)",
    "every sample streamed to Parquet (`StreamWriter`)": (
        "w = export.StreamWriter(PATH)\nwith w:\n    nnftsmc.simulate(3, duration=3600.0, on_chunk=w)"
    ),
    "ten minutes streamed to Parquet": (
        "w = export.StreamWriter(PATH)\nwith w:\n    nnftsmc.simulate(3, duration=600.0, on_chunk=w)"
    ),
}

HOUR_SCRIPT = """
import os, resource, sys, time
import nnftsmc
from nnftsmc import export
PATH = sys.argv[1]
start = time.perf_counter()
{code}
elapsed = time.perf_counter() - start
size = os.path.getsize(PATH) / 1e6 if os.path.exists(PATH) else 0.0
try:  # VmHWM: ru_maxrss on Linux keeps the parent's peak across fork and exec
    peak = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM:")) / 1024
except OSError:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / (1 << 20 if sys.platform == "darwin" else 1024)
print(elapsed, peak, size)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--times", type=int, default=10, help="interrupts per call (default 10)")
    parser.add_argument("--skip-hour", action="store_true", help="leave out the one-hour recordings")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} ({os.cpu_count()} CPUs)\n")

    sc = nnftsmc.scenarios.paper(3)
    out = tempfile.mkdtemp(prefix="nnftsmc-long-runs-")
    calls = {
        "`simulate_batch([3] * 400)`": (0.3, 2.0, lambda: nnftsmc.simulate_batch([sc] * 400)),
        "`simulate(3, duration=3600, sample_every=1000)`": (
            0.3, 2.0, lambda: nnftsmc.simulate(sc, duration=3600.0, sample_every=1000)),
        "`simulate(3, duration=3600, on_chunk=...)`": (
            0.3, 2.0, lambda: nnftsmc.simulate(sc, duration=3600.0, on_chunk=lambda c: None)),
        "`integrations.sweep.run_jobs` of 200 jobs (local)": (
            0.3, 2.0, lambda: sweep.run_jobs([{"scenario": 3}] * 200)),
        "`nnftsmc tune`": (0.7, 7.0, cli_main(["tune", "--quiet"])),
        "`nnftsmc reproduce`": (0.7, 7.0, cli_main(
            ["reproduce", "--quiet", "--no-figures", "--out", out, "--report", os.path.join(out, "R.md")])),
    }
    print("| call | median | max |\n|---|--:|--:|")
    for name, (lo, hi, call) in calls.items():
        got = [interrupted_after(d, call) for d in spread(lo, hi, args.times)]
        lat = [x for x in got if x is not None]
        missed = len(got) - len(lat)
        note = f" ({missed} finished before the signal)" if missed else ""
        print(f"| {name}{note} | {statistics.median(lat) * 1e3:.0f} ms | {max(lat) * 1e3:.0f} ms |", flush=True)

    print("\n| refused | time |\n|---|--:|")
    for name, call in {
        "`simulate(3, duration=1e7)`": lambda: nnftsmc.simulate(3, duration=1e7),
        "`simulate_batch([3] * 400, keep='trajectories', max_memory=10**9)`": lambda: nnftsmc.simulate_batch(
            [3] * 400, keep="trajectories", max_memory=10**9),
    }.items():
        start = time.perf_counter()
        try:
            call()
        except nnftsmc.ParameterError:
            print(f"| {name} | {(time.perf_counter() - start) * 1e3:.1f} ms |")

    if args.skip_hour:
        return
    print("\n| recording one hour at 1 kHz | time | peak RSS |\n|---|--:|--:|")
    for name, code in HOUR.items():
        path = os.path.join(out, "hour.parquet")
        done = subprocess.run([sys.executable, "-c", HOUR_SCRIPT.format(code=code), path],
                              capture_output=True, text=True, check=True)
        elapsed, rss, size = (float(x) for x in done.stdout.split())
        file = f" ({size:.0f} MB file)" if size else ""
        print(f"| {name}{file} | {elapsed:.1f} s | {rss:,.0f} MB |", flush=True)
        if os.path.exists(path):
            os.remove(path)


if __name__ == "__main__":
    main()
