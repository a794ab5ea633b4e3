"""Orchestration of growth runs: settings, monitors, outputs, resume."""

from .runner import STEPPERS, GrowthSetup, RunResult, RunSettings, run_growth

__all__ = ["STEPPERS", "GrowthSetup", "RunResult", "RunSettings", "run_growth"]
