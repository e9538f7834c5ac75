"""A dual-drive gantry: one beam, two belt drives, two modes (a multi-input plant, Pao 1999)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.validation import check_damping_ratio, positive
from .base import Plant

__all__ = ["DualDriveGantry"]


@dataclass(frozen=True)
class DualDriveGantry(Plant):
    """A beam of span ``L`` whose ends follow two position-controlled drives through belts.

    Each end is pulled towards its drive's commanded position ``u_j`` by a belt of stiffness
    ``k``. In the beam's translation ``y`` (of its centre) and yaw ``theta``::

        m y''     + c_y y'         + 2 k y           = k (u_1 + u_2)
        J theta'' + c_theta theta' + (k L^2 / 2) theta = (k L / 2) (u_2 - u_1)

    so the translation mode has ``omega^2 = 2 k / m`` and the racking (yaw) mode
    ``omega^2 = k L^2 / (2 J)``. As deflections of the beam's end (metres) the modal input gains
    are ``[1/2, 1/2]`` (translation: both drives push alike) and ``[-1/2, 1/2]`` (racking: the
    drives twist the beam in opposite senses) -- the ``participation`` of a multi-input spec.
    A move with equal steps on both drives leaves the racking mode untouched.

    States ``[y, theta, y', theta']``; inputs the two drives' positions; outputs the beam's
    end positions ``y -+ (L / 2) theta``; deflections ``y - (u_1 + u_2) / 2`` and
    ``(L / 2) theta - (u_2 - u_1) / 2`` about their equilibria.

    Parameters
    ----------
    mass : float
        Beam and carriages, kg (> 0).
    yaw_inertia : float
        Moment of inertia about the vertical axis through the centre, kg m^2 (> 0).
    stiffness : float
        Belt stiffness of each drive, N/m (> 0).
    span : float
        Distance between the belts, m (> 0).
    translation_damping, racking_damping : float
        Damping ratios of the two modes, in ``[0, 1)``.
    """

    mass: float = 40.0
    yaw_inertia: float = 1.736
    stiffness: float = 19_739.0
    span: float = 1.0
    translation_damping: float = 0.02
    racking_damping: float = 0.02

    state_names = ("y", "theta", "y_rate", "theta_rate")
    input_names = ("left", "right")
    output_names = ("left_end", "right_end")

    def __post_init__(self):
        m = positive("mass", self.mass)
        j = positive("yaw_inertia", self.yaw_inertia)
        k = positive("stiffness", self.stiffness)
        half = 0.5 * positive("span", self.span)
        z_t = float(check_damping_ratio(self.translation_damping, "translation_damping"))
        z_r = float(check_damping_ratio(self.racking_damping, "racking_damping"))
        w_t, w_r = np.sqrt(2 * k / m), np.sqrt(2 * k * half * half / j)
        a = np.zeros((4, 4))
        a[0, 2] = a[1, 3] = 1.0
        a[2, 0], a[2, 2] = -w_t * w_t, -2 * z_t * w_t
        a[3, 1], a[3, 3] = -w_r * w_r, -2 * z_r * w_r
        b = np.zeros((4, 2))
        b[2] = [k / m, k / m]
        b[3] = [-k * half / j, k * half / j]
        out = np.array([[1.0, -half, 0, 0], [1.0, half, 0, 0]])
        for name, value in (
            ("A", a),
            ("B", b),
            ("C", out),
            ("D", np.zeros((2, 2))),
            ("deflection_C", np.array([[1.0, 0, 0, 0], [0, half, 0, 0]])),
            ("deflection_D", np.zeros((2, 2))),
            ("_omegas", (w_t, w_r)),
        ):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "translation_damping", z_t)
        object.__setattr__(self, "racking_damping", z_r)

    @property
    def modes(self) -> list[tuple[float, float]]:
        """``[(translation Hz, damping), (racking Hz, damping)]``."""
        w_t, w_r = self._omegas
        return [
            (float(w_t / (2 * np.pi)), self.translation_damping),
            (float(w_r / (2 * np.pi)), self.racking_damping),
        ]

    @property
    def participation(self) -> list[list[float]]:
        """Modal input gains per mode (end deflection per metre of each drive's step)."""
        return [[0.5, 0.5], [-0.5, 0.5]]

    def equilibrium_deflection(self, u):
        u = np.atleast_2d(u)
        return np.column_stack([0.5 * (u[:, 0] + u[:, 1]), 0.5 * (u[:, 1] - u[:, 0])])

    def rest_state(self, distance):
        d = float(distance)
        return np.array([d, 0.0, 0.0, 0.0]), np.array([d, d])
