"""From a validated scene to the objects that simulate it."""

from __future__ import annotations

import dataclasses

from .. import growth
from ..grids import rectangle_grid
from ..grids.curved import ellipse_grid, ellipsoid_grid
from ..mechanics import Material, rectangle_conditions
from ..mechanics.supports import ellipse_conditions, ellipsoid_conditions
from ..simulation import GrowthSetup, RunSettings
from .schema import Scene, SceneError

BUILT_KINDS = ("rectangle", "ellipse", "ellipsoid")
_CURVED = {
    "ellipse": (ellipse_grid, ellipse_conditions),
    "ellipsoid": (ellipsoid_grid, ellipsoid_conditions),
}


def build_effects(scene: Scene) -> list[growth.Effect]:
    """The growth effects the scene lists, and only those (eqs 13-16)."""
    effects = []
    for effect in scene.effects:
        params = {f.name: getattr(effect, f.name) for f in dataclasses.fields(effect)}
        effects.append(growth.Effect.registry[effect.name](**params))
    return effects


def build_setup(scene: Scene) -> tuple[GrowthSetup, RunSettings]:
    """Grid, materials, growth law, effects, boundary conditions and run settings.

    The rectangle has its bottom fixed and u_x = 0 on the sides; the ellipse and the
    ellipsoid a traction-free inner cavity (r = inner_radius) with rigid motion removed by
    statically determinate point supports (:mod:`gridfold.mechanics.supports`).

    Raises
    ------
    SceneError
        For a geometry kind that is not built.
    """
    geo = scene.geometry
    if geo.kind not in BUILT_KINDS:
        msg = f"geometry.kind = {geo.kind!r} is not built (built: {', '.join(BUILT_KINDS)})"
        raise SceneError(msg, "geometry.kind", geo.kind)
    if geo.kind == "rectangle":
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
    setup = GrowthSetup(grid, material, law, build_effects(scene), conditions, geo.cortex_thickness)
    solver, run = scene.solver, scene.run
    settings = RunSettings(
        tau_end=run.tau_end,
        snapshots=run.snapshots,
        stop_fold_amplitude=run.stop_fold_amplitude,
        stepper=solver.stepper,
        tolerance=solver.tolerance,
        dt_initial=solver.dt_initial,
        dt_max=solver.dt_max,
        dt_min=solver.dt_min,
        checkpoint_every=run.checkpoint_every,
        stability_every=run.stability_every,
        newton_tol=solver.newton_tol,
        reuse_factorization=solver.reuse_factorization,
        viscosity=solver.viscosity,
        snap=solver.snap,
        snap_below=solver.snap_below,
        snap_viscosity=solver.snap_viscosity,
        linear_solver=solver.linear_solver,
    )
    return setup, settings
