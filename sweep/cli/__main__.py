"""``python -m sweep.cli``: the ``sweep`` command."""

from .commands import command

command()
