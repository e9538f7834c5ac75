"""Klipper: master (84104bbb, 2026-08-07) and v0.13.0 (61c0c8d2, 2025-04-11).

Model of ``klippy/extras/input_shaper.py``, ``shaper_defs.py`` and ``kin_shaper.c`` at those
commits, restated in our words (``shared/reference/firmware.md``; the formulas are in
:mod:`.klipper_defs`):

- ``[input_shaper]``: ``shaper_type_<axis>`` one of ``zv mzv zvd ei 2hump_ei 3hump_ei``,
  ``shaper_freq_<axis>`` (Hz, ``>= 0``; 0 turns shaping off) and ``damping_ratio_<axis>``
  (default 0.1). The config file's type name is case-sensitive (``MZV`` is refused);
  ``SET_INPUT_SHAPER`` lower-cases its value. No custom impulse list.
- The step generator divides the amplitudes by their sum and runs the pulses reversed and
  centred on their amplitude-weighted mean time, a pure delay of ``(A/ΣA, T)``; times are
  doubles (no clock). Its table holds 10 pulses with strictly increasing times on master, 5 on
  v0.13.0.
- **master**: the new EI fits, damping capped per type (zv/mzv/zvd 0.99, ei 0.4, 2hump_ei 0.3,
  3hump_ei 0.2; 768b19e8, 2025-10-04) and the parameterised types ``mzv(n=…, t=…)``,
  ``mzv(tau=…)`` and ``ei(v_tol=…)`` (:mod:`.klipper_config` for the reading rules).
- **v0.13.0**: the old EI closed forms, no parameters, damping in ``[0, 1]`` (1 divides by
  zero).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from ..shaper import Shaper
from . import klipper_defs as defs
from .base import FirmwareConfigError, NamedForm, NamedType, Target, number
from .klipper_config import PARAMETERS, config_entries, split_type

__all__ = ["Klipper", "Klipper013", "DEFAULT_DAMPING_RATIO", "MASTER_DAMPING_CAPS"]

#: ``damping_ratio_<axis>`` when the config does not set it.
DEFAULT_DAMPING_RATIO = 0.1
#: Klipper master's damping-ratio cap per type (config file and ``SET_INPUT_SHAPER``).
MASTER_DAMPING_CAPS = MappingProxyType(
    {"zv": 0.99, "mzv": 0.99, "zvd": 0.99, "ei": 0.4, "2hump_ei": 0.3, "3hump_ei": 0.2}
)
#: Upper end of ``v_tol`` the emit search tries for master's ``ei(v_tol=...)``.
V_TOL_SEARCH_MAX = 0.3


def _builder(forms: str, kind: str, n: int | None = None):
    def build(frequency, damping_ratio, clocked, **extra):
        params = dict(extra)
        if n is not None:
            params["n"] = n
        a, t = defs.pulses(forms, kind, float(frequency), float(damping_ratio), **params)
        a = np.asarray(a, dtype=float)
        return a / a.sum(), np.asarray(t, dtype=float)

    return build


def named_table(forms: str, caps: Mapping[str, float] | None, v_tol: bool) -> Mapping:
    """The named types of a release whose shaper functions are ``forms`` of :mod:`.klipper_defs`.

    Parameters
    ----------
    forms : str
        ``"old"``, ``"new"`` or ``"new-typo"`` (:func:`.klipper_defs.pulses`).
    caps : mapping or None
        Damping cap per type; ``None``: below 1 for every type.
    v_tol : bool
        Whether ``ei`` takes ``v_tol`` (master).

    Returns
    -------
    mapping
        Name -> :class:`NamedType`, in the firmware's order.
    """
    out = {}
    for kind, n in zip(defs.TYPES, (2, 3, 3, 3, 4, 5), strict=True):
        hi = caps[kind] if caps else 0.999
        extra = (
            {"v_tol": (0.0, V_TOL_SEARCH_MAX, defs.OLD_EI_TOLERANCE)}
            if v_tol and kind == "ei"
            else {}
        )
        out[kind] = NamedType(kind, n, _builder(forms, kind), (1.0, 1000.0), (0.0, hi), extra)
    return MappingProxyType(out)


def mzv_family(capacity: int) -> tuple[NamedType, ...]:
    """Master's ``mzv(n=n, t=...)`` types for ``n`` = 3..``capacity`` (``t`` a parameter).

    Parameters
    ----------
    capacity : int
        The largest ``n`` (the pulse table's size).

    Returns
    -------
    tuple of NamedType
        Named ``mzv``; ``n`` is their impulse count and ``t`` ranges over what master
        accepts (0.5 up to its singular or ``(n-1)/2`` limit).
    """
    out = []
    for n in range(3, capacity + 1):
        top = min(0.5 * (n - 1) - 2e-7, defs.MZV_T_SINGULAR_FROM.get(n, np.inf))
        extra = {"t": (0.5, top, min(defs.MZV_T_DEFAULT, top))}
        out.append(
            NamedType("mzv", n, _builder("new", "mzv", n), (1.0, 1000.0), (0.0, 0.99), extra)
        )
    return tuple(out)


class Klipper(Target):
    """Klipper master 84104bbb (2026-08-07): named and parameterised types, no custom list."""

    name = "klipper"
    release = "Klipper master 84104bbb (2026-08-07)"
    suffix = ".cfg"
    axes = ("x", "y")
    forms = "new"
    damping_caps: Mapping[str, float] | None = MASTER_DAMPING_CAPS
    parameterised = True
    pulse_capacity = 10
    strictly_increasing = True
    config_lowercase = False
    named_types = named_table("new", MASTER_DAMPING_CAPS, v_tol=True)
    accepts_custom = False

    def candidate_types(self):
        """The named types then master's ``mzv(n, t)`` family (what :meth:`emit` tries)."""
        extra = mzv_family(self.pulse_capacity) if self.parameterised else ()
        return (*self.named_types.values(), *extra)

    def named(self, name: str, frequency: float, damping_ratio: float, **params) -> Shaper:
        """What this release executes for ``name`` (ΣA = 1, first impulse at 0).

        Parameters
        ----------
        name : str
            A type of :data:`.klipper_defs.TYPES` (case-insensitive here; the config file is
            case-sensitive, :meth:`read`).
        frequency : float
            Hz, above 0.
        damping_ratio : float
            Within the release's cap for the type (master) or below 1.
        **params : int or float
            Master only: ``n``, ``t``, ``tau`` for ``mzv``; ``v_tol`` for ``ei``.

        Returns
        -------
        Shaper

        Raises
        ------
        ValueError
            An unknown type, a parameter the release refuses (the release's reason), or a
            damping ratio above the cap.
        """
        kind = str(name).strip().lower()
        try:
            a, t = self.pulses(kind, float(frequency), float(damping_ratio), params)
        except FirmwareConfigError as exc:
            raise ValueError(str(exc)) from None
        return executed_shaper(a, t, kind)

    def pulses(self, kind: str, frequency: float, zeta: float, params: dict):
        """The release's ``(A, T)`` lists for ``kind`` with ``params``, checked as it checks.

        Parameters
        ----------
        kind : str
            The type name (exact: the caller applies the release's case rules).
        frequency : float
            Hz, above 0.
        zeta : float
            Damping ratio.
        params : dict
            Parameters by name (:func:`.klipper_config.split_type`).

        Returns
        -------
        tuple of list
            Amplitudes (not normalised) and times (s), as the shaper function returns them.

        Raises
        ------
        FirmwareConfigError
            What the release refuses: type, parameters, damping, pulse table.
        """
        self.check_kind(kind)
        if params and not self.parameterised:
            raise FirmwareConfigError(
                f"{self.name} takes no shaper parameters ({kind}({params})): parameterised "
                "types are Klipper master's (target klipper)"
            )
        unknown = sorted(set(params) - set(PARAMETERS[kind]))
        if unknown:
            raise FirmwareConfigError(f"{kind} has no parameter {', '.join(unknown)}")
        cap = self.damping_caps[kind] if self.damping_caps else 1.0
        if not (np.isfinite(zeta) and 0.0 <= zeta <= cap):
            raise FirmwareConfigError(f"damping_ratio {zeta!r} for {kind} must be in [0, {cap:g}]")
        if not (np.isfinite(frequency) and frequency > 0):
            raise FirmwareConfigError(f"shaper frequency must be above 0 Hz, got {frequency!r}")
        extra = self._mzv_params(params) if kind == "mzv" and params else dict(params)
        try:
            a, t = defs.pulses(self.forms, kind, frequency, zeta, **extra)
        except ValueError as exc:
            raise FirmwareConfigError(str(exc)) from None
        self._check_table(t)
        return a, t

    def check_kind(self, kind: str) -> None:
        """``FirmwareConfigError`` unless ``kind`` is one of the release's type names.

        Parameters
        ----------
        kind : str
            The type name as read (the release's case rule applied).
        """
        if kind not in self.named_types:
            # A parameterised type ("ei(v_tol=0.1)") reaching a release that reads none.
            hint = " (parameterised types load on klipper, master, only)" if "(" in kind else ""
            raise FirmwareConfigError(
                f"{self.name}: unsupported shaper type {kind!r}{hint}; it loads "
                f"{', '.join(self.named_types)} (names are case-sensitive in the config)"
            )

    def _mzv_params(self, params: dict) -> dict:
        n, t, tau = params.get("n", 3), params.get("t", 0), params.get("tau", 0)
        if n >= 3 and isinstance(n, int):
            t = defs.mzv_t_from_tau(n, tau) if tau else (t or defs.MZV_T_DEFAULT)
        reasons = defs.mzv_problems(n, float(t or defs.MZV_T_DEFAULT), self.pulse_capacity)
        if reasons:
            raise FirmwareConfigError("; ".join(reasons))
        return {"n": n, "t": float(t)}

    def _check_table(self, times) -> None:
        if len(times) > self.pulse_capacity:
            raise FirmwareConfigError(
                f"{len(times)} pulses: {self.name}'s pulse table holds at most "
                f"{self.pulse_capacity} (failed to configure shaper)"
            )
        if self.strictly_increasing and np.any(np.diff(times) <= 0):
            raise FirmwareConfigError(
                f"{self.name} needs strictly increasing pulse times (failed to configure shaper)"
            )

    def type_text(self, form: NamedForm) -> str:
        """The ``shaper_type`` value for ``form``: the name, or master's parameterised form.

        Parameters
        ----------
        form : NamedForm
            The type and its parameters (``t`` of the ``mzv(n, t)`` family, ``v_tol``).

        Returns
        -------
        str
            ``mzv``, ``mzv(n=5, t=1.5)``, ``ei(v_tol=0.1)``, ...
        """
        name, extra = form.type.name, dict(form.extra)
        if "t" in extra:
            t = extra.get("t", defs.MZV_T_DEFAULT)
            if form.type.n_impulses == 3 and float(number(t)) == defs.MZV_T_DEFAULT:
                return name
            return f"mzv(n={form.type.n_impulses}, t={number(t)})"
        if "v_tol" in extra and float(number(extra["v_tol"])) != defs.OLD_EI_TOLERANCE:
            return f"{name}(v_tol={number(extra['v_tol'])})"
        return name

    def write_named(self, form: NamedForm, axis: str) -> str:
        up = axis.upper()
        f, z, kind = number(form.frequency), number(form.damping_ratio), self.type_text(form)
        return (
            f"# {self.release}: executes the firmware's own {kind} shaper.\n"
            f"# At run time: SET_INPUT_SHAPER SHAPER_TYPE_{up}={kind.replace(' ', '')} "
            f"SHAPER_FREQ_{up}={f} DAMPING_RATIO_{up}={z}\n"
            "[input_shaper]\n"
            f"shaper_type_{axis}: {kind}\n"
            f"shaper_freq_{axis}: {f}\n"
            f"damping_ratio_{axis}: {z}\n"
        )

    def axis_of(self, entries: dict, axis: str | None, keys=("shaper_type",)) -> str:
        """``axis`` checked, or the first axis ``entries`` configures (x when only axis-less).

        Parameters
        ----------
        entries : dict
            :func:`.klipper_config.config_entries`.
        axis : str or None
            The axis asked for.
        keys : tuple of str
            Keys whose ``<key>_<axis>`` entry marks an axis as configured.

        Returns
        -------
        str
        """
        if axis is not None:
            return self.check_axis(axis)
        for a in self.axes:
            if any(f"{key}_{a}" in entries for key in keys):
                return a
        if "shaper_type" in entries:  # ``shaper_type`` without an axis applies to both
            return self.axes[0]
        raise FirmwareConfigError("no shaper_type_x or shaper_type_y entry found ([input_shaper])")

    def type_value(self, entries: dict, axis: str) -> str:
        """The ``shaper_type`` value for ``axis`` after the release's case rule (default mzv).

        Parameters
        ----------
        entries : dict
            :func:`.klipper_config.config_entries` (command values already lower-cased).
        axis : str
            ``x`` or ``y``.

        Returns
        -------
        str
        """
        key = f"shaper_type_{axis}" if f"shaper_type_{axis}" in entries else "shaper_type"
        value = entries.get(key, "mzv")
        return value.lower() if self.config_lowercase else value

    def read(self, text: str, axis: str | None = None) -> Shaper:
        """The shaper this release executes for an ``[input_shaper]`` section or command.

        Parameters
        ----------
        text : str
            Config lines ``shaper_type_<axis>: ...`` (or ``=``), or ``SET_INPUT_SHAPER``;
            ``#`` and ``;`` start comments. ``shaper_type`` defaults to ``mzv`` and
            ``damping_ratio_<axis>`` to 0.1.
        axis : str, optional
            ``x`` or ``y``; ``None`` reads the first axis the text sets a type for.

        Returns
        -------
        Shaper
            The release's pulses for the type normalised (ΣA = 1, first impulse at 0); one
            impulse when ``shaper_freq`` is 0 (shaping off).

        Raises
        ------
        FirmwareConfigError
            What the release refuses: an unknown type or one in the wrong case, parameters
            (:mod:`.klipper_config`), a damping ratio above its cap, a negative frequency, a
            table beyond its pulse capacity.
        """
        entries = config_entries(text)
        axis = self.axis_of(entries, axis)
        return self.read_entries(entries, axis, self.type_value(entries, axis))

    def read_entries(self, entries: dict, axis: str, value: str) -> Shaper:
        """The shaper built from parsed entries for ``axis`` with ``shaper_type`` ``value``.

        Parameters
        ----------
        entries : dict of str to str
            :func:`.klipper_config.config_entries`; per-axis keys win over axis-less ones.
        axis : str
            ``x`` or ``y``.
        value : str
            The ``shaper_type`` value after the release's case rule.

        Returns
        -------
        Shaper
            As :meth:`read`.

        Raises
        ------
        FirmwareConfigError
            As :meth:`read`.
        """
        kind, params = split_type(value, self.parameterised)
        self.check_kind(kind)
        freq = _float(entries, f"shaper_freq_{axis}", entries.get("shaper_freq"))
        zeta = _float(entries, f"damping_ratio_{axis}", entries.get("damping_ratio"))
        zeta = DEFAULT_DAMPING_RATIO if zeta is None else zeta
        if freq is None or freq < 0:
            raise FirmwareConfigError(f"shaper_freq_{axis} must be set >= 0 (0 disables shaping)")
        if freq == 0:
            return Shaper([1.0], [0.0], name="none")
        a, t = self.pulses(kind, freq, zeta, params)
        return executed_shaper(a, t, kind)


class Klipper013(Klipper):
    """Klipper v0.13.0 (61c0c8d2, 2025-04-11): named types, the old EI forms, 5 pulses."""

    name = "klipper-0.13"
    release = "Klipper v0.13.0 61c0c8d2 (2025-04-11)"
    forms = "old"
    damping_caps = None
    parameterised = False
    pulse_capacity = 5
    strictly_increasing = False
    named_types = named_table("old", None, v_tol=False)


def executed_shaper(amplitudes, times, name: str) -> Shaper:
    """The shaper the step generator runs for the lists ``amplitudes``, ``times`` (ΣA = 1).

    Pulses in strictly increasing time are kept as they are (a zero amplitude included, as the
    table holds it); otherwise (a release without that check) they are sorted and coincident
    ones merged, which is what their sum executes.
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    if np.all(np.diff(t) > 0):
        return Shaper(a / a.sum(), t - t[0], name=name)
    return Shaper.from_impulses(a / a.sum(), t, name=name, tol=0.0)


def _float(entries: dict, key: str, fallback: str | None = None) -> float | None:
    value = entries.get(key, fallback)
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        raise FirmwareConfigError(f"{key} must be a number, got {value!r}") from None
