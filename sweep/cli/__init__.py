"""The ``sweep`` command: a thin shell over the Python API (``commands``: one function per
sub-command; ``progress``: the progress bar)."""

from .commands import main

__all__ = ["main"]
