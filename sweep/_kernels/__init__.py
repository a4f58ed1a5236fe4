"""Pure numba kernels on floats and arrays: no xarray, no matplotlib, no Python objects.

Submodules: ``regions`` (closed forms of one region), ``events`` (event location and
the transitions shared by every stepper), ``exact`` and ``rk4`` (the drivers),
``metrics`` (turning points to cycle metrics).
"""
