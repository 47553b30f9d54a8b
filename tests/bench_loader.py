"""Loading a benchmark script of ``benches/`` as a module, for the tests that check it (one loader for all)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHES = Path(__file__).resolve().parent.parent / "benches"


def load_bench(filename: str) -> ModuleType:
    """``benches/<filename>`` run as the module ``nnftsmc_benches_<stem>`` (registered in ``sys.modules`` first:
    dataclasses look their module up while the file runs)."""
    spec = importlib.util.spec_from_file_location(f"nnftsmc_benches_{Path(filename).stem}", BENCHES / filename)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module
