"""Long and large runs (docs/RELIABILITY.md §5): a run that would not fit in memory fails before it allocates,
naming the parameter; an allocation that still fails is a ``MemoryError``, never an abort; Ctrl-C stops
``simulate`` and ``simulate_batch`` and leaves the interpreter usable; batches report progress; long flights
stream their samples in chunks instead of holding them.

The interrupt and ``ulimit`` tests run in a subprocess (a signal, a lowered address-space limit); their timing
bounds are generous on purpose (the machines are shared): the latency measured on the project's VM is in
docs/RELIABILITY.md."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import nnftsmc
from nnftsmc import cli, export
from nnftsmc.integrations import sweep

SAMPLE_BYTES = 473  # t, thrust, saturated and 19 (n, 3) arrays of simulate, in float64


def run_python(code: str, timeout: float = 120.0) -> dict:
    """Runs ``code`` in a fresh interpreter (one BLAS thread: a smaller address space) and returns the JSON
    it printed last."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env.pop("NNFTSMC_MAX_MEMORY", None)
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout, env=env
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


# --- the memory guard -----------------------------------------------------------------------------------------


def test_a_flight_that_would_not_fit_fails_fast_naming_duration() -> None:
    start = time.perf_counter()
    with pytest.raises(nnftsmc.ParameterError) as info:
        nnftsmc.simulate(3, duration=1e7, max_memory=10**9)  # the typo: 10^10 samples
    assert time.perf_counter() - start < 1.0  # nothing was allocated, let alone filled
    e = info.value
    assert e.parameter == "duration"
    message = str(e)
    for part in ("10000000000 samples", "4.73 TB", "memory limit of 1.00 GB (set by max_memory=)",
                 "sample_every=4731 fits", "on_chunk"):
        assert part in message, message
    # the advice holds: 100 s at 1 kHz take 47.3 MB; within 10 MB, sample_every=5 fits
    with pytest.raises(nnftsmc.ParameterError, match="sample_every=5 fits"):
        nnftsmc.simulate(3, duration=100.0, max_memory=10**7)
    assert len(nnftsmc.simulate(3, duration=100.0, sample_every=5, max_memory=10**7)) == 20_000
    # the default limit says where it comes from and how to change it
    with pytest.raises(nnftsmc.ParameterError, match=r"half the memory .* max_memory= or NNFTSMC_MAX_MEMORY"):
        nnftsmc.simulate(3, duration=1e7)


def test_a_batch_that_would_not_fit_fails_fast_naming_keep() -> None:
    start = time.perf_counter()
    with pytest.raises(nnftsmc.ParameterError) as info:
        nnftsmc.simulate_batch([3] * 400, keep="trajectories", max_memory=10**9)  # 6.4 GB of samples
    assert time.perf_counter() - start < 1.0
    assert info.value.parameter == "keep"
    assert "keeping the trajectories of 400 runs" in str(info.value) and "keep='metrics'" in str(info.value)
    # metrics only fit easily
    assert len(nnftsmc.simulate_batch([3] * 400, duration=0.05, max_memory=10**9)) == 400


def test_a_streamed_flight_is_guarded_by_its_chunks() -> None:
    with pytest.raises(nnftsmc.ParameterError) as info:
        nnftsmc.simulate(3, on_chunk=lambda c: None, chunk_size=10_000, max_memory=10**6)
    assert info.value.parameter == "chunk_size"
    # 1e7 s would not fit whole, but streamed in small chunks it could start (not flown here: 3 hours)
    assert nnftsmc.simulate(3, duration=1.0, on_chunk=lambda c: None, chunk_size=100, max_memory=10**6).completed


def test_the_limit_comes_from_max_memory_then_the_environment_then_the_machine(monkeypatch) -> None:
    monkeypatch.delenv("NNFTSMC_MAX_MEMORY", raising=False)
    machine = nnftsmc.memory_limit()
    assert machine > 0
    assert nnftsmc.memory_limit(12345) == 12345
    monkeypatch.setenv("NNFTSMC_MAX_MEMORY", "30_000_000")
    assert nnftsmc.memory_limit() == 30_000_000
    with pytest.raises(nnftsmc.ParameterError, match="NNFTSMC_MAX_MEMORY") as info:
        nnftsmc.simulate(3)  # 80 000 samples: 37.8 MB
    assert info.value.parameter == "duration"
    assert len(nnftsmc.simulate(3, max_memory=40_000_000)) == 80_000
    monkeypatch.setenv("NNFTSMC_MAX_MEMORY", "lots")
    with pytest.raises(nnftsmc.ParameterError, match="NNFTSMC_MAX_MEMORY") as info:
        nnftsmc.memory_limit()
    assert info.value.parameter == "max_memory"


@pytest.mark.parametrize("bad", [-1, 1.5, "1GB", 2**70, [1]])
def test_bad_limits_are_named(bad) -> None:
    for call in (lambda: nnftsmc.simulate(3, max_memory=bad), lambda: nnftsmc.simulate_batch(3, max_memory=bad),
                 lambda: nnftsmc.memory_limit(bad)):
        with pytest.raises(nnftsmc.ParameterError) as info:
            call()
        assert info.value.parameter == "max_memory"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_under_an_address_space_limit_the_guard_refuses_and_a_failed_allocation_is_a_memory_error() -> None:
    out = run_python("""
        import json, os, resource
        import nnftsmc
        pages = int(open("/proc/self/statm").read().split()[0])
        limit = pages * os.sysconf("SC_PAGE_SIZE") + (3 << 29)  # what is mapped now, plus 1.5 GiB
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))

        def outcome(call):
            try:
                call()
                return "ran"
            except MemoryError:
                return "MemoryError"
            except nnftsmc.ParameterError as e:
                return "ParameterError: " + e.parameter

        out = {"limit": limit, "default": nnftsmc.memory_limit()}
        out["guard"] = outcome(lambda: nnftsmc.simulate(3, duration=20_000.0))  # 9.5 GB, the default limit
        # the guard lifted: the reservation itself fails
        out["simulate"] = outcome(lambda: nnftsmc.simulate(3, duration=20_000.0, max_memory=2**60))
        out["batch"] = outcome(lambda: nnftsmc.simulate_batch([3] * 400, keep="trajectories", max_memory=2**60))
        out["after"] = nnftsmc.simulate(3, duration=2.0).status
        print(json.dumps(out))
    """)
    assert out["default"] <= out["limit"] // 2
    assert out["guard"] == "ParameterError: duration"
    assert out["simulate"] == "MemoryError" and out["batch"] == "MemoryError"
    assert out["after"] == "completed"


# --- interrupts -------------------------------------------------------------------------------------------------


def test_ctrl_c_stops_a_long_batch_and_a_long_flight_and_the_interpreter_goes_on() -> None:
    out = run_python("""
        import json, os, signal, threading, time
        import nnftsmc

        # Python's own Ctrl-C handling, whatever this process inherited (a background job of a non-interactive
        # shell starts with SIGINT ignored, and Python then installs no handler)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        controller = nnftsmc.Controller("nn-nftsmc")  # objects the user holds through the interrupt
        scenario = nnftsmc.scenarios.paper(3)

        def interrupted_after(delay, call):
            sent = {}
            def fire():
                sent["t"] = time.monotonic()
                os.kill(os.getpid(), signal.SIGINT)
            threading.Timer(delay, fire).start()
            try:
                call()
            except KeyboardInterrupt:
                return time.monotonic() - sent["t"]
            return None

        out = {
            # 400 sim-3 runs: 17 s uninterrupted on the project's 2-vCPU VM; one hour of flight: 4-8 s
            "batch": interrupted_after(0.5, lambda: nnftsmc.simulate_batch([scenario] * 400)),
            "flight": interrupted_after(0.5, lambda: nnftsmc.simulate(scenario, duration=3600.0, sample_every=1000)),
            "streamed": interrupted_after(
                0.5, lambda: nnftsmc.simulate(scenario, duration=3600.0, on_chunk=lambda c: None, chunk_size=10_000)),
        }
        state = {"position": [0, 0, 1], "velocity": [0, 0, 0], "attitude": [0, 0, 0], "attitude_rate": [0, 0, 0]}
        thrust, _ = controller.update(0.0, state, {"position": [0.5, 0, 1]})
        out["after"] = [nnftsmc.simulate(scenario, duration=1.0).status, thrust > 0,
                        len(nnftsmc.simulate_batch([scenario] * 4, duration=1.0))]
        print(json.dumps(out))
    """)
    for name in ("batch", "flight", "streamed"):
        assert out[name] is not None, f"{name}: not interrupted"
        assert out[name] < 2.0, out  # measured: about 0.02 s (docs/RELIABILITY.md)
    assert out["after"] == ["completed", True, 4]


def test_the_cli_exits_130_on_ctrl_c(monkeypatch, capsys) -> None:
    def interrupted(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_tune", interrupted)
    assert cli.main(["tune", "--quiet"]) == 130
    assert "nnftsmc: interrupted" in capsys.readouterr().err


# --- progress ---------------------------------------------------------------------------------------------------


def test_a_batch_reports_its_progress_and_ends_at_the_total() -> None:
    calls = []
    result = nnftsmc.simulate_batch([3] * 40, duration=5.0, on_progress=lambda done, total: calls.append((done, total)))
    assert len(result) == 40
    assert calls and calls[-1] == (40, 40)
    assert all(total == 40 for _, total in calls)
    done = [d for d, _ in calls]
    assert done == sorted(set(done))  # increasing, each count once


def test_an_exception_in_the_progress_callback_stops_the_batch() -> None:
    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop

    start = time.perf_counter()
    with pytest.raises(Stop):
        nnftsmc.simulate_batch([3] * 400, on_progress=stop)
    assert time.perf_counter() - start < 5.0  # the 400 runs take 17 s here
    with pytest.raises(nnftsmc.ParameterError) as info:
        nnftsmc.simulate_batch(3, on_progress="bar")
    assert info.value.parameter == "on_progress"


def test_a_local_sweep_reports_progress_over_all_its_batches() -> None:
    jobs = sweep.grid_jobs({"scenario": 3}, dt=[1e-3, 2e-3], duration=[0.5, 1.0])  # four batches
    calls = []
    records = sweep.run_jobs(jobs, on_progress=lambda done, total: calls.append((done, total)))
    assert len(records) == 4
    assert calls[-1] == (4, 4) and all(t == 4 for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_the_cli_progress_bar_takes_batch_progress() -> None:
    import io

    stream = io.StringIO()
    bar = cli.Progress(1, stream=stream)
    nnftsmc.simulate_batch([3] * 3, duration=0.5, on_progress=bar.runs)
    assert stream.getvalue().splitlines()[-1].startswith("[" + "#" * 28 + "] 3/3")


# --- streamed flights -------------------------------------------------------------------------------------------


def test_streamed_chunks_are_the_samples_of_the_whole_run() -> None:
    whole = nnftsmc.simulate(3, duration=10.0, sample_every=3)
    chunks = []
    streamed = nnftsmc.simulate(3, duration=10.0, sample_every=3, on_chunk=chunks.append, chunk_size=1000)
    assert [len(c["t"]) for c in chunks] == [1000, 1000, 1000, 334]
    assert len(streamed) == 0 and streamed.steps == whole.steps
    assert streamed.metrics["rmse_norm"] == whole.metrics["rmse_norm"]
    for name in (*nnftsmc.SimulationResult._ARRAYS, *whole.diagnostics):
        got = np.concatenate([c[name] for c in chunks])
        want = whole.diagnostics[name] if name in whole.diagnostics else getattr(whole, name)
        assert np.array_equal(got, want), name


def test_an_exception_in_the_chunk_callback_stops_the_flight() -> None:
    seen = []

    def fail(chunk):
        seen.append(len(chunk["t"]))
        raise RuntimeError("disk full")

    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="disk full"):
        nnftsmc.simulate(3, duration=3600.0, on_chunk=fail, chunk_size=1000)
    assert time.perf_counter() - start < 5.0 and seen == [1000]
    for bad, parameter in ((lambda: None, "chunk_size"), ("file.parquet", "on_chunk")):
        kwargs = {"on_chunk": bad, "chunk_size": 0} if parameter == "chunk_size" else {"on_chunk": bad}
        with pytest.raises(nnftsmc.ParameterError) as info:
            nnftsmc.simulate(3, **kwargs)
        assert info.value.parameter == parameter


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_a_stream_writer_writes_what_the_whole_run_holds(tmp_path, suffix) -> None:
    pd = pytest.importorskip("pandas")
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    path = tmp_path / f"flight{suffix}"
    with export.StreamWriter(path) as writer:
        nnftsmc.simulate(3, duration=5.0, on_chunk=writer, chunk_size=1234)
    assert writer.rows == 5000
    got = pd.read_parquet(path) if suffix == ".parquet" else pd.read_csv(path)
    want = nnftsmc.simulate(3, duration=5.0).to_pandas()
    assert list(got.columns) == ["t", *export.VARIABLES]
    np.testing.assert_array_equal(got["t"], want.index)
    np.testing.assert_array_equal(got[list(export.VARIABLES)].to_numpy(), want.to_numpy(dtype=float))
    with pytest.raises(ValueError, match="path"):
        export.StreamWriter(tmp_path / "flight.txt")
