"""The RotorPy flight study: our NN-NFTSMC, built by default, against RotorPy's own ``SE3Control`` (issue 11)
and against the strongest peers — INDI, PX4's cascade, SE3Control default and tuned — under real sensing, winds
and agile trajectories (issue 18). A thin command line over the package ``benches/flight_study/`` (matrix, fly,
verdicts, page; the stamping is :mod:`nnftsmc.report.stamp`'s); the names below are re-exported for the tests
and for scripts that import this file.

    python benches/flight.py                       # issue 11's matrix: 108 flights, report in docs/FLIGHT.md
    python benches/flight.py --vehicles hummingbird --trajectories forward --winds gusty --rates 100 --jobs 1
    python benches/flight.py --json flights.json   # also the raw results
    python benches/flight.py --from-json flights.json --out FLIGHT.md   # the report again, nothing flown

    python benches/flight.py study --count                       # flights and time of the reduced and full grid
    python benches/flight.py study --jobs 2 --json docs/figures/flight_study.json   # the reduced grid
    python benches/flight.py study --grid full --jobs N --json FILE                  # the full grid
    python benches/flight.py study --from-json docs/figures/flight_study.json       # the page again
    python benches/flight.py figures --jobs 2 --json docs/figures/flight_figures.json   # the PNG figures

Exit status 0 when every verdict holds, 1 otherwise (the failing cells are printed); 2 for bad arguments.
What is flown: :mod:`flight_study.matrix`; the criteria: :mod:`flight_study.verdicts` and the pages' fixed text.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from flight_study.cli import main, parse_args, parser  # noqa: E402,F401
from flight_study.fly import Progress, assess_flight, fly, fly_all, fly_task  # noqa: E402,F401
from flight_study.legacy_page import ABOUT, render_report  # noqa: E402,F401
from flight_study.matrix import (  # noqa: E402,F401
    BASELINE,
    COMPLETION_BOUND,
    CONSTANT_WIND,
    DURATION,
    FULL_GRID,
    GUSTS,
    GUSTY_MEAN,
    LEGACY,
    OURS_PREFIX,
    RATES,
    REDUCED_GRID,
    STEP_DIRECTION,
    STEP_START,
    STUDIED,
    TRAJECTORIES,
    TRANSIENT,
    VEHICLES,
    WINDS,
    GustyWind,
    TurbulentWind,
    Vehicle,
    build_environment,
    canonical_controller,
    controller_names,
    make_controller,
    make_initial_state,
    make_trajectory,
    make_wind,
)
from flight_study.page import read_json, render_study, write_json  # noqa: E402,F401
from nnftsmc.report.stamp import machine  # noqa: E402,F401
from flight_study.verdicts import (  # noqa: E402,F401
    CONTROLLERS,
    RATIO_LIMIT,
    cell_of,
    describe_failure,
    flight_status,
    study_verdicts,
    summary,
    verdicts,
)

if __name__ == "__main__":
    sys.exit(main())
