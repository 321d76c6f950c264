"""Linear elasticity without the assembled matrix: K x of Hex2 regions, element by element.

For the linear-elastic regions of a Hex2 model the step's K (u + beta v) is computed as

    f_a = sum_e sum_q w_q sigma(x) dN_a/dX,   sigma = lam tr(eps) I + 2 mu eps,   eps = sym(grad x)

(the same quadrature as the assembled K, so the same numbers to round-off; Hughes 2000, "The
Finite Element Method", sec. 3.10 on element-by-element products), with the blocks and stages of
``column_pass`` (two matrix products per 32 elements, the points of an element side by side)
and the serial ``element_loop.scatter``. A 27-node element's 81 x 81 stiffness is 6 561
numbers; its matrix-free product reads its 81 displacements and its points' inverse Jacobians,
so the step no longer streams K's blocks from memory (measured on the [Zhou2019] laminate's
glass in benchmarks/bench_block_matvec.py). The assembled K of every region stays for the
stable step, the energy account and the analyses. ``MatrixFreeElastic.with_moduli`` takes any
(lam, mu) per element, e.g. the bulk (K, 0) and unit deviatoric (-2/3, 1) operators of
``linear_viscoelastic``. Units: SI.
"""
from __future__ import annotations

import numpy as np

from . import column_pass
from .assembly import lame_parameters
from .element_loop import chunk_count, scatter


class MatrixFreeElastic:
    """K x of the linear-elastic regions ``regions`` (name -> ``ElasticMaterial``) of a Hex2
    ``Discretization``: ``add_product(x, f)`` adds it into f (flat, 3 n_nodes). The elements
    are taken in groups that share a quadrature rule (``Discretization.rule_groups``)."""

    def __init__(self, disc, mesh, regions: dict):
        parts = [np.asarray(mesh.region(r)) for r in regions]
        lame = np.concatenate([np.tile(lame_parameters(m.E, m.nu), (len(el), 1))
                               for m, el in zip(regions.values(), parts)])
        self._set_up(disc, np.concatenate(parts), lame, list(regions))

    @classmethod
    def with_moduli(cls, disc, elements, lame, name: str) -> "MatrixFreeElastic":
        """The product of the elements ``elements`` with the Lame parameters ``lame`` (nel, 2)
        = (lam, mu) [Pa] per element (any pair, not only a material's), named ``name``."""
        self = cls.__new__(cls)
        self._set_up(disc, np.asarray(elements), np.asarray(lame, dtype=np.float64), [name])
        return self

    def _set_up(self, disc, elements, lame, names):
        self.regions = names
        self.groups = [self._group(disc, elements[g], lame[g]) for g in disc.rule_groups(elements)]

    @staticmethod
    def _group(disc, elements, lame):
        """(element data of ``column_pass.elastic_forces``, Lame parameters, alive, forces) of
        elements that share a rule."""
        b = disc.region_basis(elements, vector=False)
        Gm, Ms, w = column_pass.column_gradients(b)
        conn = np.ascontiguousarray(b.element_dofs.T)
        data = (conn, Gm, np.ascontiguousarray(Gm.T), Ms, w, int(b.X.shape[1]),
                column_pass.width(Ms.shape[2]))
        return data, np.ascontiguousarray(lame), np.ones(len(elements), dtype=np.uint8), \
            np.zeros((len(elements), 3, conn.shape[1]))

    def points(self) -> int:
        """The quadrature points of the regions (the padding columns not counted)."""
        return sum(int(np.count_nonzero(data[4])) for data, *_ in self.groups)

    def add_product(self, x, f) -> None:
        """f += K_regions x (x, f flat over the 3 n_nodes DOFs)."""
        for data, lame, alive, fe in self.groups:
            column_pass.elastic_forces(data, lame, x, fe, chunk_count(len(alive)))
            scatter(data[0], fe, alive, f)

    def add_pair_product(self, x, y, moduli, f) -> None:
        """f += K_a x + K_b y, two operators of these elements with the uniform Lame parameters
        ``moduli`` = (lam_a, mu_a, lam_b, mu_b) [Pa], in one pass (``elastic_pair_forces``)."""
        for data, _, alive, fe in self.groups:
            column_pass.elastic_pair_forces(data, moduli, x, y, fe, chunk_count(len(alive)))
            scatter(data[0], fe, alive, f)
