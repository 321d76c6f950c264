"""The step's stiffness product from the upper triangle of K's node blocks
(structure/stepping/node_blocks.py): K (u + beta v) to round-off, with many chunks and spills,
the same numbers at one thread and two, momentum and energy of the stepped K kept (it is the
symmetric K itself), and a K that is not symmetric kept whole."""
import numba
import numpy as np
import pytest
import scipy.sparse as sp

import meshes
from structure.stepping import node_blocks
from structure.stepping.node_blocks import NodeBlocks
from structure.targets import default_structure


@pytest.fixture(scope="module")
def tube():
    return default_structure(meshes.tube(length=0.2, n_circ=8, axial_size=0.05))   # Hex1, ties


def products(K, u, v, beta, threads):
    out = []
    n = numba.get_num_threads()
    try:
        for th in threads:
            numba.set_num_threads(min(th, numba.config.NUMBA_NUM_THREADS))
            y = np.full_like(u, np.nan)                 # every entry must be written
            NodeBlocks(K).product(u, v, beta, y)
            out.append(y)
    finally:
        numba.set_num_threads(n)
    return out


@pytest.mark.parametrize("chunk_blocks", [16384, 97])
def test_upper_triangle_product_is_k_times_x_at_any_thread_count(tube, monkeypatch, chunk_blocks):
    """One chunk (the default size on this small K) and many (97 blocks each, so that most
    transposed blocks spill into later chunks): K (u + beta v) to round-off, bit for bit the same
    on one thread and two."""
    monkeypatch.setattr(node_blocks, "CHUNK_BLOCKS", chunk_blocks)
    K = tube.K
    rng = np.random.default_rng(5)
    u, v = rng.standard_normal(K.shape[0]), rng.standard_normal(K.shape[0])
    nb = NodeBlocks(K)
    assert nb.symmetric and nb.n_blocks < 0.6 * K.tobsr(blocksize=(3, 3)).nnz / 9
    if chunk_blocks < 1000:
        assert len(nb.cuts) > 10 and len(nb.spill_rows) > 0
    one, two = products(K, u, v, 0.3, (1, 2))
    ref = K @ (u + 0.3 * v)
    assert np.abs(one - ref).max() <= 1e-12 * np.abs(ref).max()
    assert np.array_equal(one, two)


def test_free_tube_keeps_momentum_and_the_stored_energy(tube, monkeypatch):
    """On the free-free tube (ties included) the stepped K annihilates a translation and its
    forces sum to zero for any u (momentum), and it is symmetric, x.K y = y.K x (the energy
    balance): to round-off, with many chunks."""
    monkeypatch.setattr(node_blocks, "CHUNK_BLOCKS", 97)
    nb = NodeBlocks(tube.K)
    n = tube.K.shape[0]
    rng = np.random.default_rng(2)
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    kx, ky, kt = np.empty(n), np.empty(n), np.empty(n)
    nb.product(x, 0 * x, 0.0, kx)
    nb.product(y, 0 * y, 0.0, ky)
    nb.product(np.tile([0.3, -0.2, 0.7], n // 3), 0 * x, 0.0, kt)
    scale = np.abs(kx).max()
    assert abs(x @ ky - y @ kx) <= 1e-12 * scale * np.abs(y).sum()
    assert np.abs(kt).max() <= 1e-10 * scale
    assert np.abs(kx.reshape(-1, 3).sum(axis=0)).max() <= 1e-10 * scale


def test_a_k_that_is_not_symmetric_keeps_all_its_blocks():
    rng = np.random.default_rng(1)
    K = sp.random(30, 30, density=0.3, random_state=4, format="csr") + sp.eye(30)
    nb = NodeBlocks(K)
    assert not nb.symmetric
    u, v = rng.standard_normal(30), rng.standard_normal(30)
    y = np.empty(30)
    nb.product(u, v, 0.5, y)
    assert np.allclose(y, K @ (u + 0.5 * v), rtol=1e-13, atol=1e-13)


def test_an_empty_k_gives_zero():
    K = sp.csr_matrix((12, 12))
    nb = NodeBlocks(K)
    y = np.full(12, np.nan)
    nb.product(np.ones(12), np.ones(12), 0.0, y)
    assert nb.n_blocks == 0 and np.array_equal(y, np.zeros(12))
