"""RMS against state-estimate noise level on RotorPy (issue 18, item 2): now the flight study's noise figure,
``python benches/flight.py figures``; this script is kept as a name for it and forwards there.

The study's figure flies what this script flew — every controller, per vehicle, the slow circle at 100 Hz in
calm air, RMS of ‖x − x_d‖ after 2 s, under ``ekf-mocap``'s errors × k (k = 0 … 4) — with the study's own
choices: our laws designed for the unscaled ``ekf-mocap`` (this script's ``--design fixed``), the preset's own
seeds, and the speed figure beside it. It writes ``docs/figures/flight_noise.png`` and ``flight_speed.png``.

.. code-block:: text

    python benches/sensing.py [--vehicles hummingbird,crazyflie,...] [--controllers ...] [--levels 0,1,2,3,4]
                              [--jobs 2] [--out docs/figures] [any other option of `flight.py figures`]

``--levels`` is ``figures --noise-scales`` and ``--out`` is ``--outdir``; ``--rate``, ``--seed`` and
``--design`` are refused (the figure is the study's: 100 Hz, the preset's seeds, designed for ``ekf-mocap``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional, Sequence

sys.path.insert(0, str(Path(__file__).resolve().parent))
from flight_study.cli import figures_main  # noqa: E402

#: This script's options that are ``flight.py figures``' under another name.
RENAMED = {"--levels": "--noise-scales", "--out": "--outdir"}
#: Its options the study's figure has no counterpart of.
REFUSED = ("--rate", "--seed", "--design")


def figures_arguments(argv: Sequence[str]) -> List[str]:
    """``argv`` of this script as ``flight.py figures``' (``ValueError`` for an option it refuses)."""
    out = []
    for arg in argv:
        name, eq, value = arg.partition("=")
        if name in REFUSED:
            raise ValueError(f"{name} is not an option of the study's noise figure (100 Hz, the preset's seeds, "
                             "designed for ekf-mocap): see python benches/flight.py figures --help")
        out.append(RENAMED.get(name, name) + eq + value)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    try:
        args = figures_arguments(sys.argv[1:] if argv is None else argv)
    except ValueError as e:
        print(f"benches/sensing.py: {e}", file=sys.stderr)
        return 2
    print("benches/sensing.py: the noise sweep is the flight study's figure: python benches/flight.py figures "
          + " ".join(args), file=sys.stderr)
    return figures_main(args)


if __name__ == "__main__":
    sys.exit(main())
