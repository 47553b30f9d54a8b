"""nnftsmc — adaptive neural-network nonsingular fast terminal sliding mode control (NN-NFTSMC) for quadrotors.

A Rust core (plants, controllers, the closed loop, metrics) with the paper's scenarios, plots and a CLI on top.
"""

from __future__ import annotations

from . import scenarios
from ._nnftsmc import ParameterError, QuadrotorParams, __version__

__all__ = [
    "ParameterError",
    "QuadrotorParams",
    "__version__",
    "scenarios",
]
