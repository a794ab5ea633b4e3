"""Per-step monitors of a growth run: history, stop condition, checkpoints, progress."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..analysis import fold_amplitude
from ..analysis.onset import first_passage
from ..analysis.stability import mode_wavelength, smallest_eigenpair, zero_crossing
from ..growth import StepRecord, StressDrivenGrowth
from ..io.checkpoint import Checkpoint

HISTORY_KEYS = ("tau", "dtau", "newton_iterations", "fold_amplitude", "error")


@dataclass
class History:
    """One row per accepted step; fold amplitude in cortex thicknesses. A snap step
    (:class:`~gridfold.growth.snap.SnapRecord`) adds a row to the ``snap_*`` lists."""

    cortex_thickness: float
    stop_fold_amplitude: float | None = None
    rows: dict = field(default_factory=lambda: {k: [] for k in HISTORY_KEYS})

    def __call__(self, pde: StressDrivenGrowth, record: StepRecord):
        amplitude = fold_amplitude(pde.grid, pde.op.positions(pde.u)) / self.cortex_thickness
        for key, value in zip(
            HISTORY_KEYS,
            (record.tau, record.dtau, record.newton_iterations, amplitude, record.error),
            strict=True,
        ):
            self.rows[key].append(float(value))
        if getattr(record, "snap", None) is not None:  # one row per snap, prefixed snap_
            for key, value in record.snap.row().items():
                self.rows.setdefault(f"snap_{key}", []).append(value)
        if self.stop_fold_amplitude is not None and amplitude >= self.stop_fold_amplitude:
            return (
                f"fold amplitude {amplitude:.3g} h reached stop_fold_amplitude "
                f"{self.stop_fold_amplitude:g} h at tau = {record.tau:.6g}"
            )
        return None

    def onset(self, threshold: float) -> float | None:
        """First tau at which the fold amplitude passes ``threshold`` (in h), linearly
        interpolated between steps; None if it never does."""
        return first_passage(self.rows["tau"], self.rows["fold_amplitude"], threshold)

    @property
    def n_snaps(self) -> int:
        return len(self.rows.get("snap_tau", ()))


class Stability:
    """Every ``every`` accepted steps: the smallest eigenvalue of the tangent at frozen
    growth and its mode's wavelength (:mod:`gridfold.analysis.stability`)."""

    KEYS = ("tau", "eigenvalue", "mode_wavelength")

    def __init__(self, every: int):
        self.every = int(every)
        self.accepted = 0
        self.rows = {k: [] for k in self.KEYS}

    def __call__(self, pde: StressDrivenGrowth, record: StepRecord):
        self.accepted += 1
        if self.every <= 0 or self.accepted % self.every:
            return None
        pair = smallest_eigenpair(pde.op, pde.u)
        wavelength = mode_wavelength(pde.grid, pair.mode)
        for key, value in zip(self.KEYS, (record.tau, pair.value, wavelength), strict=True):
            self.rows[key].append(np.nan if value is None else float(value))
        return None

    def bifurcation(self) -> tuple[float | None, float | None]:
        """(tau where the eigenvalue crosses zero, the mode's wavelength there), or None."""
        tau = zero_crossing(self.rows["tau"], self.rows["eigenvalue"])
        if tau is None:
            return None, None
        k = int(np.argmin(np.abs(np.array(self.rows["tau"]) - tau)))
        wavelength = self.rows["mode_wavelength"][k]
        return tau, None if np.isnan(wavelength) else wavelength


class Checkpointer:
    """Write a checkpoint every ``every`` accepted steps (and on request)."""

    def __init__(
        self,
        folder,
        solver,
        history: History,
        settings: dict,
        every: int = 10,
        offsets: dict | None = None,
        stability: Stability | None = None,
    ):
        self.stability = stability
        self.folder = folder
        self.offsets = offsets or {}
        self.solver = solver
        self.history = history
        self.settings = settings
        self.every = max(1, int(every))
        self.accepted = 0
        self.snapshot = None

    def __call__(self, pde: StressDrivenGrowth, record: StepRecord):
        tau, log_growth, rate = self.solver.last_accepted
        self.snapshot = Checkpoint(
            tau,
            log_growth,
            rate,
            pde.u.copy(),
            pde.velocity.copy(),
            float(self.solver.info["dt_current"]),
            self.counters(),
            {},
            self.settings,
        )
        self.accepted += 1
        if self.accepted % self.every == 0:
            self.write()
        return None

    def counters(self) -> dict:
        info = self.solver.info
        return {
            k: int(info[k]) + int(self.offsets.get(k, 0))
            for k in (
                "steps",
                "rejected",
                "newton_iterations",
                "factorizations",
                "equilibrium_solves",
            )
        }

    def write(self) -> None:
        """Write the last accepted state (if any)."""
        if self.snapshot is not None:
            self.snapshot.history = {k: list(v) for k, v in self.history.rows.items()}
            if self.stability is not None:
                self.snapshot.history.update(
                    {f"stability_{k}": list(v) for k, v in self.stability.rows.items()}
                )
            self.snapshot.save(self.folder)


class Progress:
    """A tqdm bar over tau with the step size, Newton iterations and fold amplitude."""

    def __init__(self, tau_start: float, tau_end: float, history: History, enabled=True):
        from tqdm.auto import tqdm

        self.bar = tqdm(
            total=tau_end,
            initial=tau_start,
            unit="tau",
            disable=not enabled,
            bar_format="{l_bar}{bar}| tau {n:.4f}/{total:.4f} [{elapsed}{postfix}]",
        )
        self.history = history

    def __call__(self, pde, record: StepRecord):
        self.bar.n = record.tau
        amplitude = self.history.rows["fold_amplitude"][-1] if self.history.rows["tau"] else 0
        self.bar.set_postfix_str(
            f"dtau={record.dtau:.2e} newton={record.newton_iterations} fold={amplitude:.3f}h",
            refresh=True,
        )
        return None

    def close(self):
        self.bar.close()
