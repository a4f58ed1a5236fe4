import json
import sys
from pathlib import Path

import pytest

#: Reference cases (``tests/data/README.md``: an independent closed-form event-driven solver,
#: cross-checked against scipy and mpmath; see its "description").
REFERENCE = Path(__file__).resolve().parent / "data" / "cases.json"


@pytest.fixture(scope="session")
def reference_cases():
    """The reference cases by name."""
    return {c["name"]: c for c in json.loads(REFERENCE.read_text())["cases"]}

# The independent baselines (scipy with event restarts, naive RK4) live in scripts/ so
# that the benchmarks use the very same ones.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
