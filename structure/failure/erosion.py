"""Element erosion of a large-deformation region: failed elements leave the model.

An element of a ``LargeDeformation`` region is eroded when it is cut through
(``through_thickness.py``: at some in-plane station every point of the stack through the
element's thickness has failed; a bending dent whose outer fibres fail keeps the element while
its mid-surface holds), a point having failed when

- the material's failed flag is set (``PlasticKinematic``: hist column 3; the point reached its
  failure strain and from then on carries only a compressive pressure), or
- its equivalent plastic strain reaches ``plastic_strain`` (any plastic model, e.g.
  Johnson-Cook, which has no failure term of its own: its points keep their stress until the
  element goes), when that is given.

For ``PlasticKinematic`` with a ``failure_size``, each point's failure strain is first
regularised by its element's in-plane size (``regularisation.py``, crack band).
checked by ``update()`` after each step (LS-DYNA-type erosion, Hallquist, LS-DYNA Theory Manual,
"element deletion"). On erosion:

- forces: the element is marked dead in the contributor (``LargeDeformation.kill``:
  ``alive[e] = 0``, stress zeroed, F reset to I so the material kernels see no increments)
  and skipped by the force kernels;
- mass: its row-sum lumped-mass share m_a^e = rho int N_a dV (the exact share the structure's
  lumped mass holds) leaves each of its nodes, so the structure's total mass falls by exactly
  rho V_e. A node left with no live element of any region gets mass exactly 0, inverse mass 0,
  ``free`` 0 and velocity 0: it is frozen where it is and takes no further part in the
  dynamics (nor in the kinetic energy);
- energy: the kinetic energy the removed mass carried, sum_a m_a^e |v_a|^2 / 2 (so the
  structure's kinetic energy drops by exactly that), is added to ``kinetic_loss`` and the
  element's internal work (stored + dissipated, ``LargeDeformation.energy`` stops counting it)
  to ``internal_loss`` [J] (issue 5 energy balance: erosion loss = kinetic_loss +
  internal_loss). Both reach the structure's ``energies()["dissipated_J"]``: the kinetic part
  through ``Structure.remove_mass`` (removed_kinetic_J), the internal part as a registered
  energy loss (``Structure.add_energy_loss``, losses_J), so kinetic_J + internal_J +
  dissipated_J = external_work_J still holds across an erosion;
- contact: ``surface(name)`` returns the faces of surface group ``name`` less those of eroded
  elements (owners from ``Structure.surface_parents``); ``exposed_faces()`` the faces of live elements that an eroded neighbour uncovered
  (oriented out of the live element; Hex2: split into 4 sub-quads like ``Structure.surface``),
  ``surface(name, include_exposed=True)`` both.

Mass changes go through ``Structure.remove_mass`` / ``freeze_nodes``. Register ``update`` as
an after-step hook (``structure.add_after_step(erosion.update)``, or ``attach=True``) to erode
during stepping without calling it yourself. Units: SI.
"""
from __future__ import annotations

import numpy as np

from meshes.target import HEX_FACES

from ..materials.polycarbonate import FAILED, FAILURE_STRAIN
from . import regularisation
from .through_thickness import stations

FAILED_COLUMN = {"PlasticKinematic": FAILED}


class Erosion:
    """Erosion of the elements of ``contributor`` (a ``LargeDeformation``) of ``structure``."""

    def __init__(self, structure, contributor, plastic_strain: float | None = None,
                 attach: bool = False):
        if plastic_strain is not None and not plastic_strain > 0:
            raise ValueError(f"erosion.plastic_strain = {plastic_strain} (-): expected a "
                             "positive equivalent plastic strain (or None)")
        self.structure, self.c = structure, contributor
        self.failed_column = FAILED_COLUMN.get(type(contributor.material).__name__)
        if plastic_strain is not None and contributor.plastic_strain_column is None:
            raise ValueError(f"erosion.plastic_strain: material "
                             f"{type(contributor.material).__name__} has no plastic strain")
        if self.failed_column is None and plastic_strain is None:
            raise ValueError(f"erosion: material {type(contributor.material).__name__} has no "
                             "failed flag, expected a plastic_strain criterion")
        self.plastic_strain = plastic_strain
        d = structure.disc
        b = d.region_basis(contributor.elements, vector=False)
        N = np.stack([np.asarray(b.basis[i][0]) for i in range(b.Nbfun)], axis=-1)  # (ne,nq,nn)
        rho = structure.materials[contributor.region].rho        # the density of M itself
        self.element_mass = rho * np.einsum("eqa,eq->ea", N, b.dx)
        self.stations = stations(b.X, np.asarray(b.global_coordinates()), b.dx.sum(axis=1))
        self.failure_strains = (None if self.failed_column is None else regularisation.apply(
            contributor, self.stations.in_plane_size, FAILURE_STRAIN))
        self.node_count = np.bincount(d.conn.ravel(), minlength=structure.n_nodes)
        self.kinetic_loss = 0.0
        self.internal_loss = 0.0
        self.dissipation_loss = 0.0
        self.eroded_mass = 0.0
        self.eroded: list[int] = []          # local element indices, in erosion order
        self.times: list[float] = []
        self.version = 0                     # +1 at every erosion (contact-surface caches)
        structure.add_energy_loss(lambda: self.internal_loss)
        if attach:
            structure.add_after_step(self.update)

    @property
    def removed_energy(self) -> float:
        """Energy the eroded elements took out [J]: kinetic_loss + internal_loss."""
        return self.kinetic_loss + self.internal_loss

    # -- criterion ----------------------------------------------------------------------
    def failed_points(self) -> np.ndarray:
        """(ne, nq) whether each point has failed (see the module docstring)."""
        c = self.c
        failed = np.zeros(c.w.shape, dtype=bool)
        if self.failed_column is not None:
            failed |= c.hist[:, self.failed_column].reshape(c.w.shape) > 0.5
        if self.plastic_strain is not None:
            failed |= c.hist[:, c.plastic_strain_column].reshape(c.w.shape) >= self.plastic_strain
        return failed

    def failing(self) -> np.ndarray:
        """Local indices of live elements cut through now."""
        return np.where(self.stations.cut(self.failed_points()) & (self.c.alive == 1))[0]

    def update(self, *_) -> np.ndarray:
        """Erode the elements that meet the criterion (call after each step, or register it:
        ``structure.add_after_step(erosion.update)``); returns their local indices."""
        idx = self.failing()
        if len(idx):
            self.erode(idx)
        return idx

    # -- erosion ------------------------------------------------------------------------
    def erode(self, local) -> None:
        """Remove elements (local indices into the region) from the model, see module doc."""
        c, s = self.c, self.structure
        local = np.unique(np.asarray(local, dtype=np.int64))
        local = local[c.alive[local] == 1]
        if not len(local):
            return
        wint = c.element_values(c.wint)[local]
        self.internal_loss += float(wint.sum())
        if c.dissipation_column is not None:
            self.dissipation_loss += float(
                c.element_values(c.hist[:, c.dissipation_column])[local].sum())
        self.kinetic_loss += s.remove_mass(c.conn[local], self.element_mass[local])
        self.eroded_mass += float(self.element_mass[local].sum())
        np.subtract.at(self.node_count, c.conn[local].ravel(), 1)
        c.kill(local)
        self.eroded += [int(e) for e in local]
        self.times += [float(s.time)] * len(local)
        self.version += 1
        nodes = np.unique(c.conn[local])
        orphan = nodes[self.node_count[nodes] == 0]
        if len(orphan):                    # round-off residue of the shares: exactly 0, frozen
            self.kinetic_loss += s.remove_mass(orphan, np.maximum(s.node_mass[orphan], 0.0))
            s.freeze_nodes(orphan)

    # -- contact surface ----------------------------------------------------------------
    def _owners(self, name):
        """Global element owning each face of ``structure.surface(name)``."""
        return self.structure.surface_parents(name)[1]

    def dead_global(self) -> np.ndarray:
        """Global indices of the eroded elements."""
        return self.c.elements[np.asarray(self.eroded, dtype=np.int64)]

    def surface(self, name: str, include_exposed: bool = False) -> np.ndarray:
        """Current faces (n, 4) of surface group ``name``: eroded elements' faces removed."""
        q = self.structure.surface(name)
        keep = ~np.isin(self._owners(name), self.dead_global())
        out = q[keep]
        if include_exposed:
            out = np.vstack([out, self.exposed_faces()])
        return out

    def exposed_faces(self) -> np.ndarray:
        """Faces of live elements uncovered by eroded neighbours, (n, 4), oriented out of
        the live element (Hex2: 4 sub-quads per face)."""
        s = self.structure
        hexes, table = s.mesh.hexes, s.disc.faces()
        dead = set(self.dead_global().tolist())
        quads, owners = [], []
        for e in dead:
            for f in HEX_FACES:
                for b, k in table[tuple(sorted(hexes[e][f]))]:
                    if b not in dead:            # b's own face: outward for b
                        quads.append(hexes[b][HEX_FACES[k]])
                        owners.append(b)
        if not quads:
            return np.zeros((0, 4), dtype=np.int64)
        quads, owners = np.array(quads), np.array(owners)
        if s.element == "hex1":
            return quads
        sub = s.disc.surface_quads(quads)
        own = np.tile(owners, 4)
        X = s.X
        nrm = np.cross(X[sub[:, 2]] - X[sub[:, 0]], X[sub[:, 3]] - X[sub[:, 1]])
        out = X[sub].mean(axis=1) - s.mesh.points[hexes[own]].mean(axis=1)
        flip = np.einsum("ij,ij->i", nrm, out) < 0
        sub[flip] = sub[flip][:, [0, 3, 2, 1]]
        return sub
