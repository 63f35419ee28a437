import pytest

from tests.helpers import REAL_DATA


@pytest.fixture
def real_data():
    if not REAL_DATA.is_dir():
        pytest.skip("../shared/real-data is absent")
    return REAL_DATA
