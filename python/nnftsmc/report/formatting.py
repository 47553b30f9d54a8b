"""How the report writes numbers, statuses and links: a leaf that imports nothing from its siblings, so that
every section, the tables and the page can share it."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Tuple, Union


def number(v: Any, digits: int = 3) -> str:
    """A number to ``digits`` significant digits, ``–`` for NaN."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    if v == 0:
        return "0"
    a = abs(v)
    if 10**digits <= a < 1e6:
        return f"{v:.0f}"
    if 1e-2 <= a < 1e6:
        return f"{v:.{digits}g}"
    mantissa, exponent = f"{v:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def ratio(a: float, b: float) -> float:
    return a / b if b != 0.0 and math.isfinite(a) and math.isfinite(b) else math.nan


def seconds(v: float) -> str:
    """A duration [s], or ``never`` for ``inf``."""
    if isinstance(v, float) and math.isinf(v):
        return "never (within the segment)"
    return f"{number(v)} s"


def times(a: float, b: float) -> str:
    """``a/b`` as ``"N×"``."""
    return number(ratio(a, b), 2) + "×"


def status_cell(row: Mapping[str, Any]) -> str:
    if row["status"] == "completed":
        return "completed"
    return f"diverged at {row['diverged_at']:.2f} s ({row['divergence']})"


def relative_link(target: Union[str, Path], start: Path) -> str:
    """``target`` relative to the folder ``start`` (a page's), with forward slashes."""
    return Path(os.path.relpath(Path(target).resolve(), start.resolve())).as_posix()


#: ``(header, key, formatter)`` of a table's column.
Column = Tuple[str, str, Callable[[Any], str]]
