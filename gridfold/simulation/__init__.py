"""Orchestration of growth runs: settings, monitors, outputs, resume."""

from .runner import GrowthSetup, RunResult, RunSettings, run_growth

__all__ = ["GrowthSetup", "RunResult", "RunSettings", "run_growth"]
