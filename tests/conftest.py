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


@pytest.fixture(scope="module")
def client():
    """A Dask LocalCluster of two worker processes, one thread each (the default cluster's make-up
    on this 2-core machine), for the sweep and threshold tests."""
    from coupling.sweep import dask_client
    with dask_client(workers=2) as c:
        yield c
