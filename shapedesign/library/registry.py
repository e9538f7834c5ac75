"""The registry of closed-form shapers: :data:`SHAPERS`, its :data:`ALIASES`, :func:`get_shaper`.

:class:`ShaperInfo` is callable like the function it wraps and carries the facts tests and the
CLI need (citation, positivity, whether ``V = 0`` exactly at the design mode).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from ..shaper import Shaper
from .extra_insensitive import ei, ei2, ei3
from .mode import FIT_MAX_DAMPING
from .negative import sna, um_zv, um_zvd
from .zero_vibration import mzv, zv, zvd, zvdd, zvdn

__all__ = ["ShaperInfo", "SHAPERS", "ALIASES", "get_shaper"]


@dataclass(frozen=True)
class ShaperInfo:
    """A library shaper and the facts about it.

    Calling the entry calls the function, so ``SHAPERS["zvd"](1.0)`` works.

    Attributes
    ----------
    name : str
        Registry key.
    function : callable
        ``function(frequency, damping_ratio=0.0, **parameters) -> Shaper``.
    citation : str
        Where the shaper was published.
    positive : bool
        All amplitudes are positive.
    exact_zero : bool
        ``V = 0`` exactly at the design mode for every damping ratio.
    exact_zero_undamped : bool
        ``V = 0`` exactly at the design mode when ``damping_ratio = 0``.
    damped : str
        ``"exact"`` (closed form for every damping ratio) or ``"fit"`` (published curve fit
        when damped).
    max_damping_ratio : float
        Bound on ``damping_ratio`` (1, excluded, for exact forms; the fit's range otherwise).
    parameters : tuple of str
        Keyword parameters beyond ``frequency`` and ``damping_ratio``.
    defaults : mapping
        Values for those parameters used when listing the library (e.g. ``n = 3`` for zvdn).
    """

    name: str
    function: Callable[..., Shaper]
    citation: str
    positive: bool
    exact_zero: bool
    exact_zero_undamped: bool
    damped: str
    parameters: tuple[str, ...] = ()
    defaults: Mapping[str, object] = field(default_factory=dict)

    @property
    def max_damping_ratio(self) -> float:
        """Bound on ``damping_ratio``: 1 (excluded) when exact, :data:`FIT_MAX_DAMPING` for fits."""
        return FIT_MAX_DAMPING if self.damped == "fit" else 1.0

    def __call__(self, *args, **kwargs) -> Shaper:
        return self.function(*args, **kwargs)

    def example(self, frequency: float = 1.0, damping_ratio: float = 0.0) -> Shaper:
        """The shaper at ``frequency`` with the listing :attr:`defaults`.

        Parameters
        ----------
        frequency : float
            Mode frequency in Hz.
        damping_ratio : float
            Damping ratio, up to :attr:`max_damping_ratio` (excluded when it is 1).
        """
        return self.function(frequency=frequency, damping_ratio=damping_ratio, **self.defaults)


_SS90 = "Singer & Seering 1990"
_SPTS97 = "Singhose, Porter, Tuttle & Singer 1997"
_SSS97 = "Singhose, Singer & Seering 1997"
_ENTRIES = (
    ShaperInfo("zv", zv, "Smith 1957; " + _SS90, True, True, True, "exact"),
    ShaperInfo("zvd", zvd, _SS90, True, True, True, "exact"),
    ShaperInfo("zvdd", zvdd, _SS90, True, True, True, "exact"),
    ShaperInfo("zvdn", zvdn, _SS90, True, True, True, "exact", ("n",), {"n": 3}),
    ShaperInfo("mzv", mzv, "Klipper shaper_defs.py", True, True, True, "exact"),
    ShaperInfo(
        "ei", ei, "Singhose, Seering & Singer 1994", True, False, False, "fit", ("tolerance",)
    ),
    ShaperInfo("ei2", ei2, _SPTS97, True, False, True, "fit", ("tolerance",)),
    ShaperInfo("ei3", ei3, _SPTS97, True, False, False, "fit", ("tolerance",)),
    ShaperInfo("um_zv", um_zv, _SSS97, False, False, True, "fit"),
    ShaperInfo("um_zvd", um_zvd, _SSS97, False, False, False, "fit"),
    ShaperInfo("sna", sna, _SSS97, False, True, True, "exact", ("negative",)),
)

#: Name -> :class:`ShaperInfo` (callable like the shaper function); read-only.
SHAPERS: Mapping[str, ShaperInfo] = MappingProxyType({e.name: e for e in _ENTRIES})


#: Names users type (Klipper's and RepRapFirmware's spellings) -> ``(registry name, fixed
#: parameters)``.
ALIASES: Mapping[str, tuple[str, Mapping[str, object]]] = MappingProxyType(
    {"2hump_ei": ("ei2", {}), "3hump_ei": ("ei3", {}), "zvddd": ("zvdn", {"n": 3})}
)


def get_shaper(name: str, **params) -> Shaper:
    """Library shaper by name, e.g. ``get_shaper("ei", frequency=2.0, tolerance=0.03)``.

    Names are case-insensitive and ``-`` may stand for ``_`` (``"UM-ZV"``); the aliases of
    :data:`ALIASES` (``2hump_ei``, ``3hump_ei``, ``zvddd``) name the same shapers.

    Parameters
    ----------
    name : str
        A key of :data:`SHAPERS`.
    **params : keyword arguments
        The shaper's arguments (``frequency``, ``damping_ratio``, ...).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid names) or bad parameters.
    """
    key = str(name).strip().lower().replace("-", "_")
    if key in ALIASES:
        key, fixed = ALIASES[key]
        if set(fixed) & set(params):
            raise ValueError(f"{name!r} fixes {', '.join(fixed)}; use {key!r} to choose it")
        params = {**params, **fixed}
    if key not in SHAPERS:
        valid = ", ".join([*SHAPERS, *ALIASES])
        raise ValueError(f"unknown shaper {name!r}; valid names: {valid}")
    info = SHAPERS[key]
    allowed = {"frequency", "damping_ratio", *info.parameters}
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(unknown)} for shaper {key!r}; "
            f"valid: {', '.join(sorted(allowed))}"
        )
    if "frequency" not in params:
        raise ValueError(f"frequency is required for shaper {key!r}")
    return info.function(**params)
