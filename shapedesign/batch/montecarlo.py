"""Monte-Carlo robustness: the residual vibration a shaper leaves over sampled plants.

A *plant distribution* says how each vibration mode's frequency (Hz) and damping ratio vary
across a fleet or over a machine's life. It is plain data, as in a YAML file::

    {"modes": [{"frequency": {"normal": {"mean": 0.25, "std": 0.01}},
                "damping_ratio": {"uniform": {"min": 0.0, "max": 0.05}}}]}

Each quantity is a number (fixed), ``{"uniform": {min, max}}``,
``{"normal": {mean, std[, min, max]}}`` (truncated to ``[min, max]``, by default to the
quantity's valid range: frequencies > 0, damping ratios in ``[0, 1)``) or
``{"lognormal": {median, sigma}}`` (``log`` of the value is normal with standard deviation
``sigma``). :func:`robustness` samples ``n`` plants in chunks (independent random streams per
chunk from one seed, so the result does not depend on where the chunks ran) and evaluates the
vibration with :func:`shapedesign.residual_vibration` — the one implementation of the formula —
vectorised over each chunk, on the same engine as :func:`shapedesign.batch.run`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PlantDistribution", "RobustnessResult", "robustness"]

_KINDS = {"uniform": ("min", "max"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}
_VALID = {"frequency": (0.0, math.inf), "damping_ratio": (0.0, 1.0)}
#: Plants per task when the caller gives no chunk size.
CHUNK_SAMPLES = 100_000


def _quantity(value, where: str, name: str) -> dict:
    """One quantity's distribution as ``{"kind": ..., parameters}``, checked."""
    low, high = _VALID[name]

    def number(x, label):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ValueError(f"{where}.{label} must be a finite number, got {x!r}")
        return float(x)

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = number(value, "value")
        if not (low < v < high or (name == "damping_ratio" and v == 0.0)):
            raise ValueError(f"{where} must lie in the valid range of {name}, got {v!r}")
        return {"kind": "fixed", "value": v}
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in _KINDS:
        raise ValueError(
            f"{where} must be a number or one of {{uniform: {{min, max}}}}, "
            "{normal: {mean, std}}, {lognormal: {median, sigma}}"
        )
    kind, params = next(iter(value.items()))
    required, optional = _KINDS[kind], ("min", "max") if kind == "normal" else ()
    if not isinstance(params, dict) or not set(required) <= set(params) <= {*required, *optional}:
        raise ValueError(f"{where}.{kind} needs {', '.join(required)}, got {params!r}")
    out = {"kind": kind, **{k: number(v, f"{kind}.{k}") for k, v in params.items()}}
    if kind == "uniform" and not low <= out["min"] < out["max"] <= high:
        raise ValueError(f"{where}.uniform needs {low:g} <= min < max <= {high:g}")
    if kind in ("normal", "lognormal") and out[required[1]] <= 0:
        raise ValueError(f"{where}.{kind}.{required[1]} must be > 0")
    if kind == "lognormal" and out["median"] <= 0:
        raise ValueError(f"{where}.lognormal.median must be > 0")
    if kind == "normal":
        out["min"], out["max"] = max(out.get("min", low), low), min(out.get("max", high), high)
        if not out["min"] < out["max"]:
            raise ValueError(f"{where}.normal: min must be below max")
    return out


def _draw(quantity: dict, uniform: np.ndarray, name: str) -> np.ndarray:
    """Values from uniform numbers in (0, 1) by the inverse CDF (truncation is exact)."""
    from scipy.special import ndtr, ndtri  # the standard normal CDF and its inverse

    kind = quantity["kind"]
    if kind == "fixed":
        return np.full(uniform.shape, quantity["value"])
    if kind == "uniform":
        return quantity["min"] + (quantity["max"] - quantity["min"]) * uniform
    if kind == "lognormal":
        return quantity["median"] * np.exp(quantity["sigma"] * ndtri(uniform))
    mean, std = quantity["mean"], quantity["std"]
    # Truncated normal: the normal's inverse CDF over [CDF(min), CDF(max)] only.
    low, high = ndtr((quantity["min"] - mean) / std), ndtr((quantity["max"] - mean) / std)
    values = mean + std * ndtri(low + (high - low) * uniform)
    values = np.clip(values, quantity["min"], quantity["max"])
    if name == "damping_ratio":  # [0, 1): the open upper end, and round-off at the lower
        values = np.clip(values, 0.0, np.nextafter(1.0, 0.0))
    return values


@dataclass(frozen=True)
class PlantDistribution:
    """Distributions of each mode's frequency (Hz) and damping ratio; see the module docs.

    Build with :meth:`from_dict` (or pass the plain data to :func:`robustness`).
    """

    modes: tuple

    @classmethod
    def from_dict(cls, data, where: str = "plant_distribution") -> PlantDistribution:
        """Validate plain data; ``ValueError`` names the field (``...modes[0].frequency``)."""
        if isinstance(data, PlantDistribution):
            return data
        if not isinstance(data, dict) or set(data) != {"modes"} or not data["modes"]:
            raise ValueError(f"{where} must be a mapping {{modes: [...]}} with at least one mode")
        modes = []
        for i, mode in enumerate(data["modes"]):
            here = f"{where}.modes[{i}]"
            if not isinstance(mode, dict) or not set(mode) <= {"frequency", "damping_ratio"}:
                raise ValueError(f"{here} must be a mapping of frequency and damping_ratio")
            if "frequency" not in mode:
                raise ValueError(f"{here}.frequency is required")
            modes.append(
                {
                    name: _quantity(mode.get(name, 0.0), f"{here}.{name}", name)
                    for name in ("frequency", "damping_ratio")
                }
            )
        return cls(tuple(modes))

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Draw ``n`` plants.

        Parameters
        ----------
        n : int
            Number of plants.
        rng : numpy.random.Generator
            The random stream; each call takes ``2 * n * n_modes`` uniform numbers from it.

        Returns
        -------
        frequencies : ndarray, shape (n, n_modes)
            Mode frequencies, Hz.
        damping_ratios : ndarray, shape (n, n_modes)
            Damping ratios, in ``[0, 1)``.
        """
        shape = (int(n), len(self.modes))
        uniform = rng.random((2, *shape))
        uniform = np.clip(uniform, 1e-16, 1 - 1e-16)  # the inverse CDFs need the open interval
        f = np.empty(shape)
        z = np.empty(shape)
        for j, mode in enumerate(self.modes):
            f[:, j] = _draw(mode["frequency"], uniform[0, :, j], "frequency")
            z[:, j] = _draw(mode["damping_ratio"], uniform[1, :, j], "damping_ratio")
        return f, z


@dataclass(frozen=True)
class RobustnessResult:
    """Sampled plants and the vibration the shaper leaves on each.

    Attributes
    ----------
    frequencies, damping_ratios : ndarray, shape (n, n_modes)
        The sampled modes (Hz, ratio).
    vibrations : ndarray, shape (n, n_modes)
        ``V`` of each mode (design.md §1: the fraction of an unshaped step's vibration).
    """

    frequencies: np.ndarray
    damping_ratios: np.ndarray
    vibrations: np.ndarray

    @property
    def worst(self) -> np.ndarray:
        """Per plant, the largest vibration over its modes, shape (n,)."""
        return self.vibrations.max(axis=1)

    def quantile(self, q) -> np.ndarray | float:
        """Quantiles of :attr:`worst`.

        Parameters
        ----------
        q : float or array_like of float
            Probabilities in ``[0, 1]`` (0.95 is the vibration 95 % of the plants stay below).

        Returns
        -------
        float or ndarray
            Worst vibrations ``V`` (fractions of an unshaped step's), shaped like ``q``.
        """
        return np.quantile(self.worst, q)

    def probability_below(self, tolerance: float, confidence: float = 0.95):
        """Fraction of plants with worst vibration <= ``tolerance`` and its Wilson interval.

        The score interval of Wilson (1927), which stays inside [0, 1] and is sound also when
        every sample passes.

        Parameters
        ----------
        tolerance : float
            Vibration threshold ``Vtol``, a fraction of an unshaped step's (0.05 is 5 %).
        confidence : float
            Two-sided confidence level of the interval, in (0, 1).

        Returns
        -------
        p, low, high : float
            The observed fraction of plants at or below ``tolerance`` and the interval's ends.

        Raises
        ------
        ValueError
            For ``confidence`` outside (0, 1).
        """
        from scipy.special import ndtri

        if not 0 < confidence < 1:
            raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
        n = self.worst.size
        p = float(np.mean(self.worst <= tolerance))
        zq = float(ndtri(0.5 + confidence / 2))
        centre = (p + zq**2 / (2 * n)) / (1 + zq**2 / n)
        half = zq / (1 + zq**2 / n) * math.sqrt(p * (1 - p) / n + zq**2 / (4 * n**2))
        return p, max(0.0, centre - half), min(1.0, centre + half)

    def summary(self, tolerance: float | None = None) -> dict:
        """Plain numbers: ``n``, ``mean``, ``median``, ``p95``, ``p99``, ``max`` of
        :attr:`worst` and, with a tolerance, ``probability_below`` as ``(p, low, high)``.

        Parameters
        ----------
        tolerance : float, optional
            Vibration threshold for :meth:`probability_below` (95 % interval); None leaves the
            entry out.
        """
        worst = self.worst
        out = {
            "n": int(worst.size),
            "mean": float(worst.mean()),
            "median": float(np.median(worst)),
            "p95": float(np.quantile(worst, 0.95)),
            "p99": float(np.quantile(worst, 0.99)),
            "max": float(worst.max()),
        }
        if tolerance is not None:
            out["probability_below"] = self.probability_below(tolerance)
        return out


def _sample_chunk(task, shaper: dict, distribution: tuple) -> tuple:
    """One chunk of plants: draw them from its own stream and evaluate ``V`` (on a worker)."""
    from ..sensitivity import residual_vibration
    from ..shaper import Shaper

    (entropy, spawn_key, size) = task
    rng = np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=spawn_key))
    f, z = PlantDistribution(distribution).sample(size, rng)
    v = np.asarray(residual_vibration(Shaper.from_dict(shaper), f, z), dtype=float)
    return f, z, v.reshape(f.shape)


def _sample_chunks(tasks, shaper, distribution) -> list:
    return [_sample_chunk(t, shaper, distribution) for t in tasks]


def robustness(
    shaper,
    plant_distribution,
    n: int = 10_000,
    *,
    seed: int = 0,
    client=None,
    workers: int | None = None,
    chunk_samples: int = CHUNK_SAMPLES,
) -> RobustnessResult:
    """Residual vibration of ``shaper`` over ``n`` plants drawn from ``plant_distribution``.

    Parameters
    ----------
    shaper : Shaper or dict
        The shaper (a dict as in a batch table's ``shaper`` column).
    plant_distribution : PlantDistribution or dict
        See the module documentation.
    n : int
        Number of plants.
    seed : int
        Seed of the random streams; the same seed gives the same plants wherever chunks run.
    client, workers
        As in :func:`shapedesign.batch.run`; by default small studies run in this process.
    chunk_samples : int
        Plants per task.

    Returns
    -------
    RobustnessResult

    Raises
    ------
    ValueError
        Naming ``n``, ``chunk_samples`` or the field of ``plant_distribution`` that is wrong.
    RuntimeError
        When a chunk could not be evaluated on the cluster (no sample is dropped silently).

    Examples
    --------
    >>> import shapedesign as sd
    >>> spread = {"modes": [{"frequency": {"normal": {"mean": 1.0, "std": 0.05}}}]}
    >>> study = sd.batch.robustness(sd.library.zvd(1.0), spread, n=2000)
    >>> study.summary(tolerance=0.05)["probability_below"][0] > 0.9
    True
    """
    from ..shaper import Shaper
    from .engine import execute

    for name, value in (("n", n), ("chunk_samples", chunk_samples)):
        if isinstance(value, bool) or int(value) != value or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    distribution = PlantDistribution.from_dict(plant_distribution)
    if isinstance(shaper, Shaper):
        shaper = shaper.to_dict()
    Shaper.from_dict(shaper)  # fail here, not on a worker
    sizes = [min(chunk_samples, n - start) for start in range(0, int(n), int(chunk_samples))]
    tasks = [(int(seed), (k,), size) for k, size in enumerate(sizes)]
    results: dict = {}

    def done(chunk, out):
        results.update(zip((t[1] for t in chunk), out, strict=True))

    def failed(chunk, exc):
        raise RuntimeError(f"robustness: a chunk of plants failed on the cluster: {exc}")

    work = functools.partial(_sample_chunks, shaper=shaper, distribution=distribution.modes)
    execute(tasks, work, done, failed, client, workers, chunk_size=1)
    parts = [results[t[1]] for t in tasks]
    return RobustnessResult(*(np.concatenate([p[i] for p in parts]) for i in range(3)))
