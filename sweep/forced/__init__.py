"""Forced motion: steady states and frequency responses (``response``), periodic orbits
by shooting with their Floquet multipliers (``orbits``), branches of them by
pseudo-arclength continuation (``arclength`` follows a branch from the parts in
``tracer``, ``steps`` and ``special_points``; ``branches`` builds the Dataset) and curves
of their special points in two parameters (``curves``, ``bifurcation``)."""
