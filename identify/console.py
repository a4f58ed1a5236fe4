"""The ``identify`` console command's entry point: SIGINT and SIGTERM end it in one
line from its first moment, before the command line's modules and the libraries under
them load (``identify.cli`` then sets the handlers a running command uses)."""

from sweep.signals import end_at_once_on_signals


def command() -> None:
    end_at_once_on_signals("identify")
    from .cli import command as run

    run()
