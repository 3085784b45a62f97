"""Macro-step algorithms: how one communication step of all components is taken."""
from .base import Algorithm
from .gauss_seidel import GaussSeidel
from .jacobi import Jacobi

ALGORITHMS = {"jacobi": Jacobi, "gauss-seidel": GaussSeidel}

__all__ = ["ALGORITHMS", "Algorithm", "GaussSeidel", "Jacobi"]
