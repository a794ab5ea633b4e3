"""A sphere whose outer shell grows tangentially: the spherically symmetric neo-Hookean state,
from a 1D boundary-value problem, as a semi-analytic reference for the axisymmetric operator.

Problem
-------
A sphere of outer radius 1 with a concentric cavity of radius ``r_in`` (traction free; the
same cavity as the curved grids of :mod:`gridfold.grids.curved`), or a solid sphere when
``r_in = 0``. The shell ``1 - h <= R <= 1`` has the growth ``G = diag(G_r, G_t, G_t)`` in the
spherical basis (eq 5 with G_phi = G_t) and shear modulus ``beta mu``, the core
``r_in <= R < 1 - h`` no growth and shear modulus ``mu``; both have W of eq 3 with
``kappa = bulk_ratio * mu``. The outer surface is traction free.

The deformation ``x = r(R) X / R`` has ``F = diag(r', r/R, r/R)``, elastic stretches
``lambda_1 = r'/G_r`` and ``lambda_2 = r/(R G_t)`` (eq 1), and Cauchy stress (eqs 2-3)

    sigma_rr = (2/3) mu J^(-5/3) (lambda_1^2 - lambda_2^2) + kappa (J - 1),
    sigma_tt = -(1/3) mu J^(-5/3) (lambda_1^2 - lambda_2^2) + kappa (J - 1),

``J = lambda_1 lambda_2^2``, ``sigma_phiphi = sigma_tt``. Equilibrium of the spherical shell is
``d sigma_rr / dR = -2 r' (sigma_rr - sigma_tt) / r``, with ``sigma_rr = 0`` at ``R = r_in`` and
``R = 1`` and ``r``, ``sigma_rr`` continuous at the interface. Written as a first-order
system in ``(r, lambda_1)`` on each material segment, it is solved by shooting on the cavity
stretch ``r(r_in) / r_in`` (or the centre stretch of a solid sphere) with
:func:`scipy.optimize.brentq`, each trial integrated by :func:`scipy.integrate.solve_ivp`
(DOP853, rtol 1e-12); at the interface lambda_1 jumps so that sigma_rr stays continuous.

:func:`grid_errors` compares gridfold's axisymmetric operator on a sphere meridian grid
(:func:`~gridfold.grids.curved.ellipsoid_grid` with A = B = 1) with this solution, and
``python -m gridfold.verification.sphere`` prints the refinement table of
``docs/curved-grids.md``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..grids.curved import ellipsoid_grid
from ..grids.material_grid import CORTEX
from ..mechanics import ConvergenceError, HyperelasticOperator, Material, NewtonSolver
from ..mechanics.supports import ellipsoid_conditions


@dataclass(frozen=True)
class SphereProblem:
    """Parameters of the grown sphere (see the module docstring).

    Parameters
    ----------
    inner_radius : float
        r_in of the traction-free cavity; 0 for a solid sphere.
    shell_thickness : float
        h, the grown outer shell is 1 - h <= R <= 1.
    growth_tangential, growth_radial : float
        G_t (= G_phi) and G_r of the shell.
    beta : float
        Shell over core shear modulus (eq 11).
    bulk_ratio : float
        kappa / mu of both materials.
    shear_modulus : float
        mu of the core (the stress unit).
    """

    inner_radius: float = 0.5
    shell_thickness: float = 0.2
    growth_tangential: float = 1.1
    growth_radial: float = 1.0
    beta: float = 1.0
    bulk_ratio: float = 100.0
    shear_modulus: float = 1.0

    def __post_init__(self):
        if not 0 <= self.inner_radius < 1 - self.shell_thickness < 1:
            msg = (
                f"need 0 <= inner_radius < 1 - shell_thickness < 1, got inner_radius="
                f"{self.inner_radius!r}, shell_thickness={self.shell_thickness!r}"
            )
            raise ValueError(msg)
        for name in ("growth_tangential", "growth_radial", "beta", "bulk_ratio"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")

    @property
    def interface(self) -> float:
        """R of the shell/core interface, 1 - h."""
        return 1.0 - self.shell_thickness

    def segments(self) -> list[tuple[float, float, float, float, float, float]]:
        """(R_start, R_end, G_r, G_t, mu, kappa) of the core and the shell."""
        mu_core = self.shear_modulus
        mu_shell = self.beta * mu_core
        return [
            (self.inner_radius, self.interface, 1.0, 1.0, mu_core, self.bulk_ratio * mu_core),
            (
                self.interface,
                1.0,
                self.growth_radial,
                self.growth_tangential,
                mu_shell,
                self.bulk_ratio * mu_shell,
            ),
        ]


def principal_stresses(stretch_r, stretch_t, mu, kappa):
    """Cauchy stresses (sigma_rr, sigma_tt) of eqs 2-3 for F* = diag(lambda_1, lambda_2,
    lambda_2)."""
    jac = stretch_r * stretch_t**2
    dev = mu * jac ** (-5.0 / 3.0) * (stretch_r**2 - stretch_t**2)
    vol = kappa * (jac - 1.0)
    return (2.0 / 3.0) * dev + vol, -dev / 3.0 + vol


def _radial_stress_derivatives(l1, l2, mu, kappa):
    """d sigma_rr / d lambda_1 and d sigma_rr / d lambda_2."""
    jac = l1 * l2 * l2
    c = mu * jac ** (-5.0 / 3.0)
    diff = l1 * l1 - l2 * l2
    s1 = (2.0 / 3.0) * (-5.0 / 3.0 * c / l1 * diff + 2.0 * c * l1) + kappa * l2 * l2
    s2 = (2.0 / 3.0) * (-10.0 / 3.0 * c / l2 * diff - 2.0 * c * l2) + 2.0 * kappa * l1 * l2
    return s1, s2


def _rhs(big_r, y, g_r, g_t, mu, kappa):
    r, l1 = y
    l2 = r / (big_r * g_t)
    s_rr, s_tt = principal_stresses(l1, l2, mu, kappa)
    dr = g_r * l1
    ds = -2.0 * dr * (s_rr - s_tt) / r
    dl2 = (g_r * l1 - g_t * l2) / (big_r * g_t)
    s1, s2 = _radial_stress_derivatives(l1, l2, mu, kappa)
    return [dr, (ds - s2 * dl2) / s1]


def _radial_stretch(target, l2, mu, kappa) -> float:
    """lambda_1 with sigma_rr(lambda_1, lambda_2) = target (sigma_rr increases with
    lambda_1)."""

    def f(l1):
        return principal_stresses(l1, l2, mu, kappa)[0] - target

    lo, hi = 0.5, 2.0
    while f(lo) > 0:
        lo *= 0.5
    while f(hi) < 0:
        hi *= 2.0
    return brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)


@dataclass
class SphereSolution:
    """The spherically symmetric state: r(R), stretches and Cauchy stresses.

    Attributes
    ----------
    problem : SphereProblem
    start_stretch : float
        r(r_in)/r_in (cavity) or the centre stretch r'(0) (solid sphere).
    """

    problem: SphereProblem
    start_stretch: float
    _pieces: list = field(repr=False)

    def _evaluate(self, big_r):
        big_r = np.atleast_1d(np.asarray(big_r, dtype=float))
        r = np.empty_like(big_r)
        l1 = np.empty_like(big_r)
        l2 = np.empty_like(big_r)
        s_rr = np.empty_like(big_r)
        s_tt = np.empty_like(big_r)
        for k, (start, end, _g_r, g_t, mu, kappa, sol) in enumerate(self._pieces):
            last = k == len(self._pieces) - 1
            inside = (big_r >= start) & ((big_r < end) | (last & (big_r <= end)))
            if k == 0:
                inside |= big_r < start
            if not inside.any():
                continue
            rr = np.clip(big_r[inside], start, end)
            y = sol(rr)
            # below the first integration point (the centre of a solid sphere, R < 1e-7):
            # the homogeneous stretch x = lambda_c X
            r[inside], l1[inside] = y[0] * big_r[inside] / rr, y[1]
            l2[inside] = y[0] / (rr * g_t)
            s_rr[inside], s_tt[inside] = principal_stresses(y[1], l2[inside], mu, kappa)
        return r, l1, l2, s_rr, s_tt

    def radius(self, big_r) -> np.ndarray:
        """Current radius r of the material sphere of reference radius R."""
        return self._evaluate(big_r)[0]

    def displacement(self, big_r) -> np.ndarray:
        """Radial displacement u = r(R) - R."""
        return self.radius(big_r) - np.asarray(big_r, dtype=float)

    def stress(self, big_r) -> tuple[np.ndarray, np.ndarray]:
        """Cauchy (sigma_rr, sigma_tt) at reference radius R (sigma_phiphi = sigma_tt)."""
        _, _, _, s_rr, s_tt = self._evaluate(big_r)
        return s_rr, s_tt

    def stretches(self, big_r) -> tuple[np.ndarray, np.ndarray]:
        """Elastic stretches (lambda_1, lambda_2) = (r'/G_r, r/(R G_t))."""
        _, l1, l2, _, _ = self._evaluate(big_r)
        return l1, l2


def _integrate(problem: SphereProblem, start_stretch: float, dense: bool, rtol: float):
    """Integrate from the cavity (or centre) to R = 1; returns (sigma_rr(1), pieces)."""
    segments = problem.segments()
    start, _, g_r, g_t, mu, kappa = segments[0]
    if problem.inner_radius > 0:
        l2 = start_stretch / g_t
        r = start_stretch * start
        l1 = _radial_stretch(0.0, l2, mu, kappa)
    else:  # solid: x = lambda_c X near the centre, exact to O(R^2)
        start = 1e-7
        r = start_stretch * start
        l1 = start_stretch / g_r
    s_rr = 0.0
    pieces = []
    for k, (seg_start, end, g_r, g_t, mu, kappa) in enumerate(segments):
        if k > 0:  # interface: r and sigma_rr continuous, lambda_1 jumps
            l1 = _radial_stretch(s_rr, r / (seg_start * g_t), mu, kappa)
            start = seg_start
        sol = solve_ivp(
            _rhs,
            (start, end),
            [r, l1],
            method="DOP853",
            rtol=rtol,
            atol=rtol * 1e-2,
            args=(g_r, g_t, mu, kappa),
            dense_output=dense,
        )
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])) or sol.y[1, -1] <= 0:
            return np.nan, []
        r, l1 = sol.y[:, -1]
        s_rr = principal_stresses(l1, r / (end * g_t), mu, kappa)[0]
        pieces.append((start, end, g_r, g_t, mu, kappa, sol.sol))
    return s_rr, pieces


def solve_sphere(problem: SphereProblem | None = None, rtol: float = 1e-12) -> SphereSolution:
    """Shoot on the cavity (or centre) stretch until sigma_rr(1) = 0.

    Parameters
    ----------
    problem : SphereProblem, optional
        Defaults to ``SphereProblem()``.
    rtol : float
        Relative tolerance of the ODE integration (the stress error is about
        ``rtol * kappa``).

    Returns
    -------
    SphereSolution
    """
    problem = SphereProblem() if problem is None else problem

    def outer_traction(stretch):
        return _integrate(problem, stretch, False, rtol)[0]

    # bracket the root by a scan around the stretch of a free shell of the mean growth
    guess = 1.0
    grid = guess * np.exp(np.linspace(-0.5, 0.5, 41))
    values = np.array([outer_traction(s) for s in grid])
    ok = np.isfinite(values)
    sign_change = np.flatnonzero(ok[:-1] & ok[1:] & (np.sign(values[:-1]) != np.sign(values[1:])))
    if len(sign_change) == 0:
        raise RuntimeError("no sign change of the outer traction found: no solution bracketed")
    k = sign_change[np.argmin(np.abs(np.log(grid[sign_change])))]
    stretch = brentq(outer_traction, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
    _, pieces = _integrate(problem, stretch, True, rtol)
    return SphereSolution(problem, stretch, pieces)


# --- comparison with the axisymmetric operator ---------------------------------------------


def sphere_operator(
    problem: SphereProblem,
    cells_per_thickness: int,
    aspect_ratio: float = 1.0,
    load_steps: int = 5,
    residual_tol: float = 1e-10,
):
    """gridfold's equilibrium of the grown sphere on a meridian grid.

    The grid is :func:`~gridfold.grids.curved.ellipsoid_grid` with A = B = 1, cortex = the
    shell (h = ``shell_thickness``), a uniform radial spacing h / ``cells_per_thickness``
    (grading 1) and the cavity at r_in; the supports are
    :func:`~gridfold.mechanics.supports.ellipsoid_conditions` (axis u_rho = 0, u_z held at the
    inner equator node, cavity free). Newton starts from the reference state and reaches the
    shell growth of the problem by continuation in the load factor s (G = 1 + s (G - 1)):
    ``load_steps`` equal steps, each started from the secant extrapolation of the previous
    two states and halved when Newton fails (the near-incompressible Newton has a small
    basin of convergence).

    Returns
    -------
    tuple
        (grid, operator, positions).
    """
    if problem.inner_radius <= 0:
        raise ValueError("the meridian grid needs a cavity, inner_radius > 0")
    grid = ellipsoid_grid(
        a=1.0,
        b=1.0,
        cortex_thickness=problem.shell_thickness,
        cells_per_thickness=cells_per_thickness,
        grading=1.0,
        aspect_ratio=aspect_ratio,
        inner_radius=problem.inner_radius,
    )
    material = Material(
        beta=problem.beta,
        bulk_ratio=problem.bulk_ratio,
        core_shear_modulus=problem.shear_modulus,
    )
    op = HyperelasticOperator(grid, material, ellipsoid_conditions(grid))
    shell = grid.cell_material == CORTEX
    solver = NewtonSolver(residual_tol=residual_tol)

    def set_load(s):
        op.set_growth(
            np.where(shell, 1 + s * (problem.growth_radial - 1), 1.0),
            np.where(shell, 1 + s * (problem.growth_tangential - 1), 1.0),
        )

    u = op.free_vector(grid.node_positions)
    velocity = np.zeros_like(u)
    load, step = 0.0, 1.0 / load_steps
    while load < 1.0 - 1e-12:
        step = min(step, 1.0 - load)
        set_load(load + step)
        try:
            u_new, _ = solver.solve(op, u + step * velocity)
        except ConvergenceError:
            step *= 0.5
            if step < 1e-4:
                raise
            continue
        velocity = (u_new - u) / step
        u, load = u_new, load + step
    return grid, op, op.positions(u).copy()


def grid_errors(
    problem: SphereProblem,
    cells_per_thickness: int,
    solution: SphereSolution | None = None,
    aspect_ratio: float = 1.0,
    far: float = 0.3,
) -> dict[str, float]:
    """Errors of the operator's sphere against the BVP.

    Displacements are compared at the nodes, stresses at the cell centres (the bilinear centre
    xi = eta = 0, where :meth:`HyperelasticOperator.stress` evaluates them, at its reference
    radius). Max-norm errors are relative to the largest reference value of the same kind
    (``max |u|``, ``max |sigma|`` over sigma_rr, sigma_tt); ``rms_*`` are volume-weighted
    root-mean-square errors with the same scaling.

    Returns
    -------
    dict
        ``cells_per_thickness``, ``h`` (radial cell size), ``cells``; ``u`` (radial
        displacement), ``u_t`` (tangential displacement, zero exactly), ``rr``, ``tt``
        (meridional), ``phi`` (hoop) over the whole grid; the same with suffix ``_far`` only
        at polar angles in [far, pi - far] (outside the axis boundary layer), with ``_axis``
        only on the two cell columns touching the axis, and with prefix ``rms_``
        volume-weighted over the whole grid.
    """
    solution = solve_sphere(problem) if solution is None else solution
    grid, op, x = sphere_operator(problem, cells_per_thickness, aspect_ratio)
    big_x = grid.node_positions
    big_r = np.linalg.norm(big_x, axis=1)
    e_r = big_x / big_r[:, None]
    disp = x - big_x
    u_num = np.einsum("ni,ni->n", disp, e_r)
    u_t = disp - u_num[:, None] * e_r
    u_ref = solution.displacement(big_r)
    u_scale = np.abs(u_ref).max()

    centres = big_x[grid.connectivity].mean(axis=1)
    r_c = np.linalg.norm(centres, axis=1)
    s_rr, s_tt = solution.stress(r_c)
    s_scale = max(np.abs(s_rr).max(), np.abs(s_tt).max())
    stress = op.stress(x)
    volume = op.geometry.volume / op.geometry.volume.sum()
    # lumped nodal volumes for the displacement rms
    node_volume = np.zeros(grid.n_nodes)
    np.add.at(node_volume, grid.connectivity.ravel(), np.repeat(volume / 4, 4))

    def rms(err, weights):
        return float(np.sqrt(np.sum(weights * err**2)))

    # polar angle of nodes and cell centres: the axis boundary layer is theta < far or
    # theta > pi - far
    node_angle = np.arctan2(big_x[:, 0], big_x[:, 1])
    cell_angle = np.arctan2(centres[:, 0], centres[:, 1])
    node_far = (node_angle >= far) & (node_angle <= np.pi - far)
    cell_far = (cell_angle >= far) & (cell_angle <= np.pi - far)
    n_t = grid.shape[0]
    column = np.unravel_index(np.arange(grid.n_cells), grid.shape)[0]
    axis_cells = (column == 0) | (column == n_t - 1)
    err_u = np.abs(u_num - u_ref) / u_scale
    err = {
        "rr": np.abs(stress["rr"] - s_rr) / s_scale,
        "tt": np.abs(stress["tt"] - s_tt) / s_scale,
        "phi": np.abs(stress["zz"] - s_tt) / s_scale,
    }
    errors = {
        "cells_per_thickness": cells_per_thickness,
        "h": problem.shell_thickness / cells_per_thickness,
        "cells": grid.n_cells,
        "u": float(err_u.max()),
        "u_far": float(err_u[node_far].max()),
        "rms_u": rms(err_u, node_volume),
        "u_t": float(np.linalg.norm(u_t, axis=1).max() / u_scale),
    }
    for name, e in err.items():
        errors[name] = float(e.max())
        errors[f"{name}_far"] = float(e[cell_far].max())
        errors[f"{name}_axis"] = float(e[axis_cells].max())
        errors[f"rms_{name}"] = rms(e, volume)
    return errors


def observed_order(sizes, errors) -> float:
    """Least-squares slope of log(error) against log(h)."""
    return float(np.polyfit(np.log(sizes), np.log(errors), 1)[0])


def convergence_table(
    problem: SphereProblem | None = None, resolutions=(2, 4, 8)
) -> tuple[list[dict[str, float]], dict[str, float]]:
    """Errors at each ``cells_per_thickness`` and the fitted order of each error."""
    problem = SphereProblem() if problem is None else problem
    solution = solve_sphere(problem)
    rows = [grid_errors(problem, n, solution) for n in resolutions]
    keys = [k for k in rows[0] if k not in ("cells_per_thickness", "h", "cells", "u_t")]
    orders = {k: observed_order([r["h"] for r in rows], [r[k] for r in rows]) for k in keys}
    return rows, orders


def format_table(rows, orders) -> str:
    """Markdown table of :func:`convergence_table`."""
    keys = [
        "rms_u",
        "rms_rr",
        "rms_tt",
        "rms_phi",
        "u_far",
        "rr_far",
        "tt_far",
        "phi_far",
        "u",
        "rr_axis",
        "tt_axis",
        "phi_axis",
        "u_t",
    ]
    lines = [
        "| cells/h | h_cell | cells | " + " | ".join(keys) + " |",
        "|" + "---|" * (3 + len(keys)),
    ]
    for r in rows:
        values = " | ".join(f"{r[k]:.2e}" for k in keys)
        lines.append(f"| {r['cells_per_thickness']} | {r['h']:.4g} | {r['cells']} | {values} |")
    lines.append(
        "| order | | | "
        + " | ".join(f"{orders[k]:.2f}" if k in orders else "" for k in keys)
        + " |"
    )
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--growth", type=float, default=1.1, help="G_t of the shell")
    parser.add_argument("--bulk-ratio", type=float, default=100.0)
    parser.add_argument("--inner-radius", type=float, default=0.5)
    parser.add_argument("--thickness", type=float, default=0.2)
    parser.add_argument("--beta", type=float, default=1.0)
    args = parser.parse_args(argv)
    problem = SphereProblem(
        inner_radius=args.inner_radius,
        shell_thickness=args.thickness,
        growth_tangential=args.growth,
        beta=args.beta,
        bulk_ratio=args.bulk_ratio,
    )
    rows, orders = convergence_table(problem, args.resolutions)
    print(problem)
    print(format_table(rows, orders))


if __name__ == "__main__":
    main()
