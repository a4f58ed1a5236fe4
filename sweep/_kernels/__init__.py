"""Pure numba kernels on floats, arrays and named tuples: no xarray, no matplotlib.

Submodules: ``record`` (the model record and the time grid the kernels take),
``regions`` (closed forms of one region), ``events`` (event location, the stick rule
and the transitions shared by both steppers), ``sampled`` (a force given as samples),
``drive`` (the one driver), ``metrics`` (the event log to cycle metrics), ``batch``
(the parallel loop over a block of cases), ``steady`` (forced steady states and
continuation chains), ``monodromy`` (the stroboscopic map and its exact Jacobian) and
``corrector`` (the corrector of the pseudo-arclength continuation).
"""
