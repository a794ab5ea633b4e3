"""From a validated scene to the objects that simulate it."""

from __future__ import annotations

from .. import growth
from ..grids import rectangle_grid
from ..grids.curved import ellipse_grid, ellipsoid_grid
from ..grids.material_grid import rectangle_tangential_cells
from ..grids.slab import SlabGrid
from ..mechanics import LinearSolver, Material, rectangle_conditions
from ..mechanics.boundary import slab_conditions
from ..mechanics.contact import ContactParameters
from ..mechanics.supports import ellipse_conditions, ellipsoid_conditions
from ..simulation import GrowthSetup, RunSettings
from .resolved import Scene
from .schema import SceneError
from .size import check_memory, grid_size

BUILT_KINDS = ("rectangle", "ellipse", "ellipsoid", "slab")
_CURVED = {
    "ellipse": (ellipse_grid, ellipse_conditions),
    "ellipsoid": (ellipsoid_grid, ellipsoid_conditions),
}


def build_effects(scene: Scene) -> list[growth.Effect]:
    """The growth effects the scene lists, and only those (eqs 13-16)."""
    return [effect.growth_effect() for effect in scene.effects]


def grid_quadrature(kind: str, quadrature: str) -> str:
    """The Gauss rule of the cells of a ``kind`` grid for ``grid.quadrature``: ``"auto"`` is
    the 1x2 rule on the rectangle (no bending locking, docs/time-accuracy.md), 2x2 on the
    ellipse (where the 1x2 rule's creases snap at more cost: figure 7 row 3 ran out of its
    600 CPU s at tau = 0.94 of 1.2, where 2x2 reached 1.2 in 537 s) and on the axisymmetric
    meridian (whose mean dilatation needs it), and the slab's 2x2x2."""
    if kind == "slab":
        return "2x2x2"
    if quadrature == "auto":
        return "1x2" if kind == "rectangle" else "2x2"
    return quadrature


def build_setup(scene: Scene) -> tuple[GrowthSetup, RunSettings]:
    """Grid, materials, growth law, effects, boundary conditions and run settings.

    The rectangle has its bottom fixed and u_x = 0 on the sides, the slab its bottom fixed
    and zero normal displacement on its four sides (or periodic sides); the ellipse and the
    ellipsoid a traction-free inner cavity (r = inner_radius) with rigid motion removed by
    statically determinate point supports (:mod:`gridfold.mechanics.supports`). With
    ``[contact] enabled`` the setup carries the barrier parameters of the surface's
    self-contact (:mod:`gridfold.mechanics.contact`).

    Raises
    ------
    SceneError
        For a geometry kind that is not built, a linear solver that is not installed, or a
        grid whose run needs more memory than is available (:mod:`gridfold.scene.size`).
    """
    geo = scene.geometry
    check_memory(grid_size(geo, scene.grid))  # counted, not built: absurd sizes fail at once
    solver = scene.solver.linear_solver
    if not LinearSolver.installed(solver):
        msg = (
            f"solver.linear_solver = {solver!r}: its package is not installed here (pip "
            f"install 'gridfold[{solver}]'), or use 'superlu', which is always available"
        )
        raise SceneError(msg, "solver.linear_solver", solver)
    if geo.kind not in BUILT_KINDS:
        msg = f"geometry.kind = {geo.kind!r} is not built (built: {', '.join(BUILT_KINDS)})"
        raise SceneError(msg, "geometry.kind", geo.kind)
    if geo.kind == "slab":
        cells = scene.grid.cells_per_thickness
        along = (
            rectangle_tangential_cells(side, geo.cortex_thickness, cells, scene.grid.aspect_ratio)
            for side in (geo.length, geo.width)
        )
        grid = SlabGrid.build(
            geo.length,
            geo.width,
            geo.core_depth,
            geo.cortex_thickness,
            *along,
            core_cells=None,
            cortex_cells=cells,
            core_grading=scene.grid.grading,
            periodic=geo.sides == "periodic",
        )
        conditions = slab_conditions(grid, geo.sides)
    elif geo.kind == "rectangle":
        grid = rectangle_grid(
            geo.length,
            geo.core_depth,
            geo.cortex_thickness,
            scene.grid.cells_per_thickness,
            scene.grid.grading,
            scene.grid.aspect_ratio,
        )
        conditions = rectangle_conditions()
    else:
        build, supports = _CURVED[geo.kind]
        grid = build(
            a=geo.a,
            b=geo.b,
            cortex_thickness=geo.cortex_thickness,
            cells_per_thickness=scene.grid.cells_per_thickness,
            grading=scene.grid.grading,
            aspect_ratio=scene.grid.aspect_ratio,
            inner_radius=geo.inner_radius,
        )
        conditions = supports(grid)
    material = Material(beta=scene.material.beta, bulk_ratio=scene.material.bulk_ratio)
    law = growth.GrowthLaw(
        scene.growth.gamma_g,
        core=scene.growth.core,
        target_radial=scene.growth.target_radial,
        target_tangential=scene.growth.target_tangential,
    )
    contact = scene.contact
    setup = GrowthSetup(
        grid,
        material,
        law,
        build_effects(scene),
        conditions,
        geo.cortex_thickness,
        ContactParameters(contact.activation_distance, contact.stiffness, contact.cavity)
        if contact.enabled
        else None,
        cortex_growth=scene.growth.cortex_growth,
        quadrature=grid_quadrature(geo.kind, scene.grid.quadrature),
    )
    return setup, RunSettings.from_sections(scene.solver, scene.run)
