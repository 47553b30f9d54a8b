"""The RotorPy flight study behind ``benches/flight.py``, one concern per module:

- :mod:`.matrix` — what is flown: vehicles, trajectories (incl. the figure-eight and min-snap builders), winds,
  sensing, controllers, the grids;
- :mod:`.fly` — flying one flight and many (processes, progress);
- :mod:`.verdicts` — issue 11's verdicts and the study's (issue 18), the losses;
- :mod:`.legacy_page` — issue 11's page (docs/FLIGHT.md, docs/FLIGHT_PEERS.md), byte for byte;
- :mod:`.page` — the study's page, its figures, the JSON records;
- :mod:`.cli` — the command line.

The stamping (machine, versions, commit, date, load) is the package's one helper, :mod:`nnftsmc.report.stamp`.
"""
