"""Do the intervals cover the truth at their nominal rate? A seeded repeat study.

:func:`coverage_study` runs one experiment on a known "true" rig, adds independent
seeded Gaussian sensor noise ``repeats`` times, fits each noisy log from the start
guess and records, for every fitted parameter, whether its reported interval contains
the true value and its z-score (ln p̂ − ln p_true)/σ(ln p̂). A calibrated method covers
in ``confidence`` of the cases with z-scores of mean 0 and standard deviation 1.

How often a calibrated interval covers in at least k of n repeats follows from the
binomial law (:func:`probability_at_least`): for 95 % intervals, "at least 19 of 20"
happens with probability 0.74 per parameter, so a pass/fail criterion should be judged
against that, not read as a property every run must have.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.identification.excitation import SuggestedExperiment, run_on
from smehs_sym.identification.fit import identify
from smehs_sym.identification.logs import log_from_simulation
from smehs_sym.identification.request import check_noise
from smehs_sym.plant.params import RigParameters


@dataclass(frozen=True)
class CoverageStudy:
    """The outcome of :func:`coverage_study` (numbers only).

    Attributes
    ----------
    names : tuple of str
        The fitted :class:`RigParameters` fields, in column order.
    covered : numpy.ndarray
        ``(repeats, len(names))`` booleans: the reported interval contains the truth.
    z_scores : numpy.ndarray
        ``(repeats, len(names))`` (ln p̂ − ln p_true)/σ(ln p̂), 1.
    confidence : float
        The nominal level of the intervals, in (0, 1).
    statuses : tuple of str
        Ipopt's return status of every repeat's fit.
    """

    names: tuple[str, ...]
    covered: np.ndarray
    z_scores: np.ndarray
    confidence: float
    statuses: tuple[str, ...]

    @property
    def repeats(self) -> int:
        """Number of seeded repeats, 1."""
        return int(self.covered.shape[0])

    @property
    def covered_per_parameter(self) -> tuple[int, ...]:
        """Repeats whose interval covers the truth, per parameter, 1."""
        return tuple(int(c) for c in self.covered.sum(axis=0))

    @property
    def covered_total(self) -> int:
        """Covering intervals over all repeats and parameters, 1."""
        return int(self.covered.sum())

    @property
    def all_covered(self) -> int:
        """Repeats in which every parameter's interval covers, 1."""
        return int(np.all(self.covered, axis=1).sum())


def probability_at_least(k: int, n: int, p: float) -> float:
    """P(X ≥ k) for X ~ Binomial(n, p).

    Parameters
    ----------
    k : int
        The threshold, 0 ≤ k ≤ n.
    n : int
        Number of independent trials.
    p : float
        Success probability of one trial, in [0, 1].

    Returns
    -------
    float
        The probability, in [0, 1].
    """
    return float(sum(math.comb(n, j) * p ** j * (1.0 - p) ** (n - j)
                     for j in range(max(k, 0), n + 1)))


def coverage_study(experiment: SuggestedExperiment, truth: RigParameters,
                   start: RigParameters, fit: Sequence[str], repeats: int, *,
                   noise: Mapping[str, float] | None = None, first_seed: int = 0,
                   confidence: float = 0.95) -> CoverageStudy:
    """Fit ``repeats`` noisy logs of one experiment and check every interval.

    Parameters
    ----------
    experiment : SuggestedExperiment
        The experiment, e.g. from
        :func:`~smehs_sym.identification.excitation.suggest_experiment`.
    truth : RigParameters
        The rig the logs come from (its values are what the intervals must contain).
    start : RigParameters
        The start guess of every fit.
    fit : sequence of str
        The fitted fields.
    repeats : int
        Number of noise realisations, ≥ 1; seeds ``first_seed ... first_seed +
        repeats − 1`` of :func:`numpy.random.default_rng`.
    noise : mapping, optional
        Noise standard deviations of x_L (m), p1, p2 (Pa), used both to make the logs
        and as the fit's weights (default
        :data:`~smehs_sym.identification.request.DEFAULT_NOISE`).
    first_seed : int
        The first seed.
    confidence : float
        Level of the intervals, in (0, 1).

    Returns
    -------
    CoverageStudy
        Coverage and z-scores per repeat and parameter, and the solver statuses.

    Raises
    ------
    ValueError
        ``repeats`` < 1, or a bad fit request (from
        :func:`~smehs_sym.identification.fit.identify`).
    """
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be a positive integer")
    sigma = check_noise(noise)
    scale = np.array([sigma[n] for n in ("x_L", "p1", "p2")])
    clean = log_from_simulation(run_on(experiment, truth))
    covered, z, statuses = [], [], []
    for seed in range(first_seed, first_seed + repeats):
        rng = np.random.default_rng(seed)
        noisy = clean.measurements + rng.normal(size=clean.measurements.shape) * scale
        log = dataclasses.replace(clean, name=f"seed {seed}", measurements=noisy)
        result = identify([log], fit, start, noise=sigma, confidence=confidence)
        statuses.append(str(result.solver.status))
        true = [getattr(truth, p.name) for p in result.parameters]
        covered.append([p.contains(t) for p, t in zip(result.parameters, true)])
        z.append([math.log(p.value / t) / p.relative_standard_error
                  for p, t in zip(result.parameters, true)])
    return CoverageStudy(tuple(p.name for p in result.parameters), np.array(covered),
                         np.array(z), confidence, tuple(statuses))
