import os

import pytest

from tests.helpers import REAL_DATA

# a parallel run (pytest-xdist, `-n`) puts one test process on each core: each fit then
# simulates its tests on one thread, not two (two threads per process would oversubscribe the
# cores); the CLI tests' subprocesses inherit it
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("DAMPFIT_THREADS", "1")


@pytest.fixture
def real_data():
    if not REAL_DATA.is_dir():
        pytest.skip("../shared/real-data is absent")
    return REAL_DATA


def pytest_collection_modifyitems(config, items):
    """The slow tests first (a stable sort: the order within each kind is kept).  The suite
    runs on one process per core with work stealing; a long test that starts last keeps one
    core busy while the other has nothing left, so the long ones go first and the many short
    ones fill in at the end.  Each worker sorts the same collection the same way, as xdist
    requires."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
