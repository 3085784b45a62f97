"""Macro-step algorithms: how one communication step of all components is taken."""
from cosim.master.algorithms.base import Algorithm
from cosim.master.algorithms.gauss_seidel import GaussSeidel
from cosim.master.algorithms.jacobi import Jacobi

ALGORITHMS = {"jacobi": Jacobi, "gauss-seidel": GaussSeidel}

__all__ = ["ALGORITHMS", "Algorithm", "GaussSeidel", "Jacobi"]
