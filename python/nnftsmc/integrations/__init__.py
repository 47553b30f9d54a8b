"""Bridges to the libraries users already fly with. Each module needs its own optional extra and imports
nothing heavy until it is imported itself:

- :mod:`nnftsmc.integrations.rotorpy` — any of our controllers as a RotorPy controller (``pip install
  'nnftsmc[rotorpy]'``): fly RotorPy's vehicles, aerodynamics and wind with the NN-NFTSMC;
- :mod:`nnftsmc.integrations.gym` — a gymnasium environment for trajectory tracking on our plants, with a
  residual mode on top of the NN-NFTSMC (``nnftsmc[gym]``);
- :mod:`nnftsmc.integrations.dask` — Monte Carlo and parameter sweeps on a ``dask.distributed`` cluster
  (``nnftsmc[dask]``; ``python -m nnftsmc.integrations.dask --scheduler ADDRESS`` on the command line).

Exporting results and sweeps to pandas, xarray, CSV and Parquet is :mod:`nnftsmc.export`.
See ``docs/ECOSYSTEM.md`` for an example of each.
"""
