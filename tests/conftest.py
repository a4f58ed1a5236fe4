import json
import os
from pathlib import Path

import pytest

# One BLAS thread in each test process (the workers, and the commands they start, which
# inherit it): the workers already take every core, and OpenBLAS's own threads on the
# output error's tall, narrow Jacobians cost more than they give (docs/benchmarks.md,
# "The test suite").  Set here, before any worker starts and imports numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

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
