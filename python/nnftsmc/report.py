"""Metrics tables: every run's flat metrics as CSV, the headline ones as Markdown."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Dict, List, Sequence, Tuple, Union

from .simulation import SimulationResult

__all__ = ["rows", "write_csv", "write_markdown", "write_report", "markdown_table", "MARKDOWN_COLUMNS"]

#: ``(header, key, format)`` of the Markdown table; ``key`` indexes :meth:`SimulationResult.summary`.
MARKDOWN_COLUMNS = (
    ("RMSE x [m]", "rmse_x", "{:.4f}"),
    ("RMSE y [m]", "rmse_y", "{:.4f}"),
    ("RMSE z [m]", "rmse_z", "{:.4f}"),
    ("RMSE ‖e‖ [m]", "rmse_norm", "{:.4f}"),
    ("max ‖e‖ axis [m]", "max_error_max", "{:.3f}"),
    ("steady ‖e‖ [m]", "steady_state_rms_norm", "{:.2e}"),
    ("ITAE z [m s²]", "itae_z", "{:.3g}"),
    ("settling [s]", "settling_time", "{:.1f}"),
    ("overshoot [%]", "overshoot_max_percent", "{:.1f}"),
    ("∫U² [N² s]", "effort_U", "{:.4g}"),
    ("TV U [N/s]", "chattering_U", "{:.3g}"),
    ("TV τ [N m/s]", "chattering_tau", "{:.3g}"),
    ("HF share τ", "high_frequency_share_tau", "{:.3f}"),
    ("saturated [%]", "saturation_percent", "{:.1f}"),
)


def rows(results: Sequence[SimulationResult]) -> List[Dict[str, Any]]:
    """One flat dict per run (:meth:`SimulationResult.summary`) with a few derived columns: the largest
    per-axis maximum error, overshoot in percent (largest axis), the torque channels' summed chattering and
    largest high-frequency share, saturation in percent."""
    out = []
    for r in results:
        row = r.summary()
        row["max_error_max"] = max(row["max_error_x"], row["max_error_y"], row["max_error_z"])
        overshoot = [row[f"overshoot_{a}"] for a in "xyz"]
        row["overshoot_max_percent"] = math.nan if any(math.isnan(v) for v in overshoot) else 100.0 * max(overshoot)
        taus = ("tau_phi", "tau_theta", "tau_psi")
        row["chattering_tau"] = sum(row[f"chattering_{c}"] for c in taus)
        row["high_frequency_share_tau"] = max(row[f"high_frequency_share_{c}"] for c in taus)
        row["saturation_percent"] = 100.0 * row["saturation_fraction"]
        out.append(row)
    return out


def write_csv(table: Sequence[Dict[str, Any]], path: Union[str, Path]) -> Path:
    """Every column of ``table`` (the union of the rows' keys, in first-seen order)."""
    p = Path(path)
    fields: List[str] = []
    for row in table:
        fields.extend(k for k in row if k not in fields)
    with p.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for row in table:
            w.writerow({k: _csv_value(row.get(k, "")) for k in fields})
    return p


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return repr(v)
    return v


def _fmt(fmt: str, v: Any) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "–"
    return fmt.format(v)


def markdown_table(table: Sequence[Dict[str, Any]]) -> str:
    """The headline metrics as a Markdown table, one row per run."""
    header = ["scenario", "controller", "status"] + [h for h, _, _ in MARKDOWN_COLUMNS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in table:
        status = row["status"] if row["status"] == "completed" else f"diverged at {row['diverged_at']:.2f} s ({row['divergence']})"
        cells = [row["scenario"], row["controller"], status] + [_fmt(f, row[k]) for _, k, f in MARKDOWN_COLUMNS]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


#: What the Markdown table's columns mean.
LEGEND = (
    "Errors are `e = p − p_ref` against the scenario's raw reference; RMSE over the whole run, steady ‖e‖ "
    "is the RMS of ‖e‖ over the scenario's final window; settling is the last exit from the 2 cm band "
    "(meaningful for set-point scenarios); overshoot is the largest over set-point steps and axes; TV is "
    "the total variation of the command per second (chattering), summed over the three torques; HF share "
    "is the largest share of a torque's power above 5 Hz over the final window; `–` means not applicable or not "
    "measured.\n"
)


def write_markdown(table: Sequence[Dict[str, Any]], path: Union[str, Path], title: str = "Metrics") -> Path:
    """:func:`markdown_table` under a heading, with a legend of the columns."""
    p = Path(path)
    p.write_text(f"# {title}\n\n{LEGEND}\n{markdown_table(table)}", encoding="utf-8")
    return p


def write_report(
    sections: Sequence[Tuple[Any, Sequence[Dict[str, Any]], Sequence[Path]]],
    path: Union[str, Path],
    title: str,
    command: str,
) -> Path:
    """A Markdown page: per scenario its description, metrics rows and figures (linked relative to ``path``)."""
    p = Path(path)
    parts = [f"# {title}\n", f"Written by `{command}`.\n", LEGEND]
    for scenario, table, figures in sections:
        parts.append(f"## {scenario.name}\n")
        if scenario.description:
            parts.append(f"{scenario.description}.\n")
        parts.append(markdown_table(table))
        for fig in figures:
            rel = Path(fig).relative_to(p.parent) if Path(fig).is_relative_to(p.parent) else Path(fig)
            parts.append(f"![{Path(fig).stem}]({rel.as_posix()})\n")
    p.write_text("\n".join(parts), encoding="utf-8")
    return p
