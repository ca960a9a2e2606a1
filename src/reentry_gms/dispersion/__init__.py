"""Monte Carlo dispersion of the aerodynamic and mass-property uncertainty.

``config`` (config/dispersions/*.yaml: distributions, sources, correlations; validation),
``sampling`` (seeded per-draw streams, Gaussian copula), ``run`` (chunks of draws through
``StabilityModel.analyze_batch``, in process or on Dask distributed), ``summary`` (percentiles,
probability of Level 3 or worse, rank-correlation sensitivity, summary.json, Parquet, figures).
Imports: the base modules, ``io``, ``stability`` and ``gms``; nothing from ``analysis``,
``advisory`` or ``commands``.
"""
