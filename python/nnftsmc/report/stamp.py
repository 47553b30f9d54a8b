"""What a page or a benchmark ran on and when: the one stamping helper of the report and of ``benches/`` (machine,
versions, commit, date, load). A leaf: it imports nothing from its siblings.

Each page keeps its own line, built here: :func:`machine_summary` heads ``docs/REPRODUCTION.md``,
:func:`machine_line` the benches that print, :func:`platform_line` ``docs/FLIGHT_RIGID.md``, and
:func:`machine` / :func:`machine_lines` the RotorPy flight pages' record and its lines."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import numpy as np

from .. import _nnftsmc

#: Where :func:`commit` asks git by default: this package's own folder (a checkout's, or an install's, which has
#: none).
PACKAGE = Path(__file__).resolve().parent


def utc_now() -> str:
    """The date a run is stamped with: ``YYYY-MM-DD HH:MM UTC``."""
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def today() -> str:
    """Today's local date, ``YYYY-MM-DD``."""
    return datetime.date.today().isoformat()


def version(package: str) -> str:
    """An installed package's version, ``"?"`` when it is not installed."""
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "?"


def _git(args: List[str], where: Path, timeout: float) -> Optional[str]:
    try:
        done = subprocess.run(["git", *args], cwd=where, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def commit(
    where: Union[str, Path, None] = None, *, length: Optional[int] = None, mark_changes: bool = False,
    timeout: float = 10.0,
) -> Optional[str]:
    """The commit of the git checkout ``where`` lies in (default :data:`PACKAGE`), abbreviated to ``length``
    hex digits (git's own choice when None); with ``mark_changes``, ``+local changes`` after it when tracked
    files differ from it. None outside a checkout or without git."""
    where = PACKAGE if where is None else Path(where)
    head = _git(["rev-parse", "--short" if length is None else f"--short={length}", "HEAD"], where, timeout)
    if not head:
        return None
    if mark_changes and _git(["status", "--porcelain", "--untracked-files=no"], where, timeout):
        head += "+local changes"
    return head


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` says."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")), cpu)
    except OSError:
        pass
    return cpu


def load_average() -> Any:
    """The 1, 5 and 15 min load averages (None where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def machine_summary() -> str:
    """The reproduction page's machine: OS, CPUs, Python, numpy, matplotlib, nnftsmc and the commit (12 digits,
    marked when the checkout has local changes; left out outside one)."""
    try:
        import matplotlib

        mpl = matplotlib.__version__
    except ImportError:  # pragma: no cover
        mpl = "?"
    parts = [
        f"{platform.system()} {platform.release()} on {platform.machine()}",
        f"{os.cpu_count()} CPUs",
        f"Python {platform.python_version()}",
        f"numpy {np.__version__}",
        f"matplotlib {mpl}",
        f"nnftsmc {_nnftsmc.__version__}",
    ]
    head = commit(length=12, mark_changes=True, timeout=5.0)
    if head:
        parts.append(f"commit `{head}`")
    return ", ".join(parts)


def machine_line() -> str:
    """One line for the benches that print rather than write a page: CPU, logical CPUs, Python, numpy."""
    return f"{cpu_model()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, numpy {np.__version__}"


def platform_line() -> str:
    """The architecture and the interpreter, e.g. ``x86_64, CPython 3.11.7``."""
    return f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}"


def machine(where: Union[str, Path, None] = None) -> Dict[str, Any]:
    """What the RotorPy flights ran on and with; the commit is that of the checkout ``where`` lies in (the
    benches pass the repository's root), ``"unknown"`` outside one."""
    return {
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "versions": {
            "nnftsmc": _nnftsmc.__version__,
            "rotorpy": version("rotorpy"),
            "numpy": np.__version__,
            "scipy": version("scipy"),
        },
        "commit": commit(where) or "unknown",
    }


def machine_lines(m: Dict[str, Any]) -> List[str]:
    """The pages' *Machine* and *Versions* lines of a :func:`machine` record."""
    v = m["versions"]
    return [
        f"- **Machine**: {m['platform']}, {m['cpu']}, {m['cpu_count']} CPUs (`os.cpu_count()`), Python {m['python']}.",
        f"- **Versions**: nnftsmc {v['nnftsmc']} (commit {m.get('commit', 'unknown')}), rotorpy {v['rotorpy']}, "
        f"numpy {v['numpy']}, scipy {v['scipy']}.",
    ]
