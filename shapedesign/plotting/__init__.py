"""Figures: the data of each figure (:mod:`.responses`) and its matplotlib drawing
(:mod:`.figures`).

matplotlib is imported inside each drawing function, so importing this package loads no
plotting library; nothing outside this room imports it at module level.
"""

from __future__ import annotations

from .figures import (
    plot_command,
    plot_design,
    plot_inputs,
    plot_response,
    plot_sensitivity,
    plot_sensitivity_surface,
    plot_shaped_response,
    plot_tune,
)
from .sweep import plot_sweep

__all__ = [
    "plot_sensitivity",
    "plot_sensitivity_surface",
    "plot_shaped_response",
    "plot_response",
    "plot_design",
    "plot_command",
    "plot_inputs",
    "plot_tune",
    "plot_sweep",
]
