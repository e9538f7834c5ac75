"""Turning a feedforward design into the equivalent command generator (seed §9.3.4).

With a feedback controller ``C`` and a feedforward ``u_ff = F r`` (``F`` may look ``p`` samples
ahead), the plant input is ``u = C (r - y) + F r``. The same input comes from a command
generator alone, ``u = C (r' - y)``, when

    r' = Q r,   Q = 1 + z^p F / C.

``Q`` is a usable (stable, causal up to the preview) filter exactly when ``C`` can be inverted:
no delay in ``C`` and every zero of ``C`` (and pole of ``F``) strictly inside the unit circle.
For a proportional controller ``C = K`` it always exists and holds signal-by-signal, even for
a nonlinear feedforward such as friction compensation: ``r' = r + u_ff / K``
(:func:`reference_from_feedforward`).

When ``Q`` has no poles it is a finite impulse sequence — an input shaper with (generally some
negative) amplitudes at multiples of the sample time — and :func:`as_shaper` returns it as a
:class:`~shapedesign.shaper.Shaper`. A ZPETC whose zeros are all unacceptable is such a filter,
and because it contains the closed loop's ``A_c`` it cancels the loop's poles: a zero-vibration
shaper for the closed-loop modes. The role changes the robustness (seed §9.3): as a command the
filter only moves the reference, so the loop still rejects disturbances and model error enters
through the loop, not through an effort added on top of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from ..core import validation
from ..shaper import Shaper
from .zpetc import ZPETC, polyval_zinv

__all__ = [
    "CommandFilter",
    "ShaperConversion",
    "feedforward_to_command",
    "zpetc_command_filter",
    "as_shaper",
    "reference_from_feedforward",
]


@dataclass(frozen=True, eq=False)
class CommandFilter:
    """A reference prefilter ``r'(k) = N(z^-1) / D(z^-1) r(k + preview)``.

    Attributes
    ----------
    numerator, denominator : ndarray
        Coefficients in powers of ``z^-1`` (``denominator[0] != 0``).
    preview : int
        Samples of look-ahead on the input.
    sample_time : float
        Seconds per sample.
    success : bool
        False when no stable causal equivalent exists; the coefficients are then not usable.
    status : str
        ``"ok"``, ``"controller-delay"`` or ``"unstable-inverse"``.
    message : str
        Human-readable reason.
    """

    numerator: np.ndarray
    denominator: np.ndarray
    preview: int
    sample_time: float
    success: bool = True
    status: str = "ok"
    message: str = ""

    @property
    def is_fir(self) -> bool:
        """True when the filter has no poles (it is an impulse sequence)."""
        return self.denominator.size == 1

    def filter(self, command) -> np.ndarray:
        """Apply to a sampled command, shape (n,) -> (n,), at rest before and after the ends.

        Parameters
        ----------
        command : array_like, shape (n,)
            Command samples.
        """
        if not self.success:
            raise ValueError(f"command filter is not usable: {self.message}")
        u = validation.vector("command", command)
        ext = np.concatenate([u, np.full(self.preview, u[-1])])
        zi = lfilter_zi(self.numerator, self.denominator) * u[0]
        out, _ = lfilter(self.numerator, self.denominator, ext, zi=zi)
        return out[self.preview :]

    def frequency_response(self, frequency) -> np.ndarray:
        """``Q(e^{j w T})`` including the preview advance; ``frequency`` in Hz.

        Parameters
        ----------
        frequency : array_like
            Frequencies in Hz.
        """
        z = np.exp(2j * np.pi * np.asarray(frequency, dtype=float) * self.sample_time)
        return (
            polyval_zinv(self.numerator, z)
            / polyval_zinv(self.denominator, z)
            * z ** float(self.preview)
        )


@dataclass(frozen=True)
class ShaperConversion:
    """Result of :func:`as_shaper`: the shaper when the filter is FIR, else a status.

    Attributes
    ----------
    success : bool
    status : str
        ``"ok"``, ``"not-fir"`` or the failed filter's status.
    shaper : Shaper or None
        Impulses ``A_i`` at ``t_i = i T`` (trailing zero taps dropped).
    preview_time : float
        Seconds by which the shaper's input must be advanced (the filter's preview); the
        shaped command is the shaper applied to ``r(t + preview_time)``.
    """

    success: bool
    status: str
    shaper: Shaper | None
    preview_time: float


def _poly(name, values):
    v = validation.vector(name, values)
    if not np.any(v != 0.0):
        raise ValueError(f"{name} must have a non-zero coefficient")
    return np.trim_zeros(v, "b")


def _add(p, q):
    out = np.zeros(max(p.size, q.size))
    out[: p.size] += p
    out[: q.size] += q
    return out


def feedforward_to_command(
    feedforward_b,
    feedforward_a,
    controller_b,
    controller_a,
    *,
    preview: int = 0,
    sample_time: float = 1.0,
) -> CommandFilter:
    """The command prefilter ``Q = 1 + z^p F / C`` equivalent to feedforward ``F`` under ``C``.

    Parameters
    ----------
    feedforward_b, feedforward_a : array_like
        ``F(z^-1)`` numerator and denominator in powers of ``z^-1``.
    controller_b, controller_a : array_like
        ``C(z^-1)`` numerator and denominator.
    preview : int
        ``p >= 0``: the feedforward is ``u_ff(k) = F r(k + p)``.
    sample_time : float
        Seconds per sample.

    Returns
    -------
    CommandFilter
        ``r'(k) = N / D r(k + p)`` with ``N = z^-p F_a C_b + F_b C_a`` and ``D = F_a C_b``;
        ``success`` is False (status ``"controller-delay"`` or ``"unstable-inverse"``) when
        ``C`` cannot be inverted stably and causally.
    """
    fb, fa = _poly("feedforward_b", feedforward_b), _poly("feedforward_a", feedforward_a)
    cb, ca = _poly("controller_b", controller_b), _poly("controller_a", controller_a)
    p = validation.count("preview", preview)
    T = validation.positive("sample_time", sample_time)
    if fa[0] == 0.0:
        raise ValueError("feedforward_a[0] must be non-zero")
    if ca[0] == 0.0:
        raise ValueError("controller_a[0] must be non-zero")
    den = np.convolve(fa, cb)
    num = _add(np.concatenate([np.zeros(p), np.convolve(fa, cb)]), np.convolve(fb, ca))
    if cb[0] == 0.0:
        return CommandFilter(
            num, den, p, T, False, "controller-delay",
            "the controller has a pure delay; its inverse would need more preview",
        )  # fmt: skip
    roots = np.roots(den) if den.size > 1 else np.zeros(0)
    if roots.size and np.max(np.abs(roots)) >= 1.0:
        worst = roots[int(np.argmax(np.abs(roots)))]
        return CommandFilter(
            num, den, p, T, False, "unstable-inverse",
            f"controller zero or feedforward pole at z = {worst:.6g} is not inside the unit "
            "circle; the equivalent command filter would be unstable",
        )  # fmt: skip
    scale = den[0]
    return CommandFilter(num / scale, den / scale, p, T)


def zpetc_command_filter(controller: ZPETC) -> CommandFilter:
    """The ZPETC of a closed loop as a :class:`CommandFilter` (seed Fig. 9.39, Eq. 9.37).

    Parameters
    ----------
    controller : ZPETC
        The zero-phase-error tracking controller.
    """
    if not isinstance(controller, ZPETC):
        raise ValueError(f"controller must be a ZPETC, got {type(controller).__name__}")
    d0 = controller.denominator[0]
    return CommandFilter(
        controller.numerator / d0,
        controller.denominator / d0,
        controller.preview,
        controller.sample_time,
    )


def as_shaper(command_filter, name: str = "") -> ShaperConversion:
    """The input shaper equivalent to an FIR command filter (or ZPETC), if it is one.

    Parameters
    ----------
    command_filter : CommandFilter or ZPETC
    name : str
        Label for the shaper.

    Returns
    -------
    ShaperConversion
        ``success`` False with status ``"not-fir"`` when the filter has poles (an IIR filter
        is not a finite impulse sequence).
    """
    if isinstance(command_filter, ZPETC):
        command_filter = zpetc_command_filter(command_filter)
    if not isinstance(command_filter, CommandFilter):
        raise ValueError(
            f"command_filter must be a CommandFilter or ZPETC, got {type(command_filter).__name__}"
        )
    cf = command_filter
    preview_time = cf.preview * cf.sample_time
    if not cf.success:
        return ShaperConversion(False, cf.status, None, preview_time)
    if not cf.is_fir:
        return ShaperConversion(False, "not-fir", None, preview_time)
    taps = cf.numerator / cf.denominator[0]
    # Leading zero taps are delay: fold them out of the preview so the shaper starts at t = 0.
    lead = int(np.argmax(taps != 0.0))
    taps = np.trim_zeros(taps[lead:], "b")
    times = np.arange(taps.size) * cf.sample_time
    keep = taps != 0.0
    shaper = Shaper(taps[keep], times[keep], name=name)
    return ShaperConversion(True, "ok", shaper, preview_time - lead * cf.sample_time)


def reference_from_feedforward(reference, feedforward_effort, gain: float) -> np.ndarray:
    """For a proportional controller, the reference that reproduces a feedforward's effort.

    ``K (r' - y) = K (r - y) + u_ff`` gives ``r' = r + u_ff / K`` sample by sample, for any
    (also nonlinear) feedforward signal.

    Parameters
    ----------
    reference : array_like, shape (n,)
        The original reference ``r``.
    feedforward_effort : array_like, shape (n,)
        ``u_ff`` on the same samples.
    gain : float
        ``K > 0``.

    Returns
    -------
    ndarray, shape (n,)
    """
    r = validation.vector("reference", reference)
    u = validation.vector("feedforward_effort", feedforward_effort)
    if u.shape != r.shape:
        raise ValueError(
            f"feedforward_effort must have the shape of reference {r.shape}, got {u.shape}"
        )
    K = validation.positive("gain", gain)
    return r + u / K
