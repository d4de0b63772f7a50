"""Studies over obstacles, robots, controllers and scenarios on Dask: ``python -m cosim sweep``.

One module per concern:

- :mod:`cosim.sweep.spec`: the factors, the spec (TOML, JSON or flags), the grid
  and Latin-hypercube designs, the cases.
- :mod:`cosim.sweep.case`: a case (its inputs and key) and its result row.
- :mod:`cosim.sweep.task`: one case on a worker (the co-simulation task).
- :mod:`cosim.sweep.runner`: the Dask cluster, the code and FMU on it, the loop
  over the cases with time limits and one retry.
- :mod:`cosim.sweep.store`: the results on disk (append-only JSONL, CSV, atomic).
- :mod:`cosim.sweep.figures`: the success map and the clearance margins.
- :mod:`cosim.sweep.study`: a study from its spec to its results and summary.
"""
