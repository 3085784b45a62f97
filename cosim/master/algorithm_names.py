"""The names of the macro-step algorithms (cosim.master.algorithms.ALGORITHMS' keys, in the order messages name
them), without the algorithms: a command line's choices and a file's check need the names alone, not numpy and
fmpy."""

ALGORITHM_NAMES = ("gauss-seidel", "jacobi-exchange-after-step", "jacobi-exchange-before-step", "jacobi")

__all__ = ["ALGORITHM_NAMES"]
