"""The explicit structural model: a TargetMesh with its operators and boundary conditions.

``Structure`` is assembled here once and stepped by its parts:

- set-up (this module): the materials of every region, the discretisation
  (``discretisation.Discretization``: Hex1 or Hex2 bases, the element checks), the row-sum
  lumped mass, the linear-elastic stiffness K of the elastic regions plus the ties and springs
  (``boundary.conditions``), the fixed DOFs (``free``, ``minv = free / mass``), the
  internal-force contributors (``add_contributor``: nonlinear regions, clamps) and selective
  mass scaling (``scale_mass``);
- the step (``stepping.explicit.ExplicitStepping``): M a + C v + f_int(u) = f_ext by velocity
  Verlet, ``step``/``predict``/``correct``, the stable step;
- the energy account and mass changes (``stepping.accounting.MassEnergyAccount``): from rest,
  kinetic_J + internal_J + dissipated_J = external_work_J;
- groups (``discretisation.surfaces.SurfaceGroups``) and read-outs
  (``analysis.readout.Readouts``: displacement, strain, reactions).

``build`` gives the regions whose material is not linear elastic a total-Lagrangian
``LargeDeformation`` contributor (``discretisation.large_deformation``). Units: SI.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .analysis.readout import Readouts
from .boundary.conditions import Rayleigh, spring_matrix, tie_matrix, tributary_area
from .discretisation.assembly import Discretization
from .discretisation.large_deformation import LargeDeformation, hypoelastic
from .discretisation.linear_viscoelastic import LinearViscoelastic
from .discretisation.matrix_free import MatrixFreeElastic
from .discretisation.surfaces import SurfaceGroups
from .materials.linear_elastic import ElasticMaterial, get_material
from .stepping.accounting import MassEnergyAccount
from .stepping.explicit import ExplicitStepping, ForceContributor
from .stepping.mass_scaling import SelectiveMassScaling
from .stepping.node_blocks import NodeBlocks
from .stepping.small_elements import in_plane_size, node_factors


class Structure(SurfaceGroups, ExplicitStepping, MassEnergyAccount, Readouts):
    """Explicit structural model of a TargetMesh.

    materials: region name -> ElasticMaterial, library name, or another material model with
    ``rho`` (such regions get mass only; their forces come from a contributor). fixed, ties,
    springs: boundary conditions (``boundary.conditions``); no boundary condition at all is a
    free-free structure. element: 'hex1' or 'hex2' (default: the mesh's suggestion).
    matrix_free: step the linear-elastic regions of a Hex2 model without their assembled K
    (default: on for Hex2; the same forces to round-off). thin_layers: regions of a Hex2 model
    meshed with one element through their thickness whose every operator (K, the nonlinear
    internal force, the stable step) takes the 3 x 3 x 2 rule of
    ``discretisation.thin_layer_rule`` instead of 3 x 3 x 3."""

    def __init__(self, mesh, materials: dict, fixed=(), ties=(), springs=(),
                 damping: Rayleigh | None = None, element: str | None = None,
                 safety: float = 0.9, matrix_free: bool | None = None, thin_layers=()):
        self.mesh = mesh
        self.element = element or mesh.info.get("element", "hex1")
        if not 0 < safety <= 1:
            raise ValueError(f"structure.safety = {safety}: expected 0 < safety <= 1")
        self.safety = safety
        self.damping = damping or Rayleigh()
        for r in materials:
            mesh.region(r)                               # raises for a missing group
        missing = [r for r in mesh.regions if r not in materials]
        if missing:
            raise ValueError(f"materials: no material for region(s) {missing}, expected one "
                             f"for each of {list(mesh.regions)}")
        self.materials = {r: get_material(m) for r, m in materials.items()}
        for r in thin_layers:
            if r not in materials:
                raise ValueError(f"structure.thin_layers: region '{r}' is not a region of the mesh, "
                                 f"expected one of {sorted(materials)}")
        thin = [np.asarray(mesh.region(r)) for r in thin_layers]
        self.disc = Discretization(mesh, self.element, np.concatenate(thin) if thin else ())
        self.n_nodes = self.disc.n_nodes
        self.X = self.disc.X
        K = self._assemble_regions()
        self.ties, self.springs = list(ties), list(springs)
        self.K = self._add_connections(K).tocsr()
        self.K.sort_indices()
        self._stepping_operators(self.element == "hex2" if matrix_free is None else matrix_free)
        self.fixed = list(fixed)
        self.free = self._free_dofs()
        self.mass = np.repeat(self.node_mass, 3)
        self.minv = self.free / self.mass
        self.contributors: list[ForceContributor] = []
        self._after_step, self._losses = [], []
        self.mass_scaling = None
        self.added_mass = 0.0        # kg, by scale_small_elements
        self.reset()

    # -- set-up -----------------------------------------------------------------------
    def _assemble_regions(self):
        """Lumped mass of every region (``node_mass``, ``mass_regions``) and the stiffness of
        the elastic ones (``K_regions``); returns their sum K."""
        d, n = self.disc, self.n_nodes
        self.K_regions, self.mass_regions = {}, {}
        mass = np.zeros(n)
        K = sp.csr_matrix((3 * n, 3 * n))
        for r, mat in self.materials.items():
            el = self.mesh.regions[r]
            self.mass_regions[r] = mr = d.lumped_mass(el, mat.rho)
            mass += mr
            if isinstance(mat, ElasticMaterial):
                self.K_regions[r] = Kr = d.stiffness(el, mat)
                K = K + Kr
        if not (mass > 0).all():
            i = int(np.argmin(mass))
            raise ValueError(f"lumped mass: node {i} has mass {mass[i]:.3g} kg, expected all "
                             "nodal masses positive (node outside every element?)")
        self.node_mass = mass
        self._node_mass0 = mass.copy()
        return K

    def _add_connections(self, K):
        """K plus the stiffness of the ties (``K_ties``) and springs (``K_springs``), added in
        that order; their force read-outs go to ``_readers`` (G, D of ``reaction``)."""
        n = self.n_nodes
        self.K_ties, self.K_springs, self._readers = {}, {}, {}
        h = np.cbrt(np.abs(self.mesh.hex_volumes()).mean())
        for t in self.ties:
            slave = self.surface_nodes(t.slave)
            area = tributary_area(self.X, self.surface(t.slave), n)
            Kt, G, D = tie_matrix(self.X, slave, area, self.surface(t.master), t, max_gap=h)
            self.K_ties[f"{t.slave}->{t.master}"] = Kt
            self._readers[f"{t.slave}->{t.master}"] = (G, D)
            K = K + Kt
        for s in self.springs:
            Ks, G, D = spring_matrix(self.X, self.surface_nodes(s.group), s)
            self.K_springs[s.group] = Ks
            self._readers[s.group] = (G, D)
            K = K + Ks
        return K

    def _stepping_operators(self, matrix_free: bool) -> None:
        """What the step multiplies: the elastic Hex2 regions matrix-free (``matrix_free``:
        ``discretisation.matrix_free``, None when off or none), the rest of K (the other
        regions, ties, springs) in 3 x 3 node blocks (``K_blocks``: ``stepping.node_blocks``, the
        upper triangle of a symmetric K); K itself stays whole."""
        mf = {r: m for r, m in self.materials.items()
              if matrix_free and self.element == "hex2" and isinstance(m, ElasticMaterial)}
        self.matrix_free = MatrixFreeElastic(self.disc, self.mesh, mf) if mf else None
        K = self.K
        if mf:
            K = sp.csr_matrix(self.K.shape)
            for part in ([Kr for r, Kr in self.K_regions.items() if r not in mf]
                         + list(self.K_ties.values()) + list(self.K_springs.values())):
                K = K + part
        self.K_blocks = NodeBlocks(K)

    def step_counts(self) -> dict:
        """What one step works through: ``dof`` (3 n_nodes), ``block`` (stored 3 x 3 blocks of
        the stepped K), ``matrix_free_point`` (quadrature points of the matrix-free elastic
        regions) and, per nonlinear contributor, its live and dead quadrature points under its
        material's class name (e.g. ``JohnsonCook``), or a contributor's own ``step_counts()``
        (the small-strain Prony region: its two products' points and ``branch_dof``)."""
        counts = {"dof": 3 * self.n_nodes, "block": self.K_blocks.n_blocks}
        if self.matrix_free is not None:
            counts["matrix_free_point"] = self.matrix_free.points()
        for c in self.contributors:
            if hasattr(c, "step_counts"):
                for key, n in c.step_counts().items():
                    counts[key] = counts.get(key, 0) + n
            elif hasattr(c, "material") and hasattr(c, "n_qp"):
                key = type(c.material).__name__
                counts[key] = counts.get(key, 0) + c.n_elements * c.n_qp
        return counts

    def _free_dofs(self) -> np.ndarray:
        """The DOF mask (3 n_nodes,): 0 on the components the ``fixed`` groups hold, else 1."""
        free = np.ones(3 * self.n_nodes)
        for f in self.fixed:
            nodes = self.surface_nodes(f.group)
            for c in f.components:
                free[3 * nodes + "xyz".index(c)] = 0.0
        return free

    def scale_small_elements(self, group: str, axis=(0.0, 0.0, 1.0)) -> float:
        """Mass scaling of the elements that touch surface group ``group`` and are smaller in
        plane than the smallest of the other elements (``stepping.small_elements``): their
        nodes' masses grow so that their in-plane step reaches that element's. Returns the mass
        added [kg] (also ``added_mass``)."""
        self._no_pending("scale_small_elements")
        h = in_plane_size(self.X, self.mesh.hexes, self.mesh.hex_volumes(), axis)
        touching = np.isin(self.disc.conn, self.surface_nodes(group)).any(axis=1)
        if touching.all() or not touching.any():
            return 0.0
        f = node_factors(self.disc.conn[touching], h[touching], float(h[~touching].min()), self.n_nodes)
        added = float(((f - 1.0) * self.node_mass).sum())
        self.node_mass = self.node_mass * f
        self._node_mass0 = self._node_mass0 * f
        self.mass = np.repeat(self.node_mass, 3)
        self._refresh_inverse_mass()
        self.added_mass += added
        self._dt_stable = None
        return added

    def _refresh_inverse_mass(self) -> None:
        """minv = free / mass after the mass or the free DOFs changed (0 where a node has none)."""
        live = self.mass > 0
        self.minv = np.where(live, self.free / np.where(live, self.mass, 1.0), 0.0)

    def add_contributor(self, c: ForceContributor):
        self.contributors.append(c)
        self._dt_stable = None

    def scale_mass(self, beta: float, axis=(0.0, 0.0, 1.0), tol: float | None = None,
                   components: str = "xyz", radial: bool = False, region: str | None = None):
        """Selective mass scaling of the through-thickness modes (``stepping.mass_scaling``)
        with ratio ``beta`` over the node columns along ``axis`` (of the displacement
        ``components``, ``radial`` columns through a tube wall, only the nodes of ``region`` if
        given; see ``SelectiveMassScaling``): the mass of the through-thickness relative motion
        grows by (1 + beta), the translation keeps its lumped mass, so the step the thickness
        limits grows by up to sqrt(1 + beta). A component fixed at any node of a column is then
        fixed at all of its nodes (a clamp holds the whole thickness). Returns the
        ``SelectiveMassScaling``."""
        self._no_pending("scale_mass")
        nodes = None if region is None else self.surface_nodes(region)
        sms = SelectiveMassScaling(self.X, beta, axis, tol, components, radial, nodes)
        self.free = sms.clamp_columns(self.free)
        self.state.u *= self.free
        self.state.v *= self.free
        self._refresh_inverse_mass()
        self.mass_scaling = sms if beta > 0 else None
        self._dt_stable = None
        return sms

    def summary(self) -> str:
        lines = [f"structure '{self.mesh.name}': {self.element}, {self.n_nodes} nodes, "
                 f"{3 * self.n_nodes} DOFs, mass {self.node_mass.sum():.4g} kg"]
        for r, m in self.mass_regions.items():
            lines.append(f"  {r}: {self.materials[r].name}, {m.sum():.4g} kg")
        return "\n".join(lines)


def build(mesh, materials: dict, nonlinear=None, small_strain=(), **structure_kw):
    """A ``Structure`` whose nonlinear regions get a ``LargeDeformation`` contributor.

    materials: region -> ElasticMaterial / library name / material model. ``nonlinear``: the
    regions to run large-deformation (default: those whose material is not an
    ``ElasticMaterial``; an ElasticMaterial listed here runs as ``hypoelastic``). Those
    regions are mass-only in the Structure (no linear K). ``small_strain``: Prony regions that
    run the small-strain ``LinearViscoelastic`` contributor instead
    (``discretisation.linear_viscoelastic``: two linear operators, valid while |grad u| << 1).
    Returns (structure, {region: contributor}). With no linear stiffness left,
    ``Structure.stable_dt`` takes the contributors' steps alone."""
    mats = {r: get_material(m) for r, m in materials.items()}
    if nonlinear is None:
        nonlinear = [r for r, m in mats.items() if not isinstance(m, ElasticMaterial)]
    for r in small_strain:
        if r not in mats:
            raise ValueError(f"structure.small_strain: region '{r}' has no material, expected one "
                             f"of {sorted(mats)}")
    models = {}
    for r in list(nonlinear) + [r for r in small_strain if r not in nonlinear]:
        if r not in mats:
            raise ValueError(f"large_deformation.nonlinear: region '{r}' has no material, "
                             f"expected one of {sorted(mats)}")
        models[r] = hypoelastic(mats[r]) if isinstance(mats[r], ElasticMaterial) else mats[r]
        mats[r] = models[r]
    s = Structure(mesh, mats, **structure_kw)
    contribs = {r: (LinearViscoelastic(s, r, m) if r in small_strain else LargeDeformation(s, r, m))
                for r, m in models.items()}
    for c in contribs.values():
        s.add_contributor(c)
    return s, contribs
