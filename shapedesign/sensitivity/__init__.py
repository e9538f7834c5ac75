"""The residual-vibration (sensitivity) function: the one implementation in the package.

Every other part — the optimiser's constraints, the verifier, plots and tests — evaluates
vibration through this module, so there is exactly one copy of the formula.

Residual vibration of an impulse sequence ``(A_i, t_i)`` applied to a mode of natural frequency
``omega`` and damping ratio ``zeta`` (Singhose, *Trajectory Planning for Flexible Robots*,
Eq. 9.1-9.3; Singer & Seering 1990)::

    V(omega, zeta) = | sum_i A_i exp(-zeta omega (t_n - t_i)) exp(j omega_d t_i) |

with ``t_n`` the time of the last impulse and ``omega_d = omega sqrt(1 - zeta^2)``. ``V`` is the
ratio of the vibration amplitude left after the sequence to that left by a single unit impulse.

Frequencies are in Hz at every public boundary; damping is the ratio ``damping_ratio``.

The code lives in three parts: :mod:`.kernel` (the kernel over numpy or CasADi),
:mod:`.vibration` (``V``, ``dV/df``, weighted ``V``, moments) and :mod:`.band` (insensitivity,
curves, surfaces).
"""

from __future__ import annotations

from ..core.validation import check_damping_ratio, check_frequency
from .band import insensitive_band, insensitivity, sensitivity_curve, sensitivity_surface
from .kernel import (
    NUMPY,
    casadi_maths,
    kernel_parts,
    mode_grid,
    mode_rates,
    moment_parts,
    squared_vibration,
    vibration_kernels,
)
from .vibration import (
    impulses,
    mode_moments,
    residual_vibration,
    vibration_derivative,
    vibration_vector,
    weighted_vibration,
)

__all__ = [
    "check_frequency",
    "check_damping_ratio",
    "NUMPY",
    "casadi_maths",
    "mode_rates",
    "kernel_parts",
    "squared_vibration",
    "moment_parts",
    "mode_grid",
    "vibration_kernels",
    "impulses",
    "vibration_vector",
    "residual_vibration",
    "vibration_derivative",
    "weighted_vibration",
    "mode_moments",
    "insensitivity",
    "insensitive_band",
    "sensitivity_curve",
    "sensitivity_surface",
]
