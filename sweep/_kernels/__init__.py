"""Pure numba kernels on floats, arrays and named tuples: no xarray, no matplotlib.

Submodules: ``record`` (the model record and the time grid the kernels take),
``regions`` (closed forms of one region), ``events`` (event location, the stick rule
and the transitions shared by both steppers), ``drive`` (the one driver), ``metrics``
(the event log to cycle metrics), ``grid`` (the parallel sweep kernel), ``steady``
(forced steady states and continuation chains).
"""
