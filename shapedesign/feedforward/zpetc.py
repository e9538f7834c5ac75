"""Zero phase error tracking control (Tomizuka 1987; seed §9.3.3-9.3.4, Eq. 9.31-9.37).

For a stable discrete system ``G(z^-1) = z^-d B(z^-1) / A(z^-1)`` the numerator is split into
``B = B^a B^u``: zeros that may be cancelled (``B^a``) and zeros that must not be (``B^u``,
on/outside the unit circle or within ``margin`` of it). The ZPETC reference is (Eq. 9.37)

    r(k) = A(z^-1) B^u*(z^-1) / (B^a(z^-1) [B^u(1)]^2) y_d(k + d + s),

``s = deg B^u`` and ``B^u*`` the coefficient-reversed ``B^u``. The cascade ZPETC -> G is then
``B^u(e^{-jw}) B^u(e^{jw}) / B^u(1)^2 = |B^u(e^{jw})|^2 / B^u(1)^2``: real (zero phase) at every
frequency and 1 at DC, at the price of a preview of ``d + s`` samples of ``y_d``.

Used on a closed loop ``G_c`` (seed Eq. 9.32, Fig. 9.39) its output is a reference for the
loop: in the seed's nomenclature ZPETC is then a *command generator*, not feedforward.

Reference: M. Tomizuka, "Zero phase error tracking algorithm for digital control", ASME J. Dyn.
Sys. Meas. Control 109 (1987) 65-68.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from ..core import validation

__all__ = ["ZPETC", "zpetc"]


def polyval_zinv(coeffs: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``sum_i c_i z^-i`` for complex ``z`` (any shape)."""
    zi = 1.0 / np.asarray(z, dtype=complex)
    out = np.zeros_like(zi)
    for c in coeffs[::-1]:
        out = out * zi + c
    return out


@dataclass(frozen=True, eq=False)
class ZPETC:
    """A zero phase error tracking controller; build it with :func:`zpetc`.

    Attributes
    ----------
    b, a : ndarray
        The system's ``B`` (leading zeros moved into ``delay``) and ``A`` (``a[0] = 1``).
    delay : int
        ``d``, samples of pure delay.
    acceptable_zeros, unacceptable_zeros : ndarray (complex)
        Zeros of ``B`` in the ``z`` plane that are cancelled / not cancelled.
    b_acceptable, b_unacceptable : ndarray
        ``B^a`` (carries ``b[0]``) and the monic ``B^u`` in powers of ``z^-1``.
    numerator, denominator : ndarray
        The filter ``A B^u*`` over ``B^a [B^u(1)]^2``, applied to ``y_d(k + d + s)``.
    margin : float
        Zeros with ``|z| >= 1 - margin`` are unacceptable.
    sample_time : float
        Seconds per sample (frequencies below are in Hz).
    compensate_phase : bool
        Whether the uncancelled zeros' phase is compensated (Eq. 9.36) or not (Eq. 9.35).
    """

    b: np.ndarray
    a: np.ndarray
    delay: int
    acceptable_zeros: np.ndarray
    unacceptable_zeros: np.ndarray
    b_acceptable: np.ndarray
    b_unacceptable: np.ndarray
    numerator: np.ndarray
    denominator: np.ndarray
    margin: float
    sample_time: float
    compensate_phase: bool = True

    @property
    def n_unacceptable(self) -> int:
        """``s``, the number of zeros left uncancelled."""
        return int(self.unacceptable_zeros.size)

    @property
    def preview(self) -> int:
        """Samples of the desired trajectory needed ahead of time, ``d + s`` (``d`` without
        phase compensation)."""
        return self.delay + (self.n_unacceptable if self.compensate_phase else 0)

    @property
    def preview_time(self) -> float:
        """The preview in seconds."""
        return self.preview * self.sample_time

    @property
    def is_fir(self) -> bool:
        """True when the filter has no poles (every zero of ``B`` is unacceptable)."""
        return self.denominator.size == 1

    def filter(self, desired) -> np.ndarray:
        """The reference ``r(k)`` for a sampled desired output ``y_d(k)`` (seed Eq. 9.37).

        Parameters
        ----------
        desired : array_like, shape (n,)
            ``y_d`` at ``k = 0 .. n-1``. It is taken to be at rest at ``desired[0]`` before
            ``k = 0`` and at ``desired[-1]`` after the end; a trajectory that should be followed
            from its first move on needs at least :attr:`preview` rest samples in front, since
            the reference starts moving ``preview`` samples before ``y_d`` does.

        Returns
        -------
        ndarray, shape (n,)
            ``r(k)`` on the same sample indices.
        """
        yd = validation.vector("desired", desired)
        p = self.preview
        ext = np.concatenate([yd, np.full(p, yd[-1])])
        if max(self.numerator.size, self.denominator.size) == 1:
            # A static plant (b and a of one coefficient each): the inverse is a gain, and a
            # filter without state has no initial conditions to compute.
            return (ext * (self.numerator[0] / self.denominator[0]))[p:]
        zi = lfilter_zi(self.numerator, self.denominator) * yd[0]
        out, _ = lfilter(self.numerator, self.denominator, ext, zi=zi)
        return out[p:]

    def _z(self, frequency) -> np.ndarray:
        f = np.asarray(frequency, dtype=float)
        if not np.all(np.isfinite(f)):
            raise ValueError("frequency must be finite")
        return np.exp(2j * np.pi * f * self.sample_time)

    def frequency_response(self, frequency) -> np.ndarray:
        """The ZPETC's own response, preview advance ``z^(d+s)`` included; shape of frequency.

        ``frequency`` in Hz (cycles per sample when ``sample_time = 1``).

        Parameters
        ----------
        frequency : array_like
            Frequencies in Hz.
        """
        z = self._z(frequency)
        return (
            polyval_zinv(self.numerator, z)
            / polyval_zinv(self.denominator, z)
            * z ** float(self.preview)
        )

    def plant_response(self, frequency) -> np.ndarray:
        """``G(e^{j w T}) = e^{-j w d T} B / A`` of the system the ZPETC was built for.

        Parameters
        ----------
        frequency : array_like
            Frequencies in Hz.
        """
        z = self._z(frequency)
        return z ** float(-self.delay) * polyval_zinv(self.b, z) / polyval_zinv(self.a, z)

    def tracking_response(self, frequency) -> np.ndarray:
        """The cascade ZPETC -> G from ``y_d`` to ``y``: 1 at DC, and real (zero phase error)
        when the phase is compensated.

        Computed as the product of the two responses, not from the closed form, so that it
        checks the construction.

        Parameters
        ----------
        frequency : array_like
            Frequencies in Hz.
        """
        return self.frequency_response(frequency) * self.plant_response(frequency)

    def __repr__(self) -> str:
        return (
            f"ZPETC(delay={self.delay}, acceptable={self.acceptable_zeros.size}, "
            f"unacceptable={self.n_unacceptable}, preview={self.preview})"
        )


def zpetc(
    b,
    a,
    delay: int = 0,
    *,
    margin: float = 0.0,
    sample_time: float = 1.0,
    compensate_phase: bool = True,
) -> ZPETC:
    """Build the ZPETC of ``G(z^-1) = z^-delay B(z^-1) / A(z^-1)`` (seed Eq. 9.31-9.37).

    Parameters
    ----------
    b : array_like, shape (m + 1,)
        Numerator coefficients in powers of ``z^-1`` (``b[0] + b[1] z^-1 + ...``). Leading zero
        coefficients are extra delay and are moved into ``delay``.
    a : array_like, shape (n + 1,)
        Denominator coefficients in powers of ``z^-1``, ``a[0] != 0``; all poles must lie
        strictly inside the unit circle: the cascade ZPETC -> G is only useful when ``G``
        itself is stable, so build the ZPETC on the closed loop (seed Eq. 9.32).
    delay : int
        ``d >= 0`` samples of pure delay.
    margin : float
        Zeros with ``|z| >= 1 - margin`` are not cancelled, ``0 <= margin < 1``. With 0 only
        zeros on or outside the unit circle are kept; a margin of about 0.05-0.1 also keeps the
        lightly damped sampling zeros near ``z = -1`` whose inverse would ring.
    sample_time : float
        Seconds per sample, for the preview time and the frequency axis in Hz.
    compensate_phase : bool
        True: Tomizuka's ``y_d* = B^u(z) / B^u(1) y_d`` (Eq. 9.36-9.37). False: the plain
        ``y_d* = y_d`` of Eq. 9.35, i.e. ``r(k) = A / (B^a B^u(1)) y_d(k + d)`` with preview
        ``d`` — unity DC gain but a phase lag; kept for comparison.

    Returns
    -------
    ZPETC

    Raises
    ------
    ValueError
        Naming the argument: empty or all-zero ``b``; ``a[0] = 0`` or an unstable ``a``;
        negative or non-integer ``delay``; ``margin`` outside ``[0, 1)``; a zero of ``b`` at
        ``z = 1`` (the system has no DC gain to restore).

    Examples
    --------
    >>> c = zpetc([1.0, -1.5], [1.0, -0.5], delay=1)      # zero at z = 1.5: non-minimum phase
    >>> c.preview
    2
    >>> bool(abs(c.tracking_response(0.0) - 1.0) < 1e-12)
    True
    """
    b = validation.vector("b", b)
    a = validation.vector("a", a)
    d = validation.count("delay", delay)
    margin = validation.real("margin", margin, minimum=0.0)
    if margin >= 1.0:
        raise ValueError(f"margin must be < 1, got {margin!r}")
    sample_time = validation.positive("sample_time", sample_time)
    if not np.any(b != 0.0):
        raise ValueError("b must have a non-zero coefficient")
    if a[0] == 0.0:
        raise ValueError("a[0] must be non-zero")
    lead = int(np.argmax(b != 0.0))
    b = np.trim_zeros(b[lead:], "b")
    d += lead
    a = np.trim_zeros(a, "b") / a[0]
    b = b / 1.0

    poles = np.roots(a) if a.size > 1 else np.zeros(0, dtype=complex)
    if poles.size and np.max(np.abs(poles)) >= 1.0:
        worst = poles[int(np.argmax(np.abs(poles)))]
        raise ValueError(
            f"a must be stable (all poles inside the unit circle), got a pole at z = {worst:.6g}"
            f" with |z| = {abs(worst):.6g}"
        )
    zeros = np.roots(b) if b.size > 1 else np.zeros(0, dtype=complex)
    bad = np.abs(zeros) >= 1.0 - margin
    z_u, z_a = zeros[bad], zeros[~bad]
    b_u = np.poly(z_u).real if z_u.size else np.ones(1)
    b_a = b[0] * (np.poly(z_a).real if z_a.size else np.ones(1))
    bu1 = float(np.sum(b_u))
    if abs(bu1) <= 1e-12 * float(np.sum(np.abs(b_u))):
        raise ValueError("b has a zero at z = 1: the system has zero DC gain, ZPETC is undefined")
    if compensate_phase:
        num, den = np.convolve(a, b_u[::-1]), b_a * bu1**2
    else:
        # Eq. 9.35: the uncancelled zeros stay in the loop; no extra preview.
        num, den = a.copy(), b_a * bu1
    return ZPETC(
        b=b,
        a=a,
        delay=d,
        acceptable_zeros=z_a,
        unacceptable_zeros=z_u,
        b_acceptable=b_a,
        b_unacceptable=b_u,
        numerator=num,
        denominator=den,
        margin=margin,
        sample_time=sample_time,
        compensate_phase=bool(compensate_phase),
    )
