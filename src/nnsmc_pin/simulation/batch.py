"""Many runs of one robot in lockstep: the batched twin of :func:`simulate`.

Runs share the scenario's reference, mode, control period and integrator settings; each run has
its own controller (class, gains, nominal model) and its own plant (payload schedule, friction).
States are joint-major arrays of shape (nv, B), one column per run, the layout of Pinocchio's
``*InParallel`` functions:

* the plant's forward dynamics goes through ``pin.abaInParallel``, with one :class:`pin.ModelPool`
  per distinct plant model (payload level); runs are grouped by the model they are on at each
  control instant, so runs may differ in payload mass and step time;
* the controllers' model terms go through ``pin.rneaInParallel``
  (:mod:`nnsmc_pin.controllers.batched`), one pool per distinct nominal model.

The arithmetic is the scalar path's, operation by operation, so the runs agree with
:func:`simulate` to rounding:

* ``"sampled"``: the zero-order-hold loop with ``substeps`` RK4 steps, all runs in step;
* ``"continuous"`` with :class:`FixedStepRK4`: the scalar integrator's ``advance`` on the batch;
* ``"continuous"`` with :class:`DormandPrince45`: *masked lockstep*. Each run keeps its own step
  size, as the scalar integrator does. In each iteration every run that has not yet reached the
  end of the control interval attempts one step with its own ``h``; the error control accepts or
  rejects per run. When every run has reached the control instant, the adaptation steps for all.
  So each run follows exactly the step-size sequence it would follow alone; the iterations per
  interval are those of the run that needs most.

What differs from the scalar path at the level of rounding: ``G^(q)`` is ``rnea(q, 0, 0)`` and
``diag(M^-1)`` comes from ``aba`` (not ``computeGeneralizedGravity`` / ``computeMinverse``), and
sums over stages and joints are taken in another order. A step accepted with a scaled error within
about 1e-16 of 1 could then flip; we have not seen it happen.

Divergence does not stop the batch: a run whose logged sample leaves :class:`DivergenceLimits` or
whose adaptive step falls below ``min_step`` is recorded in :attr:`BatchResult.errors` with the
:class:`SimulationDivergedError` the scalar path would raise, its later rows are NaN, and the other
runs go on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.batched import BatchedController, batch_controllers, threads_for
from nnsmc_pin.exceptions import ConfigurationError, SimulationDivergedError
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.simulation.integrators import (
    DP45_A,
    DP45_C,
    DP45_E,
    DormandPrince45,
    FixedStepRK4,
    Integrator,
    integrator_from_table,
    rk4_step,
)
from nnsmc_pin.simulation.plant import Plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.scenario import Scenario
from nnsmc_pin.simulation.simulator import (
    DIVERGENCE_HINT,
    DivergenceLimits,
    build_plant,
    run_timing,
)
from nnsmc_pin.trajectory import ReferenceSample, SinusoidalReference, reference_table

Batch = NDArray[np.float64]
Index = NDArray[np.intp] | None
"""Global run indices of the columns at hand, or None for all runs in order."""

_Scalar = TypeVar("_Scalar", bound=np.generic)


@dataclass
class BatchResult:
    """The runs of one :func:`simulate_batch` call, in the order of its controllers.

    Attributes:
        results: One logged run each; rows after a divergence are NaN.
        errors: The divergence of each run, or None if it ran to the end.
        accepted: Accepted integration steps per run. Shape (B,).
        rejected: Rejected steps per run (adaptive integrator only). Shape (B,).
    """

    results: list[SimulationResult]
    errors: list[SimulationDivergedError | None]
    accepted: NDArray[np.int64]
    rejected: NDArray[np.int64]

    @property
    def diverged(self) -> NDArray[np.bool_]:
        """Which runs diverged. Shape (B,)."""
        return np.array([error is not None for error in self.errors])


def _groups(keys: NDArray[np.intp], count: int) -> list[tuple[int, NDArray[np.intp] | None]]:
    """``(key, positions)`` per key present; positions None when one key covers everything."""
    first = int(keys[0])
    if count == 1 or not np.any(keys != first):
        return [(first, None)]
    return [(int(key), np.flatnonzero(keys == key)) for key in np.unique(keys)]


def _take(values: NDArray[_Scalar], columns: NDArray[np.intp] | None) -> NDArray[_Scalar]:
    return values if columns is None or values.shape[-1] == 1 else values[..., columns]


class _BatchPlant:
    """The plants of all runs: one pool per distinct model, friction per run."""

    def __init__(self, plants: Sequence[Plant], steps: int, dt: float, num_threads: int):
        self.num_threads = num_threads
        self.models: list[pin.Model] = []
        self.level_models: list[list[int]] = []
        for plant in plants:
            ids = []
            for level in plant.levels:
                model = level.model
                for i, known in enumerate(self.models):
                    if known is model or known == model:
                        ids.append(i)
                        break
                else:
                    self.models.append(model)
                    ids.append(len(self.models) - 1)
            self.level_models.append(ids)
        self.pools = [pin.ModelPool(model, num_threads) for model in self.models]
        self.viscous = np.stack([p.friction.viscous for p in plants], axis=-1)
        self.coulomb = np.stack([p.friction.coulomb for p in plants], axis=-1)
        # A payload switch takes effect at the first control instant at or after its time.
        self.switch_steps = [
            [math.ceil(t / dt - 1e-9) for t in p.payload.times] + [steps + 1] for p in plants
        ]
        self.level = np.zeros(len(plants), dtype=np.intp)
        self.model_of_run = np.array([ids[0] for ids in self.level_models], dtype=np.intp)

    def set_step(self, k: int) -> None:
        """Move every run to the payload level of control step ``k``."""
        for run, switches in enumerate(self.switch_steps):
            while k >= switches[self.level[run] + 1]:
                self.level[run] += 1
                self.model_of_run[run] = self.level_models[run][self.level[run]]

    def accel(self, q: Batch, v: Batch, tau: Batch, index: Index) -> Batch:
        """Joint accelerations [rad/s^2] of the runs ``index``, as :meth:`Plant.accel`."""
        tau = tau - _take(self.viscous, index) * v - _take(self.coulomb, index) * np.sign(v)
        keys = self.model_of_run if index is None else self.model_of_run[index]
        parts = _groups(keys, len(self.models))
        if parts[0][1] is None:
            pool = self.pools[parts[0][0]]
            return pin.abaInParallel(threads_for(self.num_threads, q.shape[1]), pool, q, v, tau).reshape(
                q.shape
            )
        a = np.empty_like(q)
        for key, cols in parts:
            assert cols is not None  # several keys: each has its positions (one key returned above)
            a[:, cols] = pin.abaInParallel(
                threads_for(self.num_threads, cols.size),
                self.pools[key],
                q[:, cols],
                v[:, cols],
                tau[:, cols],
            ).reshape(q.shape[0], cols.size)
        return a


class _BatchControl:
    """Dispatches columns to the batched laws that own them."""

    def __init__(self, laws: list[BatchedController], runs: int):
        self.laws = laws
        self.group = np.empty(runs, dtype=np.intp)
        self.position = np.empty(runs, dtype=np.intp)
        for g, law in enumerate(laws):
            self.group[law.runs] = g
            self.position[law.runs] = np.arange(law.runs.size)

    def _parts(self, index: Index) -> list[tuple[BatchedController, NDArray[np.intp] | None, Index]]:
        if index is None:
            if len(self.laws) == 1:
                return [(self.laws[0], None, None)]
            return [(law, law.runs, None) for law in self.laws]
        return [
            (self.laws[g], cols, self.position[index if cols is None else index[cols]])
            for g, cols in _groups(self.group[index], len(self.laws))
        ]

    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, index: Index) -> Batch:
        parts = self._parts(index)
        if parts[0][1] is None:
            law, _, members = parts[0]
            return law.torque(t, q, v, ref, members)
        tau = np.empty_like(q)
        for law, cols, members in parts:
            sub = ReferenceSample(*(_take(x, cols) for x in ref))
            tau[:, cols] = law.torque(_take(t, cols), q[:, cols], v[:, cols], sub, members)
        return tau

    def update(
        self, t: float, q: Batch, v: Batch, ref: ReferenceSample, tau: Batch, index: Index
    ) -> None:
        for law, cols, members in self._parts(index):
            if cols is None:
                law.update(t, q, v, ref, tau, members)
            else:
                sub = ReferenceSample(*(_take(x, cols) for x in ref))
                law.update(t, q[:, cols], v[:, cols], sub, tau[:, cols], members)


def _batch_reference(reference: object) -> Callable[[Batch], ReferenceSample]:
    """``t -> ReferenceSample`` for times of shape (m,), each field shape (n, m)."""
    if isinstance(reference, SinusoidalReference):
        return reference.sampler(batch=True)

    def sampled(t: Batch) -> ReferenceSample:
        samples = [reference(float(x)) for x in t]  # type: ignore[operator]
        return ReferenceSample(*(np.stack([s[i] for s in samples], axis=1) for i in range(3)))

    return sampled


def simulate_batch(
    scenario: Scenario,
    controllers: Sequence[Controller],
    *,
    plants: Plant | Sequence[Plant] | None = None,
    mode: str | None = None,
    dt: float | None = None,
    duration: float | None = None,
    substeps: int | None = None,
    integrator: Integrator | None = None,
    log_period: float | None = None,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    limits: DivergenceLimits | None = None,
    freeze_adaptation: bool = False,
    num_threads: int = 2,
) -> BatchResult:
    """Run ``B = len(controllers)`` closed loops of one robot in lockstep.

    Arguments mean what they mean for :func:`simulate`; those left at None take the scenario's
    value. The measurement model is not supported (the true state is fed back).

    Args:
        scenario: Reference, default payload and friction, mode, period and integrator.
        controllers: One controller per run, each of class ``PDController``,
            ``PDGravityController``, ``SlidingModeController`` or ``NeuralSlidingModeController``
            (with its default ``ModelSensitivity``), built with the run's ``dt``. They are reset
            first; the batched laws copy their gains, so the objects themselves do not change.
        plants: The true plant of every run (a sequence of B), or one plant for all; by default
            :func:`build_plant` of the scenario. Plants may differ in payload schedule and
            friction; runs on equal models share a pool.
        mode: ``"sampled"`` or ``"continuous"``.
        dt: Control period [s].
        duration: Simulated time [s], a whole multiple of ``dt``.
        substeps: RK4 steps per control period in sampled mode.
        integrator: :class:`DormandPrince45` or :class:`FixedStepRK4` (its settings are read;
            its ``stats`` are not updated).
        log_period: Spacing of the logged samples [s], an integer multiple of ``dt``.
        q0: Initial positions [rad], shape (nv,) or (B, nv); ``q_d(0)`` by default.
        v0: Initial velocities [rad/s], likewise; ``qdot_d(0)`` by default.
        limits: Divergence bounds.
        freeze_adaptation: Skip the adaptation steps.
        num_threads: Threads of ``abaInParallel`` / ``rneaInParallel``, >= 1.

    Returns:
        The runs, their divergences and step counts.

    Raises:
        ConfigurationError: Bad arguments, a controller without a batched law, or a scenario
            with a measurement model.
    """
    count = len(controllers)
    if count < 1:
        raise ConfigurationError("simulate_batch needs at least one controller.")
    if isinstance(num_threads, bool) or not isinstance(num_threads, int) or num_threads < 1:
        raise ConfigurationError(f"num_threads must be an integer >= 1, got {num_threads!r}.")
    mode, dt, duration, steps, log_period, every, substeps = run_timing(
        scenario, mode, dt, duration, log_period, substeps
    )
    if scenario.measurement is not None:
        raise ConfigurationError(
            f"Scenario {scenario.name!r} has a [measurement] table; the batched simulator feeds "
            "back the true state. Remove the table or use simulate()."
        )
    for run, controller in enumerate(controllers):
        if not math.isclose(controller.dt, dt, rel_tol=1e-9):
            raise ConfigurationError(
                f"Controller {run} ({type(controller).__name__}) was built with dt="
                f"{controller.dt} s but the control period is dt={dt} s; build it with dt={dt}."
            )
    if mode == "continuous":
        if integrator is None:
            integrator = integrator_from_table(scenario.integrator or {})
        if not isinstance(integrator, (DormandPrince45, FixedStepRK4)):
            raise ConfigurationError(
                f"simulate_batch supports DormandPrince45 and FixedStepRK4, got {integrator!r}."
            )
        integrator.check_period(dt)
    first_step = getattr(integrator, "first_step", None)
    carried_steps = np.full(count, np.nan if first_step is None else first_step)
    if plants is None:
        plants = build_plant(scenario, load_robot(scenario.robot))
    plant_list = [plants] * count if isinstance(plants, Plant) else list(plants)
    if len(plant_list) != count:
        raise ConfigurationError(
            f"Got {len(plant_list)} plants for {count} controllers; pass one plant or one per run."
        )
    nv = plant_list[0].nv
    if scenario.reference.dof != nv or any(p.nv != nv for p in plant_list):
        raise ConfigurationError(
            f"Scenario {scenario.name!r} has a {scenario.reference.dof}-joint reference; every "
            f"plant must have that many joints."
        )
    limits = limits or DivergenceLimits()
    for controller in controllers:
        controller.reset()
    control = _BatchControl(batch_controllers(controllers, num_threads), count)
    plant = _BatchPlant(plant_list, steps, dt, num_threads)

    q_table, v_table, a_table = reference_table(scenario.reference, np.arange(steps) * dt)
    q = _initial(q0, q_table[0], count, nv, "q0")
    v = _initial(v0, v_table[0], count, nv, "v0")

    rows = (steps + every - 1) // every
    log = _BatchLog(rows, nv, count, control.laws)
    errors: list[SimulationDivergedError | None] = [None] * count
    accepted = np.zeros(count, dtype=np.int64)
    rejected = np.zeros(count, dtype=np.int64)
    live: Index = None  # the runs still going; None while all are
    adapt = not freeze_adaptation

    def kill(runs: Sequence[int], found: list[SimulationDivergedError]) -> Index:
        for run, error in zip(runs, found):
            errors[run] = error
        alive = np.flatnonzero([e is None for e in errors])
        return None if alive.size == count else alive

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        reference = _batch_reference(scenario.reference)
        for k in range(steps):
            if live is not None and live.size == 0:
                break
            t = k * dt
            ref = ReferenceSample(q_table[k][:, None], v_table[k][:, None], a_table[k][:, None])
            plant.set_step(k)
            qs, vs = _take(q, live), _take(v, live)
            times = np.full(count if live is None else live.size, t)
            tau = control.torque(times, qs, vs, ref, live)
            if mode == "sampled":
                if adapt:
                    control.update(t, qs, vs, ref, tau, live)
            if k % every == 0:
                row = k // every
                log.record(row, qs, vs, tau, live)
                bad, found = log.check(row, limits, live, plant_list, every * dt)
                if bad:
                    keep = np.isin(np.arange(count) if live is None else live, bad, invert=True)
                    live = kill(bad, found)
                    if live is not None and live.size == 0:
                        break
                    qs, vs, tau = qs[:, keep], vs[:, keep], tau[:, keep]
            if mode == "sampled":
                h = dt / substeps

                def held(t_stage: float, q_: Batch, v_: Batch, tau_: Batch = tau) -> Batch:
                    return plant.accel(q_, v_, tau_, live)

                for i in range(substeps):
                    qs, vs = rk4_step(held, t + i * h, qs, vs, h)
                accepted[live if live is not None else slice(None)] += substeps
            else:
                a0 = plant.accel(qs, vs, tau, live)
                if isinstance(integrator, FixedStepRK4):
                    index = live

                    def closed_loop(t_stage: float, q_: Batch, v_: Batch) -> Batch:
                        stage_times = np.full(q_.shape[1], t_stage)
                        ref_ = reference(stage_times[:1])
                        return plant.accel(
                            q_, v_, control.torque(stage_times, q_, v_, ref_, index), index
                        )

                    q_next, v_next = integrator.advance(closed_loop, t, (k + 1) * dt, qs, vs, a0)
                    accepted[live if live is not None else slice(None)] += max(
                        1, round(dt / integrator.step)
                    )
                else:
                    assert isinstance(integrator, DormandPrince45)
                    q_next, v_next, failed, found = _dp45_interval(
                        integrator,
                        control,
                        plant,
                        reference,
                        t,
                        (k + 1) * dt,
                        qs,
                        vs,
                        a0,
                        live,
                        count,
                        accepted,
                        rejected,
                        carried_steps,
                    )
                    if failed:
                        survivors = np.isin(
                            np.arange(count) if live is None else live, failed, invert=True
                        )
                        q_next, v_next = q_next[:, survivors], v_next[:, survivors]
                        qs, vs, tau = qs[:, survivors], vs[:, survivors], tau[:, survivors]
                        live = kill(failed, found)
                        if live is not None and live.size == 0:
                            break
                if adapt:
                    control.update(t, qs, vs, ref, tau, live)
                qs, vs = q_next, v_next
            if live is None:
                q, v = qs, vs
            else:
                q[:, live], v[:, live] = qs, vs

    ref_rows = np.arange(rows) * every
    results = []
    for run, controller in enumerate(controllers):
        switches = plant.switch_steps[run]
        level_of_row = np.searchsorted(switches, ref_rows, side="right") - 1
        results.append(
            SimulationResult(
                t=cast(Batch, ref_rows * dt),
                q=log.q[:, :, run].copy(),
                v=log.v[:, :, run].copy(),
                q_ref=q_table[ref_rows],
                v_ref=v_table[ref_rows],
                tau=log.tau[:, :, run].copy(),
                payload_mass=plant_list[run].payload.masses[level_of_row],
                gains=log.gains_of(run),
                controller=getattr(controller, "name", type(controller).__name__),
                scenario=scenario.name,
                dt=dt,
                mode=mode,
                log_period=every * dt,
            )
        )
    return BatchResult(results, errors, accepted, rejected)


def _initial(value: ArrayLike | None, default: Batch, count: int, nv: int, name: str) -> Batch:
    if value is None:
        return np.repeat(default[:, None], count, axis=1)
    array = np.asarray(value, dtype=float)
    if array.shape == (nv,):
        array = np.repeat(array[:, None], count, axis=1)
    elif array.shape == (count, nv):
        array = np.ascontiguousarray(array.T)
    else:
        raise ConfigurationError(
            f"{name} must have shape ({nv},) or ({count}, {nv}), got {array.shape}."
        )
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"{name} must be finite, got {value!r}.")
    return array


def _dp45_interval(
    integrator: DormandPrince45,
    control: _BatchControl,
    plant: _BatchPlant,
    reference: Callable[[Batch], ReferenceSample],
    t0: float,
    t_end: float,
    q: Batch,
    v: Batch,
    a: Batch,
    live: Index,
    count: int,
    accepted: NDArray[np.int64],
    rejected: NDArray[np.int64],
    carried: Batch,
) -> tuple[Batch, Batch, list[int], list[SimulationDivergedError]]:
    """:meth:`DormandPrince45.advance` over ``[t0, t_end]`` for every live run, masked lockstep.

    ``carried`` holds each run's step size, carried from one interval to the next as the scalar
    integrator carries its own; it is updated in place (NaN: no step taken yet).

    Returns:
        ``(q, v)`` at ``t_end`` for the live runs (failed runs hold their last state), the
        global indices of the runs whose error control failed, and their errors.
    """
    n = q.shape[0]
    m = q.shape[1]
    runs = np.arange(count) if live is None else live
    rtol, max_step = integrator.rtol, integrator.max_step
    atol = np.repeat(integrator.atol, n)[:, None]
    y = np.concatenate((q, v))
    stages = np.empty((7, 2 * n, m))
    stages[0, :n] = v
    stages[0, n:] = a
    t = np.full(m, t0)
    remaining0 = t_end - t0
    h = carried[runs]
    h = np.minimum(np.where(np.isnan(h) | (h == 0.0), remaining0, h), max_step)
    rejections = np.zeros(m, dtype=np.int64)
    active = np.arange(m)  # positions among the live runs
    failed: list[int] = []
    found: list[SimulationDivergedError] = []
    while active.size:
        whole = active.size == m
        pick = None if whole else active
        index = live if whole else runs[active]
        ts, wanted = _take(t, pick), _take(h, pick)
        remaining = t_end - ts
        last = wanted >= remaining * (1.0 - 1e-12)
        hs = np.where(last, remaining, np.where(wanted > 0.5 * remaining, 0.5 * remaining, wanted))
        ys = _take(y, pick)
        st = stages if whole else stages[:, :, active]
        for i, row in enumerate(DP45_A, start=1):
            y_i = ys + hs * np.tensordot(row, st[:i], axes=1)
            st[i, :n] = y_i[n:]
            stage_times = ts + DP45_C[i] * hs
            ref = reference(stage_times)
            tau = control.torque(stage_times, y_i[:n], y_i[n:], ref, index)
            st[i, n:] = plant.accel(y_i[:n], y_i[n:], tau, index)
        scale = atol + rtol * np.maximum(np.abs(ys), np.abs(y_i))
        ratio = (hs * np.tensordot(DP45_E, st, axes=1)) / scale
        norm = np.sqrt(np.sum(ratio * ratio, axis=0) / (2 * n))
        ok = norm <= 1.0  # NaN is rejected
        shrink = np.maximum(integrator.min_factor, integrator.safety * norm**-0.2)
        factor = np.where(norm == 0.0, integrator.max_factor, np.minimum(integrator.max_factor, shrink))
        factor = np.where(_take(rejections, pick) > 0, np.minimum(factor, 1.0), factor)
        h_next = hs * factor
        h_next = np.where((hs < wanted) & (factor >= 1.0), np.maximum(h_next, wanted), h_next)
        h_next = np.minimum(h_next, max_step)
        h_retry = hs * np.where(np.isfinite(norm), shrink, integrator.min_factor)
        positions = active
        good = positions[ok]
        if good.size:
            accepted[runs[good]] += 1
            t[good] = np.where(last[ok], t_end, ts[ok] + hs[ok])
            y[:, good] = y_i[:, ok]
            stages[0][:, good] = st[6][:, ok]
            h[good] = h_next[ok]
            rejections[good] = 0
            finished = good[last[ok]]
            carried[runs[finished]] = h[finished]
        bad = ~ok
        still = positions[ok & ~last]
        if bad.any():
            retry = positions[bad]
            rejected[runs[retry]] += 1
            rejections[retry] += 1
            h[retry] = h_retry[bad]
            fail = (h_retry[bad] < integrator.min_step) | (
                rejections[retry] >= integrator.max_rejections
            )
            for p, local in zip(retry[fail], np.flatnonzero(bad)[fail]):
                failed.append(int(runs[p]))
                found.append(
                    _dp45_error(
                        integrator,
                        float(t[p]),
                        float(h_retry[local]),
                        float(norm[local]),
                        int(rejections[p]),
                        y[:, p],
                        ratio[:, local],
                        st[:, :, local],
                        int(runs[p]),
                    )
                )
            retry = retry[~fail]
            still = np.sort(np.concatenate((still, retry)))
        active = still
    return y[:n], y[n:], failed, found


def _dp45_error(
    integrator: DormandPrince45,
    t: float,
    h: float,
    norm: float,
    rejections: int,
    y: Batch,
    ratio: Batch,
    stages: Batch,
    run: int,
) -> SimulationDivergedError:
    """The error :meth:`DormandPrince45.divergence_error` gives, for one run of the batch."""
    error = integrator.divergence_error(t, h, h, norm, rejections, y, ratio, stages)
    error.args = (f"Run {run}: {error.args[0]}",)
    return error


class _BatchLog:
    """Preallocated histories of all runs, NaN until written. Shapes (rows, nv, B)."""

    def __init__(self, rows: int, nv: int, count: int, laws: list[BatchedController]):
        self.q = np.full((rows, nv, count), np.nan)
        self.v = np.full((rows, nv, count), np.nan)
        self.tau = np.full((rows, nv, count), np.nan)
        self.laws = laws
        self.gains: list[dict[str, Batch]] = [
            {name: np.full((rows, nv, law.runs.size), np.nan) for name in law.adapted_gains()}
            for law in laws
        ]
        self.where = {int(run): (g, j) for g, law in enumerate(laws) for j, run in enumerate(law.runs)}

    def record(self, row: int, q: Batch, v: Batch, tau: Batch, live: Index) -> None:
        cols = slice(None) if live is None else live
        self.q[row][:, cols] = q
        self.v[row][:, cols] = v
        self.tau[row][:, cols] = tau
        for law, history in zip(self.laws, self.gains):
            if history:
                for name, value in law.adapted_gains().items():
                    history[name][row] = value
        if live is not None:  # the gains of dead runs stay NaN
            dead = np.setdiff1d(np.arange(self.q.shape[2]), live)
            for run in dead:
                g, j = self.where[int(run)]
                for gain_history in self.gains[g].values():
                    gain_history[row, :, j] = np.nan

    def check(
        self, row: int, limits: DivergenceLimits, live: Index, plants: Sequence[Plant], period: float
    ) -> tuple[list[int], list[SimulationDivergedError]]:
        """The runs whose logged sample ``row`` is out of bounds, and their errors."""
        blocks = (
            ("q", self.q[row], limits.position, "rad"),
            ("qdot", self.v[row], limits.velocity, "rad/s"),
            ("tau", self.tau[row], limits.torque, "N m"),
        )
        runs = np.arange(self.q.shape[2]) if live is None else live
        bad = np.zeros(runs.size, dtype=bool)
        for _, values, bound, _ in blocks:
            bad |= ~np.all(np.abs(values[:, runs]) <= bound, axis=0)  # NaN fails the comparison
        if not bad.any():
            return [], []
        found_runs, found = [], []
        t = row * period
        for run in runs[bad]:
            for label, values, bound, unit in blocks:
                joints = np.flatnonzero(~(np.abs(values[:, run]) <= bound))
                if joints.size:
                    joint = int(joints[0])
                    name = plants[run].robot.joint_names[joint]
                    error = SimulationDivergedError(
                        f"Run {run}: simulation diverged at t = {t:.6g} s in joint {joint + 1} "
                        f"({name}): {label} = {values[joint, run]:.6g} {unit} exceeds the bound "
                        f"{bound:g} {unit} (or is not finite). State at that sample: q = "
                        f"{self.q[row][:, run]}, qdot = {self.v[row][:, run]}, tau = "
                        f"{self.tau[row][:, run]}. {DIVERGENCE_HINT}"
                    )
                    error.time, error.joint, error.signal = t, joint, label  # type: ignore[attr-defined]
                    found_runs.append(int(run))
                    found.append(error)
                    break
        return found_runs, found

    def gains_of(self, run: int) -> dict[str, Batch]:
        g, j = self.where[run]
        return {name: history[:, :, j].copy() for name, history in self.gains[g].items()}
