"""The one stamping helper of the flight benches: what a run ran on (machine, versions, commit) and when."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

import nnftsmc

REPO = Path(__file__).resolve().parent.parent.parent


def utc_now() -> str:
    """The date a run is stamped with: ``YYYY-MM-DD HH:MM UTC``."""
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def version(package: str) -> str:
    """An installed package's version, ``"?"`` when it is not installed."""
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "?"


def commit() -> str:
    """The repository's commit (short), or "unknown" outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` says."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next((line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")), cpu)
    except OSError:
        pass
    return cpu


def machine_line() -> str:
    """One line for the benches that print rather than write a page: CPU, logical CPUs, Python, numpy."""
    return f"{cpu_model()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, numpy {np.__version__}"


def machine() -> Dict[str, Any]:
    """What the flights ran on and with."""
    return {
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "versions": {
            "nnftsmc": nnftsmc.__version__,
            "rotorpy": version("rotorpy"),
            "numpy": np.__version__,
            "scipy": version("scipy"),
        },
        "commit": commit(),
    }


def load_average() -> Any:
    """The 1, 5 and 15 min load averages (None where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def machine_lines(m: Dict[str, Any]) -> List[str]:
    """The pages' *Machine* and *Versions* lines of a :func:`machine` record."""
    v = m["versions"]
    return [
        f"- **Machine**: {m['platform']}, {m['cpu']}, {m['cpu_count']} CPUs (`os.cpu_count()`), Python {m['python']}.",
        f"- **Versions**: nnftsmc {v['nnftsmc']} (commit {m.get('commit', 'unknown')}), rotorpy {v['rotorpy']}, "
        f"numpy {v['numpy']}, scipy {v['scipy']}.",
    ]
