"""From a validated scene to the objects that simulate it."""

from __future__ import annotations

import dataclasses

from .. import growth
from ..grids import rectangle_grid
from ..mechanics import Material, rectangle_conditions
from ..simulation import GrowthSetup, RunSettings
from .schema import Scene, SceneError

BUILT_KINDS = ("rectangle",)


def build_effects(scene: Scene) -> list[growth.Effect]:
    """The growth effects the scene lists, and only those (eqs 13-16)."""
    effects = []
    for effect in scene.effects:
        params = {f.name: getattr(effect, f.name) for f in dataclasses.fields(effect)}
        effects.append(growth.Effect.registry[effect.name](**params))
    return effects


def build_setup(scene: Scene) -> tuple[GrowthSetup, RunSettings]:
    """Grid, materials, growth law, effects, boundary conditions and run settings.

    Raises
    ------
    SceneError
        For a geometry kind that is not built yet (the curved brains of figures 6-11).
    """
    geo = scene.geometry
    if geo.kind not in BUILT_KINDS:
        msg = (
            f"geometry.kind = {geo.kind!r} is not built yet in this version of gridfold "
            f"(built: {', '.join(BUILT_KINDS)}); the scene is valid and will run once the "
            f"curved domains are implemented"
        )
        raise SceneError(msg, "geometry.kind", geo.kind)
    grid = rectangle_grid(
        geo.length,
        geo.core_depth,
        geo.cortex_thickness,
        scene.grid.cells_per_thickness,
        scene.grid.grading,
        scene.grid.aspect_ratio,
    )
    material = Material(beta=scene.material.beta, bulk_ratio=scene.material.bulk_ratio)
    law = growth.GrowthLaw(
        scene.growth.gamma_g,
        core=scene.growth.core,
        target_radial=scene.growth.target_radial,
        target_tangential=scene.growth.target_tangential,
    )
    setup = GrowthSetup(
        grid, material, law, build_effects(scene), rectangle_conditions(), geo.cortex_thickness
    )
    solver, run = scene.solver, scene.run
    settings = RunSettings(
        tau_end=run.tau_end,
        snapshots=run.snapshots,
        stop_fold_amplitude=run.stop_fold_amplitude,
        stepper=solver.stepper,
        tolerance=solver.tolerance,
        dt_initial=solver.dt_initial,
        dt_max=solver.dt_max,
        checkpoint_every=run.checkpoint_every,
        stability_every=run.stability_every,
        newton_tol=solver.newton_tol,
        viscosity=solver.viscosity,
        linear_solver=solver.linear_solver,
    )
    return setup, settings
