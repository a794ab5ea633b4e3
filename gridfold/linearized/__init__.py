"""Linearized cross-check of the growing rectangle, discretized with FiPy (issue 7)."""
