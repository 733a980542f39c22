"""Offline tuning of a controller's gains, with a held-out check.

The paper set its learning rates by trial and error (Remarks 2 and 4). This tuner does the trial
and error systematically: a grid of candidates, every candidate and the defaults run on a
*training* scenario through the sweep machinery (any executor, saved and resumable), and the best
by training score is then run, with the defaults, on a *held-out* scenario with another trajectory
and payload. Only the held-out numbers say whether the tuning generalizes.

Candidates: for the NNSMC, :func:`candidate_grid` (a factor on the slope rows ``lambda1,
lambda2`` and on the gain rows ``k1, k2, k3`` of :func:`default_learning_rates`, and the two dead
zones ``epsilon_s`` and ``epsilon_e``) with :func:`tune_learning_rates`; for any registered
controller, :func:`gain_grid` over its constructor's gains with :func:`tune_gains` (e.g. the
super-twisting SMC's ``k1`` and ``k2``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import tempfile
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.controllers.adaptation import GAIN_DEAD_ZONE, SLOPE_DEAD_ZONE
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.scenario.scenario import Scenario, load_scenario
from nnsmc_pin.sweep.builder import make_sweep
from nnsmc_pin.sweep.controller_entry import ControllerEntry
from nnsmc_pin.sweep.runner import run_sweep
from nnsmc_pin.sweep.table import run_scores
from nnsmc_pin.trajectory import SinusoidalReference

DEFAULT_LABEL = "nnsmc-default"
"""Label of the untuned NNSMC (default rates and dead zones) in the tuner's sweeps; another
controller's defaults are ``"<name>-default"``."""


@dataclass(frozen=True)
class Candidate:
    """One learning-rate setting.

    Attributes:
        slope_rate_scale: Factor on the default rates of ``lambda1, lambda2`` [-].
        gain_rate_scale: Factor on the default rates of ``k1, k2, k3`` [-].
        gain_dead_zone: epsilon_s [rad^2].
        slope_dead_zone: epsilon_e [rad^2].
    """

    slope_rate_scale: float = 1.0
    gain_rate_scale: float = 1.0
    gain_dead_zone: float = GAIN_DEAD_ZONE
    slope_dead_zone: float = SLOPE_DEAD_ZONE
    controller = "nnsmc"

    @property
    def label(self) -> str:
        """Name of the candidate in the sweep table."""
        return (
            f"nnsmc[s{self.slope_rate_scale:g}/g{self.gain_rate_scale:g}/"
            f"es{self.gain_dead_zone:.3g}/ee{self.slope_dead_zone:.3g}]"
        )

    def entry(self, base_gains: dict | None = None, label: str | None = None) -> ControllerEntry:
        """The sweep controller entry, over the scenario's NNSMC gains ``base_gains``."""
        gains = {**(base_gains or {}), **dataclasses.asdict(self)}
        return ControllerEntry.make(label or self.label, "nnsmc", gains)


@dataclass(frozen=True)
class GainCandidate:
    """One setting of a registered controller's gains (its constructor's keyword arguments).

    Attributes:
        controller: The registered name, e.g. ``"super_twisting"``.
        gains: ``(name, value)`` pairs, e.g. ``(("k1", 10.0), ("k2", 500.0))``.
    """

    controller: str
    gains: tuple[tuple[str, float], ...]

    @property
    def label(self) -> str:
        """Name of the candidate in the sweep table, e.g. ``super_twisting[k1=10/k2=500]``."""
        return f"{self.controller}[{'/'.join(f'{k}={v:g}' for k, v in self.gains)}]"

    def entry(self, base_gains: dict | None = None, label: str | None = None) -> ControllerEntry:
        """The sweep controller entry, over the scenario's gains ``base_gains``."""
        gains = {**(base_gains or {}), **dict(self.gains)}
        return ControllerEntry.make(label or self.label, self.controller, gains)


def gain_grid(controller: str, **axes: Sequence[float]) -> list[GainCandidate]:
    """The Cartesian product of gain values, e.g. ``gain_grid("super_twisting", k1=..., k2=...)``."""
    names = tuple(axes)
    return [
        GainCandidate(controller, tuple(zip(names, (float(v) for v in values), strict=True)))
        for values in itertools.product(*(axes[name] for name in names))
    ]


@dataclass(frozen=True)
class TuningResult:
    """The tuner's outcome. Scores are the sweep scores (:func:`run_scores`), e.g. RMSE [rad].

    Attributes:
        metric: Metric of the score.
        train: Training scenario name.
        holdout: Held-out scenario name.
        candidates: Every candidate with its training score, best first.
        default_train: Training score of the defaults.
        default_holdout: Held-out score of the defaults.
        best_holdout: Held-out score of the best training candidate.
    """

    metric: str
    train: str
    holdout: str
    candidates: tuple[tuple[Candidate | GainCandidate, float], ...]
    default_train: float
    default_holdout: float
    best_holdout: float

    @property
    def best(self) -> Candidate | GainCandidate:
        """The candidate with the lowest training score."""
        return self.candidates[0][0]

    @property
    def best_train(self) -> float:
        """Training score of :attr:`best`."""
        return self.candidates[0][1]

    def report(self) -> str:
        """Train and held-out scores against the defaults, in [deg] for RMSE."""
        unit, to = ("deg", math.degrees) if self.metric in ("rmse", "max_abs") else ("SI", float)

        def change(new: float, old: float) -> str:
            return f"{100.0 * (new / old - 1.0):+.1f} %" if math.isfinite(new / old) else "n/a"

        lines = [
            f"Tuning of {self.best.controller}, score {self.metric} [{unit}] (rss over joints, "
            "whole run)",
            f"  train scenario   {self.train!r}: default {to(self.default_train):.5g}, best "
            f"{to(self.best_train):.5g} ({change(self.best_train, self.default_train)})",
            f"  held-out scenario {self.holdout!r}: default {to(self.default_holdout):.5g}, best "
            f"{to(self.best_holdout):.5g} ({change(self.best_holdout, self.default_holdout)})",
            f"  best: {self.best}",
            "  candidates by training score:",
        ]
        lines += [f"    {to(score):10.5g}  {c.label}" for c, score in self.candidates]
        if self.best_holdout >= self.default_holdout:
            lines.append("  The tuned setting does NOT beat the defaults on the held-out scenario.")
        return "\n".join(lines)


def candidate_grid(
    slope_rate_scales: Sequence[float] = (1.0,),
    gain_rate_scales: Sequence[float] = (1.0,),
    gain_dead_zones: Sequence[float] = (GAIN_DEAD_ZONE,),
    slope_dead_zones: Sequence[float] = (SLOPE_DEAD_ZONE,),
) -> list[Candidate]:
    """The Cartesian product of the four settings."""
    return [
        Candidate(float(a), float(b), float(c), float(d))
        for a, b, c, d in itertools.product(
            slope_rate_scales, gain_rate_scales, gain_dead_zones, slope_dead_zones
        )
    ]


def holdout_scenario(base: Scenario | str = "paper-exp", duration: float | None = None) -> Scenario:
    """A held-out variant of ``base``: another trajectory and a 3.5 kg payload at 40 % of the run.

    The trajectory keeps ``q2 + q3`` between 35 and 115 deg, away from the vertical pose where the
    1 kHz sampled loop is unstable (see :mod:`nnsmc_pin.simulation.simulator`).
    """
    base = load_scenario(base) if isinstance(base, str) else base
    duration = base.duration if duration is None else duration
    reference = SinusoidalReference.from_degrees(
        np.array([0.0, 30.0, 45.0]),
        np.array([40.0, 15.0, 25.0]),
        np.array([4.0, 6.0, 8.0]),
        np.array([0.0, 0.0, 90.0]),
    )
    return dataclasses.replace(
        base,
        name=f"{base.name}-holdout",
        description="held-out trajectory, payload 0 -> 3.5 kg at 40 % of the run",
        duration=duration,
        reference=reference,
        payload=PayloadSchedule(np.array([0.0, 0.4 * duration]), np.array([0.0, 3.5])),
    )


def tune_learning_rates(
    train: Scenario | str,
    holdout: Scenario | str,
    candidates: Sequence[Candidate],
    **options: Any,
) -> TuningResult:
    """Rank NNSMC learning-rate ``candidates`` (:func:`candidate_grid`): :func:`tune_gains`."""
    return tune_gains(train, holdout, candidates, **options)


def tune_gains(
    train: Scenario | str,
    holdout: Scenario | str,
    candidates: Sequence[Candidate | GainCandidate],
    *,
    train_duration: float | None = None,
    holdout_duration: float | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    out: str | os.PathLike[str] | None = None,
    metric: str = "rmse",
    window: str = "whole",
) -> TuningResult:
    """Rank ``candidates`` on ``train`` and check the best against the defaults on ``holdout``.

    The candidates set gains of one controller over the scenario's ``[controllers.NAME]`` table;
    its defaults run as ``"<name>-default"``.

    Args:
        train: Training scenario (or its name); its payload schedule is kept.
        holdout: Held-out scenario, e.g. :func:`holdout_scenario`.
        candidates: Settings to try, e.g. :func:`gain_grid` or :func:`candidate_grid`.
        train_duration: Simulated time of the training runs [s]; the scenario's by default.
        holdout_duration: Simulated time of the held-out runs [s]; the scenario's by default.
        executor: Where to run; a local process pool by default (see :func:`run_sweep`).
        workers: Processes of the default pool.
        out: Directory for the two sweeps (``train/``, ``holdout/``), which makes the tuning
            resumable; a temporary directory when None.
        metric: Metric of the score (:data:`~nnsmc_pin.sweep.table.JOINT_COMBINATION`).
        window: Metric window.

    Raises:
        ConfigurationError: No candidate, or candidates of different controllers.
    """
    train = load_scenario(train) if isinstance(train, str) else train
    holdout = load_scenario(holdout) if isinstance(holdout, str) else holdout
    if not candidates:
        raise ConfigurationError(
            f"tune_gains needs at least one candidate, got {candidates!r}: build them with "
            "gain_grid(name, gain=(...), ...) or, for the NNSMC, candidate_grid(...)."
        )
    controllers = {c.controller for c in candidates}
    if len(controllers) != 1:
        raise ConfigurationError(
            f"tune_gains tunes one controller at a time, got candidates of {sorted(controllers)}: "
            "call it once per controller, each with that controller's candidates."
        )
    (controller,) = controllers
    default_label = f"{controller}-default"

    def default(gains: dict) -> ControllerEntry:
        return ControllerEntry.make(default_label, controller, dict(gains))

    with tempfile.TemporaryDirectory(prefix="nnsmc-tune-") as scratch:
        root = Path(out) if out is not None else Path(scratch)
        base_gains = train.controllers.get(controller, {})
        entries = [default(base_gains)] + [c.entry(base_gains) for c in candidates]
        spec = make_sweep(train, entries, duration=train_duration, name="tune-train")
        outcome = run_sweep(spec, root / "train", executor, workers=workers)
        scores = dict(
            zip((r.run.controller for r in outcome.records), run_scores(outcome.records, metric, window))
        )
        ranked = sorted(((c, scores[c.label]) for c in candidates), key=lambda item: item[1])
        best = ranked[0][0]
        holdout_gains = holdout.controllers.get(controller, {})
        check = make_sweep(
            holdout,
            [default(holdout_gains), best.entry(holdout_gains)],
            duration=holdout_duration,
            name="tune-holdout",
        )
        held = run_sweep(check, root / "holdout", executor, workers=workers)
        held_scores = run_scores(held.records, metric, window)
    return TuningResult(
        metric=metric,
        train=train.name,
        holdout=holdout.name,
        candidates=tuple(ranked),
        default_train=scores[default_label],
        default_holdout=held_scores[0],
        best_holdout=held_scores[1],
    )
