"""Figures equivalent to the paper's, one module per group, each a function from results to files."""

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from types import ModuleType


def pyplot() -> "ModuleType":
    """matplotlib.pyplot on the headless Agg backend (every figure of sim_core is written to a file)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
