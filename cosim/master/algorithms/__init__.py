"""Macro-step algorithms: how one communication step of all components is taken, and what each records. Their
data flow, with the chain source -> gain -> gain as example, is in README.md ("The co-simulation master")."""
from cosim.master.algorithm_names import ALGORITHM_NAMES as _NAMES
from cosim.master.algorithms.base import Algorithm
from cosim.master.algorithms.gauss_seidel import GaussSeidel
from cosim.master.algorithms.jacobi import Jacobi, JacobiExchangeBeforeStep
from cosim.master.algorithms.jacobi_exchange_after_step import JacobiExchangeAfterStep

ALGORITHMS = {"gauss-seidel": GaussSeidel, "jacobi-exchange-after-step": JacobiExchangeAfterStep,
              "jacobi-exchange-before-step": JacobiExchangeBeforeStep,
              "jacobi": JacobiExchangeBeforeStep}  # its name before the exchange-after-step variant came: kept
ALGORITHM_NAMES = tuple(ALGORITHMS)  # in the order messages name them; cosim.master.algorithm_names holds the same
if ALGORITHM_NAMES != _NAMES:
    raise ImportError(f"cosim.master.algorithm_names.ALGORITHM_NAMES {_NAMES} differs from {ALGORITHM_NAMES}")

__all__ = ["ALGORITHMS", "ALGORITHM_NAMES", "Algorithm", "GaussSeidel", "Jacobi", "JacobiExchangeAfterStep",
           "JacobiExchangeBeforeStep"]
