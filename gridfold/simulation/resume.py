"""Resuming a growth run: its checkpoint at tau = 0, the state restored from a checkpoint, and
what a resumed run still has to do."""

from __future__ import annotations

import numpy as np

from ..growth import StressDrivenGrowth
from ..io.checkpoint import Checkpoint
from .monitors import History, OnsetSpectrum, Stability


def initial_checkpoint(
    eq: StressDrivenGrowth, state, dt_initial: float, settings: dict, identity: dict
) -> Checkpoint:
    """The checkpoint of the initial state (tau = 0, no step taken): a resume from it starts
    the run afresh."""
    growth = np.stack(eq.growth_arrays(state, 0.0), axis=1)
    return Checkpoint(
        0.0,
        np.log(growth),
        np.zeros_like(growth),
        eq.u.copy(),
        np.zeros_like(eq.u),
        float(dt_initial),
        {},
        {},
        settings,
        identity,
    )


def restore(
    checkpoint: Checkpoint,
    eq: StressDrivenGrowth,
    state,
    history: History,
    stability: Stability,
    onset: OnsetSpectrum | None = None,
) -> None:
    """Put the state of ``checkpoint`` into the PDE, the growth field ``state`` and the
    monitors (their rows and their count of accepted steps)."""
    growth = np.exp(checkpoint.log_growth)
    state.data[...] = growth.T.reshape(state.data.shape)
    eq.op.set_growth(growth[:, 0], growth[:, 1])
    eq.u, eq.velocity = checkpoint.positions.copy(), checkpoint.velocity.copy()
    monitor_prefixes = ("stability_", "onset_spectrum_")
    history.rows = {
        k: list(v) for k, v in checkpoint.history.items() if not k.startswith(monitor_prefixes)
    }
    stability.rows = {
        k[len("stability_") :]: list(v)
        for k, v in checkpoint.history.items()
        if k.startswith("stability_")
    } or stability.rows
    stability.accepted = int(checkpoint.counters.get("steps", 0))
    if onset is not None:
        onset.rows = {
            k[len("onset_spectrum_") :]: list(v)
            for k, v in checkpoint.history.items()
            if k.startswith("onset_spectrum_")
        } or onset.rows


def snapshot_due(snapshots, stored, tau: float) -> bool:
    """Whether a snapshot is due at ``tau`` (a checkpoint's) that ``stored`` (the times in
    fields.h5) does not hold: the run was killed between the step and the snapshot."""
    return any(abs(t - tau) <= 1e-12 for t in snapshots) and not any(
        abs(t - tau) <= 1e-12 for t in stored
    )


def finished_at_start(
    checkpoint: Checkpoint | None, history: History, tau_end: float, stop: float | None
) -> str | None:
    """Why a run resumed from ``checkpoint`` has nothing left to do (``"tau_end"`` or the stop
    message of ``stop_fold_amplitude``), None if it has: a run killed after its final
    checkpoint but before its last files."""
    if checkpoint is None:
        return None
    if checkpoint.tau >= tau_end * (1 - 1e-14):
        return "tau_end"
    amplitude = history.rows["fold_amplitude"][-1:] or [0.0]
    if stop is not None and amplitude[0] >= stop:
        return (
            f"fold amplitude {amplitude[0]:.3g} h reached stop_fold_amplitude {stop:g} h at "
            f"tau = {checkpoint.tau:.6g}"
        )
    return None
