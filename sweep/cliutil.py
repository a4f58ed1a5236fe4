"""What both commands share: a parser whose errors are one line, and option values that
are negative numbers in any notation."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence

#: A negative number in any notation argparse would take for an option (-1e-2, -.5e3).
_NEGATIVE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse's hook
        self.exit(2, f"{self.prog}: error: {message}\n")


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """``--v0 -1e-2`` as ``--v0=-1e-2``: argparse reads a token like -1e-2 as an option
    (it knows only -1 and -1.5 as numbers), so a negative number after an option that
    takes a value is joined to it."""
    out: list[str] = []
    for token in argv:
        if (out and _NEGATIVE.match(token) and out[-1].startswith("--")
                and "=" not in out[-1]):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out
