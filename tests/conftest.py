"""Shared fixtures."""
import numba
import pytest


@pytest.fixture(scope="module")
def one_thread():
    """Small models: numba threads only add overhead (and stall on a loaded machine). Use with
    ``pytestmark = pytest.mark.usefixtures("one_thread")``."""
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)
