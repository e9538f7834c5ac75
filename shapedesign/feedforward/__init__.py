"""Feedforward control and its relation to command generation (seed §9.3).

Nomenclature (seed §9.3, used throughout):

**Command generation** produces the *reference signal* given to a system — to an open-loop
plant it is the force itself, to a closed loop it is the set-point the feedback controller
follows. Input shapers, the ZPETC placed in front of a closed loop (:func:`zpetc` with
:func:`discrete_closed_loop`, seed Fig. 9.39) and the filters of :mod:`.conversion` are command
generators. They do not fight the feedback loop, so they are the more robust choice.

**Feedforward control** produces a *force acting on the plant* that is added to the feedback
controller's force. There is no feedforward without a feedback loop. The plant inversion of a
delay system, the cancellation of a measured disturbance (:mod:`.delay`, seed §9.3.1 and
Fig. 9.21) and the friction compensation of :mod:`.friction` (seed §9.3.2) are feedforward:
they track better than command generation but depend on the model and can overrule the loop
(perfect inversion hides the unstable ``K = 7`` delay loop; a 5 % model error excites it,
Fig. 9.27).

When to use which: with feedback that must reject disturbances and a model of modest accuracy,
generate commands; when tracking must be tight and the model (and the desired trajectory's
derivatives and preview) is good, add feedforward. A linear feedforward ``F`` under a controller
``C`` with stable zeros has an exact command-generator equivalent ``Q = 1 + F / C``
(:func:`feedforward_to_command`); for proportional control ``r' = r + u_ff / K`` holds for any
feedforward signal (:func:`reference_from_feedforward`). When ``Q`` has no poles it is an input
shaper (:func:`as_shaper`).

Modules: :mod:`.trajectory` (desired paths with derivatives), :mod:`.delay` (seed §9.3.1),
:mod:`.friction` (§9.3.2), :mod:`.zpetc` (§9.3.3-9.3.4), :mod:`.conversion` (§9.3.4).
"""

from __future__ import annotations

from .conversion import (
    CommandFilter,
    ShaperConversion,
    as_shaper,
    feedforward_to_command,
    reference_from_feedforward,
    zpetc_command_filter,
)
from .delay import (
    FEEDFORWARD_MODES,
    DelaySystem,
    cosine_feedforward_amplitude,
    cosine_feedforward_effort,
    discrete_closed_loop,
)
from .delay_sim import DelayResponse, simulate_delay_system
from .friction import FrictionResponse, FrictionSystem, simulate_friction_system
from .trajectory import Trajectory
from .zpetc import ZPETC, zpetc

__all__ = [
    "Trajectory",
    "DelaySystem",
    "DelayResponse",
    "FEEDFORWARD_MODES",
    "simulate_delay_system",
    "cosine_feedforward_amplitude",
    "cosine_feedforward_effort",
    "discrete_closed_loop",
    "FrictionSystem",
    "FrictionResponse",
    "simulate_friction_system",
    "ZPETC",
    "zpetc",
    "CommandFilter",
    "ShaperConversion",
    "feedforward_to_command",
    "zpetc_command_filter",
    "as_shaper",
    "reference_from_feedforward",
]
