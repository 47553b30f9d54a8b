"""`nnftsmc reproduce` and `nnftsmc simulate` end to end on a short horizon: figures and tables written; the
plotting functions on their own."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from pathlib import Path

import pytest

import nnftsmc
from nnftsmc import cli, plotting, report

PNG = b"\x89PNG\r\n\x1a\n"


def read_csv(path: Path):
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_reproduce_writes_figures_and_tables(tmp_path: Path) -> None:
    out = io.StringIO()
    err = io.StringIO()
    sys_stderr, sys.stderr = sys.stderr, err
    try:
        code = cli.main(["reproduce", "--out", str(tmp_path), "--duration", "0.5"], out=out)
    finally:
        sys.stderr = sys_stderr
    assert code == 0
    names = nnftsmc.controllers()
    for n in (1, 2, 3):
        for kind in plotting.FIGURES:
            png = tmp_path / f"sim{n}_{kind}.png"
            assert png.read_bytes()[:8] == PNG, png
    rows = read_csv(tmp_path / "metrics.csv")
    assert [(r["scenario"], r["controller"]) for r in rows] == [(f"paper{n}", c) for n in (1, 2, 3) for c in names]
    assert all(float(r["duration"]) == pytest.approx(0.5) for r in rows)
    assert {"rmse_x", "rmse_norm", "effort_U", "chattering_tau_psi", "status"} <= set(rows[0])
    page = (tmp_path / "REPRODUCTION.md").read_text(encoding="utf-8")
    assert all(f"](sim{n}_{kind}.png)" in page for n in (1, 2, 3) for kind in plotting.FIGURES)
    md = (tmp_path / "metrics.md").read_text(encoding="utf-8")
    assert md.count("| paper") == 3 * len(names) and "RMSE ‖e‖" in md
    assert "metrics.md" in out.getvalue()
    # the progress bar went to stderr: one line per run when stderr is not a terminal (each simulation ×
    # controller on both plants, the NN ablation per simulation, the Lyapunov run, the continuous variant's
    # section)
    progress = err.getvalue().splitlines()
    runs = 2 * 3 * len(names) + 3 + 1 + report.continuous.runs((1, 2, 3))
    assert len(progress) == runs and progress[-1].startswith("[" + "#" * 28 + f"] {runs}/{runs}")


def test_reproduce_options(tmp_path: Path) -> None:
    name = nnftsmc.controllers()[-1]
    code = cli.main(["reproduce", "--out", str(tmp_path), "--sims", "2", "--controllers", name, "--duration-scale",
                     "0.005", "--no-figures", "--quiet", "--plant", "rigid-body"], out=io.StringIO())
    assert code == 0
    rows = read_csv(tmp_path / "metrics.csv")
    assert [(r["scenario"], r["controller"], r["plant"]) for r in rows] == [("paper2", name, "rigid-body")]
    assert float(rows[0]["duration"]) == pytest.approx(0.6)
    assert not list(tmp_path.glob("*.png"))
    assert cli.main(["reproduce", "--out", str(tmp_path), "--controllers", "magic", "--quiet"], out=io.StringIO()) == 2


def test_gains_file_changes_the_run(tmp_path: Path) -> None:
    name = nnftsmc.controllers()[0]
    key, value = next(iter(nnftsmc.default_gains(name).items()))
    scaled = [0.5 * v for v in value] if isinstance(value, list) else 0.5 * value
    gains = tmp_path / "gains.toml"
    gains.write_text(f'["{name}"]\n"{key}" = {scaled!r}\n')
    common = ["reproduce", "--sims", "3", "--controllers", name, "--duration", "1", "--no-figures", "--quiet"]
    assert cli.main(common + ["--out", str(tmp_path / "a")], out=io.StringIO()) == 0
    assert cli.main(common + ["--out", str(tmp_path / "b"), "--gains", str(gains)], out=io.StringIO()) == 0
    a, b = (read_csv(tmp_path / d / "metrics.csv")[0] for d in ("a", "b"))
    assert a["rmse_norm"] != b["rmse_norm"]
    gains.write_text('["no-such-controller"]\n"k" = 1.0\n')
    assert cli.main(common + ["--out", str(tmp_path / "c"), "--gains", str(gains)], out=io.StringIO()) == 2


def test_simulate_a_user_file(tmp_path: Path) -> None:
    path = tmp_path / "hover.toml"
    path.write_text('duration = 0.4\n[initial]\nposition = [0, 0, 1]\n[reference]\nz = 1.2\nyaw = 0.1\n')
    code = cli.main(["simulate", str(path), "--out", str(tmp_path / "o"), "--quiet"], out=io.StringIO())
    assert code == 0
    assert (tmp_path / "o" / "hover_position.png").read_bytes()[:8] == PNG
    assert len(read_csv(tmp_path / "o" / "metrics.csv")) == len(nnftsmc.controllers())
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = 0.4\nwhatever = 1\n")
    assert cli.main(["simulate", str(bad), "--quiet"], out=io.StringIO()) == 2


def test_the_installed_command_runs(tmp_path: Path) -> None:
    """The console script (as `pip install` made it) and `python -m nnftsmc`."""
    script = Path(sys.executable).with_name("nnftsmc")
    commands = [[sys.executable, "-m", "nnftsmc"]] + ([[str(script)]] if script.exists() else [])
    for command in commands:
        done = subprocess.run(command + ["controllers"], capture_output=True, text=True, check=True)
        assert nnftsmc.controllers()[0] in done.stdout
    done = subprocess.run(commands[-1] + ["reproduce", "--out", str(tmp_path), "--duration", "0.2", "--sims", "3"],
                          capture_output=True, text=True, check=True)
    assert (tmp_path / "metrics.md").exists() and (tmp_path / "sim3_errors.png").exists()
    n = len(nnftsmc.controllers())
    # both plants, the NN ablation, the Lyapunov run, the continuous variant's section
    runs = 2 * n + 1 + 1 + report.continuous.runs((3,))
    assert f"] {runs}/{runs} " in done.stderr  # the progress bar, on stderr


def test_plotting_on_its_own(tmp_path: Path) -> None:
    results = nnftsmc.simulate_all(3, duration=0.3)
    for kind, fn in plotting.FIGURES.items():
        fig = fn(results)
        assert fig.axes, kind
    one = plotting.plot_errors(results[0])
    assert len(one.axes) == 3
    paths = plotting.save_figures(results, tmp_path, kinds=["inputs"])
    assert [p.name for p in paths] == ["paper3_inputs.png"]
    with pytest.raises(ValueError, match="kinds"):
        plotting.save_figures(results, tmp_path, kinds=["spectrum"])
    with pytest.raises(ValueError, match="one scenario"):
        plotting.plot_position([results[0], nnftsmc.simulate(2, duration=0.1)])


def test_plots_take_the_reference_from_the_longest_run() -> None:
    diverged = nnftsmc.simulate(3, duration=0.5, envelope={"max_tracking_error": 0.01})
    assert diverged.status == "diverged" and diverged.divergence == "tracking-error" and len(diverged) < 500
    full = nnftsmc.simulate(3, nnftsmc.controllers()[-1], duration=0.5)
    fig = plotting.plot_position([diverged, full])
    reference = fig.axes[0].lines[0]
    assert reference.get_label() == "reference" and len(reference.get_xdata()) == len(full) == 500
    labels = [line.get_label() for line in fig.axes[0].lines]
    assert any("diverged at" in label for label in labels)
