"""The ``sweep`` console command's entry point: SIGINT and SIGTERM end it in one line
from its first moment, before the command line's modules and the libraries under them
load (``sweep.cli`` then sets the handlers a running command uses)."""

from .signals import end_at_once_on_signals


def command() -> None:
    end_at_once_on_signals("sweep")
    from .cli.commands import command as run

    run()
