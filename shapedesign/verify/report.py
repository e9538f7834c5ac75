"""The verifier's report: every check, the worst points and the verdict, as plain data.

Its own module so that both verifiers (:mod:`shapedesign.verify` for one input,
:mod:`shapedesign.verify.multi` for several) return it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from ..sensitivity import insensitivity as _insensitivity
from ..shaper import Shaper
from ..spec import ShaperSpec
from .checks import RELATIVE_SLACK, Check, WorstPoint, plain_float

__all__ = ["VerificationReport"]


@dataclass(frozen=True)
class VerificationReport:
    """Result of :func:`verify`.

    Attributes
    ----------
    passed : bool
        Every check passed.
    checks : tuple of Check
    worst_vibration : float
        Largest residual vibration found over every mode point the verifier evaluated: the
        dense boxes of modes with a tolerance (or whose vibration is the objective) and the
        nominal points of zero-vibration modes.
    worst_points : list of WorstPoint
        Per evaluated mode, the local maxima of ``V`` on its dense grid above 0.9 x tolerance
        (always including the mode's largest value), refined between neighbouring grid points,
        largest first, at most 8 per mode; modes in ``spec.modes`` order.
    insensitivity : dict of int to float
        For each mode with a tolerance: ``I(Vtol)`` at its nominal frequency and damping
        (computed on first access: it costs more than the rest of the check).
    grid_sizes : dict of int to (int, int)
        Dense grid ``(n_frequency, n_damping)`` of each evaluated mode.
    shaper : Shaper
    spec : ShaperSpec
    """

    passed: bool
    checks: tuple[Check, ...]
    worst_vibration: float
    worst_points: list[WorstPoint]
    grid_sizes: dict[int, tuple[int, int]]
    shaper: Shaper = field(repr=False)
    spec: ShaperSpec = field(repr=False)

    @cached_property
    def insensitivity(self) -> dict[int, float]:
        out = {}
        for i, mode in enumerate(self.spec.modes):
            if mode.has_band:
                f0, z0 = mode.nominal
                out[i] = _insensitivity(
                    self.shaper, f0, z0, float(mode.tolerance), slack=RELATIVE_SLACK
                )
        return out

    def __bool__(self) -> bool:
        return self.passed

    @property
    def failed(self) -> tuple[Check, ...]:
        """The checks that did not pass."""
        return tuple(c for c in self.checks if not c.passed)

    def check(self, name: str) -> Check:
        """The check called ``name``; ``KeyError`` if there is none.

        Parameters
        ----------
        name : str
            The check's name, e.g. ``"dc_gain"``.
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): lists, floats, strings, ``None`` for missing limits."""
        return {
            "passed": bool(self.passed),
            "worst_vibration": plain_float(self.worst_vibration),
            "checks": [c.to_dict() for c in self.checks],
            "worst_points": [p.to_dict() for p in self.worst_points],
            "insensitivity": [
                {"mode_index": int(i), "insensitivity": float(v)}
                for i, v in sorted(self.insensitivity.items())
            ],
            "grid_sizes": [
                {"mode_index": int(i), "frequency_points": n_f, "damping_points": n_z}
                for i, (n_f, n_z) in sorted(self.grid_sizes.items())
            ],
            "shaper": self.shaper.to_dict(),
        }

    def summary(self) -> str:
        """A few readable lines: verdict, then one line per check."""
        head = "PASSED" if self.passed else f"FAILED ({len(self.failed)} of {len(self.checks)})"
        lines = [
            f"verification {head}: {self.shaper.n_impulses} impulses, "
            f"duration {self.shaper.duration:.6g} s, worst vibration {self.worst_vibration:.6g}"
        ]
        width = max((len(c.name) for c in self.checks), default=0)
        for c in self.checks:
            mark = "ok  " if c.passed else "FAIL"
            limit = "-" if c.limit is None else f"{c.limit:.6g}"
            lines.append(
                f"  {mark} {c.name:<{width}}  value {c.value:<12.6g} limit {limit:<10} {c.detail}"
            )
        for i, value in sorted(self.insensitivity.items()):
            lines.append(f"  mode[{i}] insensitivity I(Vtol) = {value:.6f}")
        return "\n".join(lines)
