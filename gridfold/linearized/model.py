"""FiPy finite-volume model of the growing rectangle, linearized about the unfolded state.

Base state
----------
The flat rectangle (sides u_x = 0, bottom fixed, top free; L = 2, H = 1) is uniform in x.
The cortex grows as G = diag(1 + τ, 1) (eq 9) but cannot expand sideways, so its elastic
deformation is F* = diag(1/(1+τ), λ_y) with λ_y from the free top (σ_yy = 0): it carries the
compressive prestress σ_xx(τ) and thickens to λ_y h. The core stays stress-free and does not
grow (eq 10 with zero target stresses).

Perturbations
-------------
Small perturbations obey the incremental equilibrium ∂_p (𝒜_piqj ∂_q u_j) = 0 with the
instantaneous moduli 𝒜 of the neo-Hookean law (eq 3) about the base state
(:mod:`gridfold.linearized.moduli`): isotropic small-strain elasticity in the core
(κ/μ = ``bulk_ratio``, μ_f = 1), prestressed moduli in the cortex (μ = β). In the core the
growth law of eq 10 is linearized: d ln G_r/dτ = σ_yy / (4 μ_f Γ_G) + F (eq 13),
d ln G_t/dτ = σ_xx / (4 μ_f Γ_G).

Why this formulation
--------------------
The side conditions u_x = 0, σ_xy = 0 are mirror planes, so the perturbation problem
separates *exactly* into modes u_x = U(y) sin kx', u_y = W(y) cos kx', ln G ∝ cos kx',
x' = x + L/2, k = nπ/L. FiPy solves all modes at once on a ``Grid2D`` whose columns are the
modes (x-faces carry no flux, so the columns do not interact) and whose rows resolve the
depth. Every term is implicit in one coupled sparse LU solve: y-fluxes are DiffusionTerms
and central ConvectionTerms, the k² terms are sources. This avoids what FiPy does badly
here: the explicit off-diagonal parts of a 2D elasticity tensor and the growth of
fourth-order plate terms.

The discretization is *variational*: it is the stationarity condition of a discrete energy
in which every y-derivative term, and the whole volumetric term ½ Λ (kU + W')², is evaluated
on y-faces (face-averaged U, compact W'), and the remaining k² terms at cells. The
incompressibility constraint kU + W' ≈ 0 is therefore imposed only once, on the faces, and
the nearly incompressible cortex (κ/μ = 100) does not lock. (A collocated scheme that also
evaluates kU + W' in the cells imposes it twice and locks, rates 2-4x too low.) The top row
is a sliver cell (``top_sliver`` of a cortex cell), so the top unknown sits on the free
surface and the discrete energy covers the whole cortex. FiPy's ``ImplicitSourceTerm``
turns explicit when its sign weakens the diagonal; :class:`_ImplicitSource` keeps it
implicit.

Growth is integrated by backward Euler with a local return map: over a step dτ the normal
stresses satisfy S = C (ε - g*) - a C S, i.e. S = C_eff (ε - g*), C_eff = C (I + a C)⁻¹,
a = dτ / (4 μ_f Γ_G), g* = g_n + ∫F dτ, then g_{n+1} = g* + a S. Shear is not relaxed (eq 10
grows only the normal directions).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from fipy import (
    CellVariable,
    CentralDifferenceConvectionTerm,
    DiffusionTerm,
    FaceVariable,
    Grid2D,
    ImplicitSourceTerm,
    LinearLUSolver,
)
from fipy.tools import numerix

from .moduli import IncrementalModuli, flat_cortex_state


class _ImplicitSource(ImplicitSourceTerm):
    """An ``ImplicitSourceTerm`` that is always implicit, whatever its sign.

    FiPy moves a source to the right-hand side (using the old value) when it would weaken the
    diagonal. In this quasi-static, coupled system there is no old value to lag, and the
    sparse LU solve does not need diagonal dominance, so the whole coefficient goes on the
    diagonal.
    """

    def __init__(self, coeff, var, mesh=None):
        if mesh is not None:
            coeff = CellVariable(mesh=mesh, value=coeff)
        super().__init__(coeff=coeff, var=var)

    def _getWeight(self, var, transientGeomCoeff=None, diffusionGeomCoeff=None):
        zeros = numerix.zeros(var.shape, "d")
        return {"diagonal": 1, "old value": zeros, "b vector": zeros, "new value": zeros}


@dataclass(frozen=True)
class LinearizedProblem:
    """Parameters of the linearized rectangle (μ_f = 1; lengths as in the paper).

    Parameters
    ----------
    gamma_g : float
        Γ_G = G0 / R_f (eq 10).
    beta : float
        μ / μ_f.
    cortex_thickness, length, core_depth : float
        h, L, H.
    bulk_ratio : float
        κ / μ of both layers (eq 3).
    """

    gamma_g: float
    beta: float = 1.0
    cortex_thickness: float = 0.05
    length: float = 2.0
    core_depth: float = 1.0
    bulk_ratio: float = 100.0

    def core_moduli(self, a: float) -> IncrementalModuli:
        """Core moduli with growth eliminated: C_eff = C (I + a C)⁻¹ on the normal block.

        ``a`` = dτ / (4 μ_f Γ_G) for a backward-Euler step (1 / (4 μ_f Γ_G s) for a mode
        growing as e^{sτ}); a = 0 is the elastic core.
        """
        lam, mu = self.bulk_ratio - 2.0 / 3.0, 1.0
        cv, cd = 2.0 * (lam + mu), 2.0 * mu  # eigenvalues of C on (1, 1) and (1, -1)
        cv, cd = cv / (1.0 + a * cv), cd / (1.0 + a * cd)
        A, B = 0.5 * (cv + cd), 0.5 * (cv - cd)
        return IncrementalModuli(A, A, B, mu, mu, mu)

    def cortex_state(self, tau: float) -> tuple[float, float, IncrementalModuli]:
        """(λ_y, σ_xx, 𝒜) of the flat cortex at τ (eqs 3, 9); cached."""
        return _cortex_state(round(float(tau), 12), self.beta, self.beta * self.bulk_ratio)


@lru_cache(maxsize=4096)
def _cortex_state(tau, mu, kappa):
    return flat_cortex_state(tau, mu, kappa)


def depth_cells(
    problem: LinearizedProblem,
    cortex_cells: int = 16,
    grading: float = 1.1,
    stretch: float = 1.0,
    top_sliver: float = 1e-3,
):
    """Cell heights in y, bottom to top: a graded core, ``cortex_cells`` uniform cortex rows
    spanning the current thickness ``stretch`` h, and a sliver cell on the surface.

    Returns (heights, number of core rows).
    """
    dy = problem.cortex_thickness / cortex_cells
    core = []
    size, depth = dy, 0.0
    while depth < problem.core_depth - 1e-12:
        core.append(size)
        depth += size
        size = min(size * grading, 16 * dy)
    core = np.array(core[::-1]) * problem.core_depth / sum(core)
    cortex = np.full(cortex_cells, stretch * dy)
    cortex[-1] *= 1.0 - top_sliver
    return np.concatenate([core, cortex, [stretch * dy * top_sliver]]), len(core)


def band_coefficients(modes, length: float = 2.0, half_width: float = 0.05) -> np.ndarray:
    """Cosine-series coefficients of the indicator of the central band |x| < δ (eq 13).

    On x' = x + L/2 in [0, L]: c_n = (4 / nπ) cos(nπ/2) sin(nπδ/L).
    """
    n = np.asarray(modes, dtype=float)
    return 4.0 / (n * np.pi) * np.cos(n * np.pi / 2) * np.sin(n * np.pi * half_width / length)


def seed_increment(tau0: float, tau1: float, gamma_g: float, seed_end: float = 0.01) -> float:
    """∫ F dτ of eq 13 over [τ0, τ1] inside the band: F = τ / Γ_G for τ < ``seed_end``."""
    a, b = min(tau0, seed_end), min(tau1, seed_end)
    return (b * b - a * a) / (2.0 * gamma_g)


class ModalSolver:
    """All modes n = 1..``n_modes`` of the linearized problem, advanced together in FiPy.

    Parameters
    ----------
    problem : LinearizedProblem
        The physics.
    n_modes : int
        Highest mode number (wavelength 2L/n).
    cortex_cells, grading : int, float
        Depth mesh (see :func:`depth_cells`).

    Attributes
    ----------
    T, R : ndarray
        Perturbations of ln G_t and ln G_r per cell (core rows only; modes along x).
    tau : float
        Current time.
    frozen_tau : float or None
        If set, the cortex prestress is held at this time (growth-rate tests).
    """

    def __init__(self, problem, n_modes=120, cortex_cells=16, grading=1.1):
        self.problem = problem
        self.n_modes = n_modes
        self.cortex_cells = cortex_cells
        self.grading = grading
        self.modes = np.arange(1, n_modes + 1)
        self.k = self.modes * np.pi / problem.length
        heights, self.n_core_rows = depth_cells(problem, cortex_cells, grading)
        self.n_rows = len(heights)
        nc = n_modes * self.n_rows
        self.column = np.arange(nc) % n_modes
        self.row = np.arange(nc) // n_modes
        self.kc = self.k[self.column]
        self.core = self.row < self.n_core_rows
        self.T = np.zeros(nc)
        self.R = np.zeros(nc)
        self.tau = 0.0
        self.frozen_tau = None
        self.w_surface = np.zeros(n_modes)
        self.solver = LinearLUSolver()

    # ----------------------------------------------------------------------------------
    def _cell_moduli(self, m_core: IncrementalModuli, m_cortex: IncrementalModuli):
        def pick(name):
            return np.where(self.core, getattr(m_core, name), getattr(m_cortex, name))

        return {n: pick(n) for n in ("a1111", "a2222", "a1122", "a1212", "a2121", "a2112")}

    def step(self, dtau: float, seed=None):
        """Advance by ``dtau`` (backward Euler).

        Parameters
        ----------
        seed : ndarray, optional
            ∫F dτ of eq 13 over the step, per cell (added to ln G_r in the core).
        """
        p = self.problem
        tau = self.tau + dtau
        stretch, _sigma, m_cortex = p.cortex_state(
            tau if self.frozen_tau is None else self.frozen_tau
        )
        a = dtau / (4.0 * p.gamma_g)
        mod = self._cell_moduli(p.core_moduli(a), m_cortex)
        heights, _ = depth_cells(p, self.cortex_cells, self.grading, stretch)
        mesh = Grid2D(dx=1.0, dy=heights, nx=self.n_modes, ny=self.n_rows)
        U = CellVariable(mesh=mesh, name="U", value=0.0)
        W = CellVariable(mesh=mesh, name="W", value=0.0)
        U.constrain(0.0, mesh.facesBottom)
        W.constrain(0.0, mesh.facesBottom)
        geo = _Geometry(mesh, self.n_modes, self.n_rows)
        k = self.kc
        Tstar = np.where(self.core, self.T, 0.0)
        Rstar = np.where(self.core, self.R + (seed if seed is not None else 0.0), 0.0)
        # volumetric / deviatoric split of the normal block: Λ = a1122, D1, D2
        lam = mod["a1122"]
        d1, d2 = mod["a1111"] - lam, mod["a2222"] - lam
        gv = Tstar + Rstar  # volumetric eigenstrain (growth) of the core
        lam_f = geo.face_interior(lam)  # faces inside the body (no wall, no top)
        # ∂E/∂U through the face-averaged U in ½Λ(kU+W')²: Σ_f v_f Λ_f (U_i + U_j) k²/4 / V_i
        half_sum = geo.half_sum(lam_f)
        known_u = k * (geo.half_sum(lam_f * geo.face_average(gv)) + d1 * Tstar)
        d2_f = geo.face_interior(d2)
        known_face = lam_f * geo.face_average(gv) + d2_f * geo.face_average(Rstar)
        known_face = np.where(geo.wall, (lam * gv + d2 * Rstar)[geo.lo], known_face)
        known_w = geo.divergence(known_face)
        sym = _Terms(mesh, geo)
        eq_u = (
            DiffusionTerm(coeff=sym.face(geo.face_with_wall(mod["a2121"])), var=U)
            + CentralDifferenceConvectionTerm(
                coeff=sym.vector(geo.face_interior(-k * mod["a2112"])), var=W
            )
            - DiffusionTerm(
                coeff=sym.face(k_face(geo, k) ** 2 * lam_f * geo.distance**2 / 4), var=U
            )
            - _ImplicitSource(k**2 * (half_sum + d1), U, mesh)
            - sym.average_gradient(geo.face_interior(k * lam), W)
            + CellVariable(mesh=mesh, value=known_u)
        )
        eq_w = (
            DiffusionTerm(coeff=sym.face(geo.face_with_wall(lam + d2)), var=W)
            + CentralDifferenceConvectionTerm(coeff=sym.vector(geo.face_interior(k * lam)), var=U)
            + sym.average_gradient(geo.face_interior(k * mod["a2112"]), U)
            - _ImplicitSource(k**2 * mod["a1212"], W, mesh)
            - CellVariable(mesh=mesh, value=known_w)
        )
        (eq_u & eq_w).solve(solver=self.solver)
        Uc, Wc = np.asarray(U.value), np.asarray(W.value)
        # growth update in the core: g = g* + a S with the same discrete strains
        ones = np.where(geo.interior, 1.0, 0.0)
        div = geo.half_sum(ones * geo.face_divergence(k, Uc, Wc)) / geo.half_sum(ones)
        wy = geo.average_face_gradient(Wc)
        sxx = lam * (div - gv) + d1 * (k * Uc - Tstar)
        syy = lam * (div - gv) + d2 * (wy - Rstar)
        self.T = np.where(self.core, Tstar + a * sxx, 0.0)
        self.R = np.where(self.core, Rstar + a * syy, 0.0)
        self.tau = tau
        self.U, self.W = Uc, Wc
        self.w_surface = Wc[self.row == self.n_rows - 1].copy()
        return self

    def surface(self) -> np.ndarray:
        """Surface deflection amplitude W(top) of each mode after the last step."""
        return self.w_surface

    def profile(self, x: np.ndarray) -> np.ndarray:
        """Surface deflection w(x) = Σ_n W_n cos k_n (x + L/2) on the rectangle's x."""
        xp = np.asarray(x)[:, None] + 0.5 * self.problem.length
        return np.cos(xp * self.k[None, :]) @ self.w_surface


def k_face(geo, k_cell):
    """Wavenumber on y-faces (constant along a column)."""
    return geo.face_average(k_cell, fill=True)


class _Geometry:
    """Index bookkeeping for y-faces of the mode mesh (x-faces are ignored)."""

    def __init__(self, mesh, n_modes, n_rows):
        self.n_cells = mesh.numberOfCells
        ids = np.asarray(mesh.faceCellIDs.filled(-1))
        normals = np.asarray(mesh.faceNormals)
        self.yface = np.abs(normals[1]) > 0.5
        self.interior = (ids[1] >= 0) & self.yface
        self.lo = np.where(ids[1] >= 0, np.minimum(ids[0], ids[1]), ids[0])
        self.hi = np.where(ids[1] >= 0, np.maximum(ids[0], ids[1]), ids[0])
        y = np.asarray(mesh.faceCenters)[1]
        ymid = 0.5 * (y.max() + y.min())
        self.wall = self.yface & (ids[1] < 0) & (y < ymid)
        self.top = self.yface & (ids[1] < 0) & (y > ymid)
        self.area = np.asarray(mesh._faceAreas)
        self.volume = np.asarray(mesh.cellVolumes)
        yc = np.asarray(mesh.cellCenters)[1]
        self.distance = np.where(
            self.interior, yc[self.hi] - yc[self.lo], np.where(self.wall, yc[self.lo], 1.0)
        )

    def face_average(self, cell, fill=False):
        """Plain average of the two neighbours on interior y-faces (0 elsewhere, or the cell
        value with ``fill``)."""
        avg = 0.5 * (cell[self.lo] + cell[self.hi])
        out = np.where(self.interior, avg, 0.0)
        if fill:
            out = np.where(self.yface & ~self.interior, cell[self.lo], out)
        return out

    def face_interior(self, cell):
        """Half-cell-weighted mean on interior faces (the energy of the element between the
        two centres), zero on the wall, the top and x-faces."""
        h = self.volume / self.area_y_cell()
        wl, wh = h[self.lo], h[self.hi]
        mean = (cell[self.lo] * wl + cell[self.hi] * wh) / (wl + wh)
        return np.where(self.interior, mean, 0.0)

    def face_with_wall(self, cell):
        """:meth:`face_interior` plus the cell value on the fixed wall."""
        return np.where(self.wall, cell[self.lo], self.face_interior(cell))

    def area_y_cell(self):
        return np.ones(self.n_cells)  # dx = 1: the y-face area of every cell is 1

    def half_sum(self, face):
        """Σ_f v_f face_f / (2 V_i) over the y-faces of each cell, v_f = A_f d_f."""
        weight = np.where(self.yface, face * self.area * self.distance * 0.5, 0.0)
        out = np.zeros(self.n_cells)
        np.add.at(out, self.lo[self.yface], weight[self.yface])
        inner = self.interior
        np.add.at(out, self.hi[inner], weight[inner])
        return out / self.volume

    def divergence(self, face):
        """(1/V_i) Σ_f A_f s_f face_f of an upward face field (s = +1 on the face above)."""
        flux = np.where(self.yface, face * self.area, 0.0)
        out = np.zeros(self.n_cells)
        inner = self.interior
        np.add.at(out, self.lo[inner], flux[inner])
        np.add.at(out, self.hi[inner], -flux[inner])
        np.add.at(out, self.lo[self.top], flux[self.top])
        np.add.at(out, self.lo[self.wall], -flux[self.wall])
        return out / self.volume

    def face_divergence(self, k_cell, U, W):
        """kU_f + W'_f on interior faces (face-averaged U, compact W')."""
        kf = self.face_average(k_cell)
        wy = np.where(self.interior, (W[self.hi] - W[self.lo]) / self.distance, 0.0)
        return kf * self.face_average(U) + wy

    def average_face_gradient(self, phi):
        """Cell W' as the volume-weighted average of the compact face gradients."""
        grad = np.where(
            self.interior,
            (phi[self.hi] - phi[self.lo]) / self.distance,
            np.where(self.wall, phi[self.lo] / self.distance, 0.0),
        )
        num = np.zeros(self.n_cells)
        den = np.zeros(self.n_cells)
        w = np.where(self.interior | self.wall, self.distance, 0.0)
        for idx, mask in ((self.lo, self.interior | self.wall), (self.hi, self.interior)):
            np.add.at(num, idx[mask], (w * grad)[mask])
            np.add.at(den, idx[mask], w[mask])
        return num / np.maximum(den, 1e-300)


class _Terms:
    """Builders of FiPy terms on the mode mesh."""

    def __init__(self, mesh, geo):
        self.mesh = mesh
        self.geo = geo

    def face(self, values):
        return FaceVariable(mesh=self.mesh, value=values)

    def vector(self, up):
        return FaceVariable(mesh=self.mesh, rank=1, value=np.vstack([np.zeros_like(up), up]))

    def average_gradient(self, c_face, var):
        """(1/V_i) Σ_f A_f (c_f/2) s_f (φ_j - φ_i): ConvectionTerm minus φ ∇·c.

        For uniform c this is c times the central derivative; it is the adjoint of the
        conservative ConvectionTerm of c φ, so the discrete operator stays symmetric.
        """
        div = self.geo.divergence(c_face)
        return CentralDifferenceConvectionTerm(
            coeff=self.vector(c_face), var=var
        ) - _ImplicitSource(div, var, self.mesh)


def solver_rates(problem, n_modes, cortex_cells, tau_frozen, steps=60, dtau=None):
    """Late-time growth rate of each mode at frozen prestress, from FiPy backward Euler.

    The per-step amplification r of a mode growing as e^{sτ} is 1 / (1 - s dτ), so
    s = (1 - 1/r) / dτ. Used to test the discretization against :mod:`exact`.
    """
    if dtau is None:
        dtau = 0.5 * problem.gamma_g
    solver = ModalSolver(problem, n_modes=n_modes, cortex_cells=cortex_cells)
    solver.frozen_tau = tau_frozen
    solver.R[:] = np.where(solver.core, 1e-3, 0.0)
    previous = None
    ratio = None
    for _ in range(steps):
        solver.step(dtau)
        current = solver.surface().copy()
        if previous is not None:
            ratio = current / previous
        previous = current
    return (1.0 - 1.0 / ratio) / dtau


__all__ = [
    "LinearizedProblem",
    "ModalSolver",
    "band_coefficients",
    "depth_cells",
    "seed_increment",
    "solver_rates",
]
