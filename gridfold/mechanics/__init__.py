"""Equilibrium of the grown body: discrete energy (eqs 1-3), kernels, Newton, continuation."""

from .boundary import Dirichlet, DofMap, rectangle_conditions
from .linear_solvers import LinearSolver
from .material import Material
from .newton import ConvergenceError, NewtonReport, NewtonSolver
from .operator import HyperelasticOperator

__all__ = [
    "ConvergenceError",
    "Dirichlet",
    "DofMap",
    "HyperelasticOperator",
    "LinearSolver",
    "Material",
    "NewtonReport",
    "NewtonSolver",
    "rectangle_conditions",
]
