"""The co-simulation master: the loop that exchanges the FMU's commands and the model's
measurements on the communication grid, the heading hold and the events (:mod:`.master`), the
recorders of its signals (:mod:`.records`) and the solver's failure that ends a run (:mod:`.failure`).
It may import :mod:`cosim.fmi` and :mod:`cosim.plant`, nothing above them (analysis, experiments, sweep, bench, cli).
"""
