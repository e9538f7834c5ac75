"""Plant models to simulate: spring-mass, floating oscillator, gantry crane, XY stage, and a
dual-drive gantry (two inputs, :class:`DualDriveGantry`).

Each plant carries a linear state-space model ``dx/dt = A x + B u``, ``y = C x + D u`` (numpy
arrays) and, where the physics is nonlinear, an ODE :meth:`Plant.ode` for simulation (the crane's
pendulum, with a cable length that may change in time for hoisting). :func:`simulate` runs a
command through a plant and returns the states, outputs and the residual vibration: the
amplitude of the flexible coordinates' oscillation once the command has settled.

Frequencies are in Hz at the public boundary, damping is the ratio ``damping_ratio``, lengths in
metres (the crane) or any consistent unit, times in seconds.

Every plant's ``A`` and ``B`` are polynomials of degree two in its mode's natural frequency
``omega`` (they contain ``omega**2`` and ``zeta * omega``); :meth:`Plant.with_frequency` moves the
mode, which the robust time-optimal design uses to differentiate with respect to frequency.

:func:`modes_from` reads the lightly damped modes of a python-control or scipy.signal model as
spec modes, and :func:`simulate` takes such a model (continuous or discrete) in place of a plant
(:mod:`shapedesign.plants.interop`).
"""

from .base import Plant, zoh_matrices
from .gantry import DualDriveGantry
from .interop import LTIPlant, ModeList, SystemMode, as_plant, modes_from, system_modes
from .models import PLANTS, Crane, SpringMass, TwoMass, XYStage, make_plant
from .simulation import SimulationResult, simulate

__all__ = [
    "Plant",
    "SpringMass",
    "TwoMass",
    "Crane",
    "XYStage",
    "DualDriveGantry",
    "PLANTS",
    "make_plant",
    "SimulationResult",
    "simulate",
    "zoh_matrices",
    "LTIPlant",
    "SystemMode",
    "ModeList",
    "modes_from",
    "system_modes",
    "as_plant",
]
