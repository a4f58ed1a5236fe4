"""Forced motion: steady states and frequency responses (``response``), periodic orbits
by shooting with their Floquet multipliers (``orbits``), branches of them by
pseudo-arclength continuation (``arclength``, ``branches``) and curves of their special
points in two parameters (``curves``, ``bifurcation``)."""
