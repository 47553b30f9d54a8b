"""The network's study (`nnftsmc.nn_study`): the median's confidence interval, the study's scenarios, a tiny
paired study end to end, its heat map, and the report section `nnftsmc reproduce --quick` writes."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

import nnftsmc
from nnftsmc import cli, nn_study


def test_the_median_interval_is_the_binomial_order_statistics():
    # n = 100: ranks 40 and 61 (P(Bin(100, 1/2) < 40) = 0.018 ≤ 0.025 < P(< 41) = 0.028)
    v = np.arange(1.0, 101.0)
    m, lo, hi = nn_study.median_ci(v[::-1])
    assert (m, lo, hi) == (50.5, 40.0, 61.0)
    # n = 8: ranks 1 and 8 (P(Bin(8, 1/2) < 1) = 0.0039; < 2: 0.035 > 0.025)
    assert nn_study.median_ci(np.arange(8.0))[1:] == (0.0, 7.0)
    # too few values for a 95 % interval
    m, lo, hi = nn_study.median_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    assert m == 3.0 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(x) for x in nn_study.median_ci([]))


def test_every_kind_is_sim_3_with_its_uncertainty():
    assert set(nn_study.KINDS) == {"constant", "slow", "drag", "parasitic", "ground", "rotor loss", "payload"}
    for kind in nn_study.KINDS:
        sc = nn_study.scenario(kind)
        assert sc.duration == 80.0
        assert nn_study.describe(kind)
    assert nn_study.scenario("payload").to_dict()["uncertainty"]["payload"]["mass_fraction"] == 0.3
    assert nn_study.scenario("slow").to_dict()["disturbance"] == nnftsmc.scenarios.paper(3).to_dict()["disturbance"]
    with pytest.raises(ValueError, match="kind"):
        nn_study.scenario("wind")


def test_a_tiny_study_pairs_its_runs_and_draws_a_heat_map():
    s = nn_study.run(
        runs=6, kinds=("payload",), scales=(1.0, 1.0 / 16.0), noises=("none",), rates=(), rate_kinds=(),
        designs=("input ẋ (measured rate)",), design_kinds=("drag",), learning_rates=(40.0,),
        learning_scales=(1.0 / 32.0,), learning_kinds=("payload",), threads=2,
    )
    assert [c.coords for c in s.learning] == [{"kind": "payload", "observer": 1.0 / 32.0, "learning_rate": 40.0}]
    assert [c.coords for c in s.grid] == [
        {"kind": "payload", "observer": 1.0, "noise": "none"},
        {"kind": "payload", "observer": 1.0 / 16.0, "noise": "none"},
    ]
    for c in s.grid + s.designs + s.learning:
        assert c.runs == 6 and c.paired <= 6
        m, lo, hi = c.steady
        assert lo <= m <= hi and np.isfinite(c.itae[0])
        assert c.verdict in ("helps", "hurts", "no difference")
    # the same seeds give the same cell
    again = nn_study.run(runs=6, kinds=("payload",), scales=(1.0,), noises=("none",), rates=(), rate_kinds=(), designs=(),
                         design_kinds=(), learning_kinds=())
    assert again.grid[0].steady == s.grid[0].steady
    figs = nn_study.heat_maps(s)
    assert list(figs) == ["payload"]
    ax = figs["payload"].axes[0]
    assert len(ax.texts) == 2 and ax.get_xlabel().startswith("observer")


def test_reproduce_quick_writes_the_study_and_the_variant(tmp_path):
    out = io.StringIO()
    code = cli.main(
        ["reproduce", "--out", str(tmp_path), "--sims", "3", "--duration", "2", "--no-rigid-body", "--no-lyapunov",
         "--no-tune", "--quick", "--quiet"],
        out=out,
    )
    assert code == 0
    page = (tmp_path / "REPRODUCTION.md").read_text()
    assert "## What the network adds" in page and "A quick run" in page and "**Verdict.**" in page
    assert "The learning rate against the observer's bandwidth" in page
    assert "## A law that does not chatter: `nn-nftsmc-st`" in page
    for kind in nn_study.QUICK["kinds"]:
        assert (tmp_path / f"nn_study_{kind}.png").is_file()
        assert f"nn_study_{kind}.png" in page


def _verdict_of(below: np.ndarray) -> bool:
    """The exhaustive verdict "the interval lies below the threshold" of ratios below (True) or above it."""
    r = np.where(below, 0.5, 2.0)
    return nn_study.median_ci(r)[2] < 1.0


def test_the_sequential_design_errs_as_its_exact_rates_say():
    # brute force over independent seeds, each below the threshold with probability q: one verdict stopped at
    # its first decided stage (its P(true) and seeds), and how often a decided region is reached with the
    # exhaustive count on the other side (the union bound on any stopping stage's disagreement)
    rng = np.random.default_rng(7)
    stages = nn_study.STAGES
    bounds = nn_study.boundaries(stages)
    for q, trials in ((0.6, 3000), (0.5, 2000), (0.9, 1000)):
        wrong = said = seeds = first_wrong = 0
        for _ in range(trials):
            below = rng.random(stages[-1]) < q
            full = _verdict_of(below)
            verdict, used, stopped = full, stages[-1], False
            for n, up, low in bounds:
                b = int(below[:n].sum())
                if b >= up or b <= low:
                    wrong += (b >= up) != full
                    if not stopped:
                        verdict, used, stopped = b >= up, n, True
            first_wrong += verdict != full
            said += verdict
            seeds += used
        bound, p_true, e_seeds = nn_study.design_errors(q)
        assert first_wrong <= wrong
        assert abs(wrong / trials - bound) < 4 * math.sqrt(max(bound, 1e-3) / trials), (q, wrong / trials, bound)
        assert abs(said / trials - p_true) < 4 * math.sqrt(max(p_true * (1 - p_true), 1e-3) / trials), q
        assert abs(seeds / trials - e_seeds) < 0.05 * e_seeds, q
    # the design's advertised properties: rare disagreement, and far fewer seeds where the effect is clear
    assert max(nn_study.design_errors(q / 100)[0] for q in range(101)) < 0.02
    assert nn_study.design_errors(1.0)[2] == stages[0] and nn_study.design_errors(0.0)[2] == stages[0]


def test_a_stopped_cell_s_own_interval_says_what_was_decided():
    for n, up, low in nn_study.boundaries():
        for b, below in ((up, True), (low, False)):
            r = np.array([0.5] * b + [2.0] * (n - b))
            assert (nn_study.median_ci(r)[2] < 1.0) == below, (n, b)
            # helps (and material: every ratio below 1 is 0.5) has b on its side, hurts the other n - b: the cell
            # is decided when that count too is at a boundary (the boundaries need not be symmetric)
            other = n - b
            assert nn_study.decided(r, (n, up, low)) == (other >= up or other <= low), (n, b, up, low)
        if low + 1 < up:
            r = np.array([0.5] * (low + 1) + [2.0] * (n - low - 1))
            assert not nn_study.decided(r, (n, up, low))
    # a cell whose runs did not all pair is never stopped early
    n, up, low = nn_study.boundaries()[0]
    assert not nn_study.decided(np.full(n - 1, 0.5), (n, up, low))


def test_the_sequential_study_is_the_exhaustive_one_cut_where_each_cell_stopped():
    kw = dict(kinds=("payload",), scales=(1.0, 1.0 / 32.0), noises=(nn_study.DESIGN_NOISE,), rates=(), rate_kinds=(),
              designs=("tuned (Γ = 4, input [e, ė])", "Γ × 100"), design_kinds=("payload",), learning_rates=(4.0,),
              learning_scales=(1.0 / 32.0,), learning_kinds=("payload",), threads=2)
    seq = nn_study.run(runs=12, stages=(6, 12), **kw)
    full = nn_study.run(runs=12, **kw)
    # the tuned network at ×1/32 (with and without learning) is a grid, a design and a learning-rate cell,
    # flown once: the configurations are ×1 on and off, ×1/32 on and off, and the design Γ × 100
    assert full.configurations == 5 and full.flown == 5 * 12
    assert seq.flown <= full.flown
    for s, f in zip(seq.cells, full.cells):
        assert s.coords == f.coords and s.runs in (6, 12)
        if s.runs == 12:
            assert s.steady == f.steady and s.itae == f.itae
        else:
            cut = nn_study.run(runs=6, **kw)
            match = [c for c in cut.cells if c.coords == s.coords][0]
            assert s.steady == match.steady and s.paired == match.paired
    with pytest.raises(ValueError, match="stages"):
        nn_study.run(runs=12, stages=(12, 6), **kw)


def test_a_stop_request_ends_the_study_within_a_run():
    kw = dict(kinds=("payload",), scales=(1.0,), noises=("none",), rates=(), rate_kinds=(), designs=(),
              design_kinds=(), learning_kinds=(), threads=1)
    with pytest.raises(KeyboardInterrupt):
        nn_study.run(runs=6, stop=lambda: True, **kw)
    asked = []

    def later() -> bool:  # asked before the flight and then after each run: stop inside the Monte Carlo call
        asked.append(1)
        return len(asked) > 2

    with pytest.raises(KeyboardInterrupt):
        nn_study.run(runs=40, stop=later, **kw)
    assert len(asked) == 3


def test_the_report_states_the_design_and_what_it_flew():
    from nnftsmc.report import nn_contribution

    cell = lambda runs: nn_study.Cell(coords={"kind": "payload", "observer": 1.0, "noise": "none"}, runs=runs,  # noqa: E731
                                      paired=runs, diverged_on=0, diverged_off=0, steady=(0.9, 0.8, 0.95),
                                      itae=(0.9, 0.8, 0.95), steady_off_median=1e-3)
    study = nn_study.Study(runs=100, seed=0, kinds=["payload"], grid=[cell(10), cell(10), cell(100)],
                           stages=nn_study.STAGES, flown=240, configurations=6)
    text = nn_contribution._design(study)
    assert "2 cells stopped at 10 seeds" in text and "1 flew all 100" in text and "against 600" in text
    worst = max(nn_study.design_errors(q / 200)[0] for q in range(201))
    assert f"{worst:.2%}" in text
    assert nn_contribution._design(nn_study.Study(runs=8, seed=0, kinds=[], stages=(8,))) == ""


def test_each_set_of_draws_flies_its_own_rotation_of_the_seeds():
    assert nn_study.seed_offsets(["a", "b", "a", "c", "d"], 100) == {"a": 0, "b": 61, "c": 23, "d": 85}
    assert nn_study.seed_blocks(85, 10, 20, 100) == [(95, 5), (0, 5)]
    assert nn_study.seed_blocks(61, 0, 100, 100) == [(61, 39), (0, 61)]
    assert nn_study.seed_blocks(7, 3, 3, 12) == []
    for offset in range(12):  # whatever the rotation, its places 0 … runs − 1 are every seed once
        blocks = nn_study.seed_blocks(offset, 0, 12, 12)
        assert len(blocks) <= 2
        assert sorted(s + i for s, c in blocks for i in range(c)) == list(range(12))
    with pytest.raises(ValueError, match="first"):
        nn_study.seed_blocks(0, 5, 3, 10)
    # two sets of draws (two noise levels): the second flies seeds 18, 19, … (⌊0.618 · 30⌋ = 18); a stopped cell
    # of the first set is the exhaustive study of seeds 0 … 9, of the second that of seeds 18 … 27
    kw = dict(kinds=("rotor loss",), scales=(1.0 / 32.0,), rates=(), rate_kinds=(), designs=(), design_kinds=(),
              learning_kinds=(), threads=2)
    noises = ("none", nn_study.DESIGN_NOISE)
    seq = nn_study.run(runs=30, stages=(10, 30), noises=noises, **kw)
    stopped = [c for c in seq.cells if c.runs == 10]
    assert [c.coords["noise"] for c in stopped] == list(noises), "both cells decide at 10 seeds (every ratio below 0.95, or none)"
    first = nn_study.run(runs=10, noises=noises[:1], **kw).cells[0]
    rotated = nn_study.run(runs=10, seed=18, noises=noises[1:], **kw).cells[0]
    assert (stopped[0].steady, stopped[0].paired) == (first.steady, first.paired)
    assert (stopped[1].steady, stopped[1].paired) == (rotated.steady, rotated.paired)
    assert stopped[1].steady != nn_study.run(runs=10, noises=noises[1:], **kw).cells[0].steady


def test_a_replay_of_the_kept_runs_is_the_sequential_study():
    # benches/nn_study_replay.py judges other designs on the exhaustive study's runs: served from the kept runs,
    # nn_study.run must give exactly the cells it gives flying them
    from bench_loader import load_bench

    replay = load_bench("nn_study_replay.py")
    scope = dict(kinds=("payload",), scales=(1.0 / 32.0,), noises=("1 mm",), rates=(200,),
                 plants=("paper",), rate_kinds=("payload",), designs=("Γ × 10",), design_kinds=("payload",),
                 learning_rates=(40.0,), learning_scales=(1.0 / 32.0,), learning_kinds=("payload",), threads=2)
    kept = replay.capture(runs=8, **scope)
    flown = nn_study.run(runs=8, stages=(4, 8), **scope)
    # 5 configurations (the design Γ × 10 is the learning-rate cell's, its Γ = 0 the grid's), 8 seeds each
    assert len(kept) == flown.configurations == 5 and all(sorted(d) == list(range(8)) for d in kept.values())
    served, cpu = replay.replay(kept, runs=8, stages=(4, 8), **scope)
    assert [(c.coords, c.runs, c.steady, c.itae) for c in served.cells] == [(c.coords, c.runs, c.steady, c.itae) for c in flown.cells]
    assert served.flown == flown.flown and cpu > 0
    rows = replay.compare(kept, [("the same", 8, (4, 8), nn_study.DECIDE)], **scope)
    assert rows[0]["flown"] == 5 * 8 and rows[1]["flown"] == flown.flown
    # here only the cells stopped at 4 seeds differ from all 8: too few for an interval
    assert all(got[0] == "too few runs" for _, _, got in rows[1]["differ"])
