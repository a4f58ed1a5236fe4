import json
from pathlib import Path

import pytest

#: Reference cases (``tests/data/README.md``: an independent closed-form event-driven solver,
#: cross-checked against scipy and mpmath; see its "description").
REFERENCE = Path(__file__).resolve().parent / "data" / "cases.json"


@pytest.fixture(scope="session")
def reference_cases():
    """The reference cases by name."""
    return {c["name"]: c for c in json.loads(REFERENCE.read_text())["cases"]}


def pytest_collection_modifyitems(config, items):
    """The slow tests first (each group in its own order): on several workers a long test
    that starts near the end runs on alone while the other workers wait."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
