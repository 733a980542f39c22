"""MuJoCo's C core on the paper's arm against the native engine (issue 16's target row).

Run on an idle machine:  python benchmarks/bench_mujoco.py [--repeats 3]

MuJoCo is a benchmark-only requirement, not a dependency of the package:
``pip install mujoco`` (measured with mujoco 4.1.0).

The figure is ``paper-exp`` SMC: MuJoCo wall time / native wall time, both measured in this
process (target >= 5x, i.e. the native engine 5x faster).

- Native: ``simulate(load_scenario("paper-exp"), make_controller("smc", ...), engine="native")``,
  20 s sampled at 1 kHz, ``substeps`` RK4 steps per control period under the held torque, with the
  scenario's payload (2 kg from 10 s) and friction; with the generated dynamics (the default) and
  with ``dynamics="pinocchio"``. Its wall time includes the controller and the Python around the
  kernel call (resolving the run, assembling the result).
- MuJoCo: the same URDF (inertias from the URDF, not from geometry; no geoms, contacts or joint
  limits), one motor per joint (gear 1, no control range), ``opt.integrator = RK4`` and
  ``opt.timestep`` the native RK4 step, rolled out in C by ``mujoco.rollout`` for the same number
  of steps, open loop: the controls are torques a native run applied. MuJoCo's figure excludes the
  controller; the native one includes it. The payload step is a second model (the carrying body's
  inertia with the payload, as Pinocchio's model has it) from the period where the mass changes.
- Friction: MuJoCo's joint ``damping`` is exactly the viscous term f1 qdot. The Coulomb term
  f2 sign(qdot) has no counterpart: ``frictionloss`` is dry friction as a soft constraint, solved
  at every RK4 stage, a different model and more work. The headline MuJoCo model has damping only,
  so MuJoCo does at most the native physics work and the ratio errs against the native engine.
- Which torques MuJoCo replays: paper-exp's own, as the native run applied them. The arm is
  open-loop unstable (the native run's feedback is what holds it), so one 20 s open loop drifts
  off the native trajectory and blows up; MuJoCo then resets its state at every step, which
  changes its cost per step, so such a rollout is no measure (its drift is printed, section 2).
  The timed MuJoCo replays restart from the logged native state every ``CHUNK`` seconds instead:
  one ``rollout`` call (200 rollouts of 100 RK4 steps for paper-exp), in C, on the calling thread.
  Every step is then near the native trajectory. The same replay of a native run without Coulomb friction
  (the one term the MuJoCo model lacks) stays on that run to rounding, at the same cost.
- Same arm: MuJoCo's ``mj_forward`` acceleration against ``pin.aba`` at seeded random states,
  with and without the payload, friction off. The URDF's bodies are point masses (zero
  rotational inertia), which MuJoCo's compiler rejects; ``boundinertia`` gives each body
  ``INERTIA_BOUND``, so the check is also printed against Pinocchio with that bound added. Then
  one control period from each logged native state: the gap is MuJoCo's missing Coulomb term, or
  rounding without it. MuJoCo's warnings of the blown-up open loops are printed there, expected.

Every timed call is warmed once, then timed as the best of ``--repeats``, the competitors in
turn within each round so that a change of the machine's load falls on all of them; the ratios
are of wall times, with those of the process's CPU times in parentheses.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import replace

import mujoco
import mujoco.rollout
import numpy as np
import pinocchio as pin

from nnsmc_pin import PAPER_ROBOT, load_robot, load_scenario, make_controller, simulate
from nnsmc_pin.resources import bundled_urdf
from nnsmc_pin.simulation.resolved_run import resolve_run

SCENARIO = "paper-exp"
CONTROLLER = "smc"
CHUNK = 0.1
"""MuJoCo's timed replays restart from the native state every CHUNK [s]: the open loop is unstable."""
INERTIA_BOUND = 1e-12
"""Lower bound of each body's principal inertias in MuJoCo [kg m^2] (the URDF's are 0)."""

COMPILER = (
    f'<mujoco><compiler inertiafromgeom="false" discardvisual="true" fusestatic="true" '
    f'boundinertia="{INERTIA_BOUND:g}"/></mujoco>'
)
"""MuJoCo's URDF extension element: the URDF's inertias as they are, the visuals dropped."""

FRICTION = {
    "damping": (True, False),
    "damping+frictionloss": (True, True),
    "none": (False, False),
}
"""MuJoCo's friction variants: (joint damping = f1, frictionloss = f2). ``damping`` is the headline."""


def race(
    competitors: dict[str, Callable[[], object]], repeats: int
) -> dict[str, tuple[float, float, object]]:
    """Warm each competitor once, then time them in turn ``repeats`` times.

    Returns:
        Each competitor's shortest wall time [s], shortest CPU time of the process [s] (which
        a loaded machine inflates less), and its last value.
    """
    values = {name: function() for name, function in competitors.items()}
    wall = dict.fromkeys(competitors, np.inf)
    cpu = dict.fromkeys(competitors, np.inf)
    for _ in range(repeats):
        for name, function in competitors.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            values[name] = function()
            wall[name] = min(wall[name], time.perf_counter() - start)
            cpu[name] = min(cpu[name], time.process_time() - start_cpu)
    return {name: (wall[name], cpu[name], values[name]) for name in competitors}


def line(label: str, measured: str, target: str, met: bool) -> None:
    print(f"  {label:<58s} {measured:>16s}   target {target:<10s} {'met' if met else 'NOT met'}")


def mujoco_arm(
    robot,
    payload_mass: float,
    payload,
    viscous: np.ndarray,
    coulomb: np.ndarray | None,
    timestep: float,
) -> mujoco.MjModel:
    """The paper's arm in MuJoCo, from the bundled URDF, as the native plant sees it.

    Args:
        robot: The Pinocchio model of the same URDF, for the loaded body's inertia.
        payload_mass: Payload [kg] at the scenario's frame and offset.
        payload: The scenario's payload schedule (where the payload sits).
        viscous: Joint damping f1 [N m s/rad]. Shape (nv,).
        coulomb: MuJoCo ``frictionloss`` [N m], or None for none. Shape (nv,).
        timestep: RK4 step [s].
    """
    text = bundled_urdf(PAPER_ROBOT).read_text()
    head = text.index(">", text.index("<robot")) + 1
    spec = mujoco.MjSpec.from_string(text[:head] + COMPILER + text[head:])
    loaded = robot.with_payload(payload_mass, payload.offset, payload.frame, payload.inertia_per_kg)
    carrier = robot.payload_attachment(payload.offset, payload.frame, payload.inertia_per_kg).joint
    for index, joint in enumerate(spec.joints):
        joint.damping = [viscous[index], 0.0, 0.0]
        joint.frictionloss = 0.0 if coulomb is None else coulomb[index]
        motor = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        motor.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        if robot.model.getJointId(joint.name) == carrier:
            # A body's frame is its parent joint's frame in both: the URDF joint origin.
            inertia = loaded.model.inertias[carrier]
            rotational = inertia.inertia
            body = spec.body(joint.parent.name)
            body.mass = inertia.mass
            body.ipos = inertia.lever
            body.fullinertia = [
                rotational[0, 0],
                rotational[1, 1],
                rotational[2, 2],
                rotational[0, 1],
                rotational[0, 2],
                rotational[1, 2],
            ]
    model = spec.compile()
    if [model.joint(i).name for i in range(model.njnt)] != list(robot.model.names[1:]):
        raise RuntimeError("MuJoCo's joints are not Pinocchio's, in order")
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = timestep
    off = mujoco.mjtDisableBit
    model.opt.disableflags |= off.mjDSBL_CONTACT | off.mjDSBL_LIMIT
    if coulomb is None:  # Nothing left to constrain: skip the constraint pipeline (MuJoCo's gain).
        model.opt.disableflags |= off.mjDSBL_CONSTRAINT
    return model


def bounded(model: pin.Model) -> pin.Model:
    """Pinocchio's model with MuJoCo's ``boundinertia`` applied to every body."""
    model = model.copy()
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        rotational = np.diag(np.maximum(np.linalg.eigvalsh(inertia.inertia), INERTIA_BOUND))
        # The URDF's rotational inertias are 0, so the bounded one is diagonal in any axes.
        model.inertias[joint] = pin.Inertia(inertia.mass, inertia.lever, rotational)
    return model


def dynamics_agreement(robot, scenario, timestep: float, states: int = 1000, seed: int = 0) -> None:
    """MuJoCo's forward dynamics against ``pin.aba``, friction off, at seeded random states."""
    rng = np.random.default_rng(seed)
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    zero = np.zeros(robot.nv)
    print(f"1. same arm: MuJoCo mj_forward qacc vs pin.aba at {states} random states (seed {seed})")
    for mass in (0.0, float(scenario.payload.masses.max())):
        model = mujoco_arm(robot, mass, scenario.payload, zero, None, timestep)
        data = mujoco.MjData(model)
        payload = scenario.payload
        exact = robot.with_payload(mass, payload.offset, payload.frame, payload.inertia_per_kg).model
        references = {"Pinocchio's model": exact, f"with bound {INERTIA_BOUND:g}": bounded(exact)}
        worst = dict.fromkeys(references, 0.0)
        for _ in range(states):
            q, v = rng.uniform(lower, upper), rng.uniform(-3.0, 3.0, robot.nv)
            tau = rng.uniform(-100.0, 100.0, robot.nv)
            data.qpos[:], data.qvel[:], data.ctrl[:] = q, v, tau
            mujoco.mj_forward(model, data)
            for name, reference in references.items():
                acceleration = pin.aba(reference, reference.createData(), q, v, tau)
                error = np.max(np.abs(data.qacc - acceleration)) / np.max(np.abs(acceleration))
                worst[name] = max(worst[name], error)
        found = ", ".join(f"{error:.1e} vs {name}" for name, error in worst.items())
        print(f"   payload {mass:g} kg: max |qacc - aba|_inf / |aba|_inf = {found}")


def native_run(scenario, robot, dynamics: str = "generated") -> Callable[[], object]:
    def run():
        controller = make_controller(CONTROLLER, robot, scenario.dt)
        return simulate(scenario, controller, engine="native", dynamics=dynamics)

    return run


def as_states(run, rows: slice) -> np.ndarray:
    """A native log's (t, q, v) at ``rows`` as MuJoCo states. Shape (rows, 1 + nq + nv)."""
    return np.column_stack([run.t[rows], run.q[rows], run.v[rows]])


class MujocoReplay:
    """Torques of a native run replayed open loop in MuJoCo, one model per payload mass.

    Args:
        robot: The paper's arm.
        scenario: The scenario of the native runs.
        periods: Control periods of a run.
        substeps: RK4 steps per control period.
        friction: A key of :data:`FRICTION`.
    """

    def __init__(self, robot, scenario, periods: int, substeps: int, friction: str) -> None:
        damping, dry = FRICTION[friction]
        viscous = scenario.viscous_friction if damping else np.zeros(robot.nv)
        coulomb = scenario.coulomb_friction if dry else None
        first, masses = scenario.payload.changes(scenario.dt, periods)
        timestep = scenario.dt / substeps
        models = [mujoco_arm(robot, m, scenario.payload, viscous, coulomb, timestep) for m in masses]
        self.substeps, self.periods, self.changes = substeps, periods, first
        # The model of each control period.
        self.models = [models[i] for i in np.searchsorted(first, range(periods), "right") - 1]
        self.data = mujoco.MjData(models[0])
        nstate = mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS.value)
        if nstate != 1 + robot.nq + robot.nv:
            raise RuntimeError(f"MuJoCo's state is not (time, qpos, qvel): size {nstate}")

    def replay(self, run, chunk: int | None = None) -> Callable[[mujoco.rollout.Rollout], np.ndarray]:
        """A call that replays ``run``'s torques and returns the state after each RK4 step.

        Args:
            run: A native run, logged at every control period.
            chunk: None: one rollout per payload segment, each from where the last ended (the
                open loop drifts off the native run, and may blow up). A number of control
                periods: one batch of rollouts of that length, each from the native state at its
                start, so that the states stay near the native run's. Each payload change must
                fall on a chunk's start.

        Returns:
            A call of a rollout object: the states, shape (steps, nstate).
        """
        if run.t.size != self.periods:
            raise RuntimeError(f"the run logs {run.t.size} periods, not one row per period")
        controls = np.repeat(run.tau, self.substeps, axis=0)
        if chunk is None:
            bounds = np.append(self.changes, self.periods)
            pieces = [
                (self.models[a], controls[None, a * self.substeps : b * self.substeps])
                for a, b in zip(bounds[:-1], bounds[1:])
            ]

            def roll(rollout: mujoco.rollout.Rollout) -> np.ndarray:
                state, states = as_states(run, slice(0, 1)), []
                for model, control in pieces:
                    out, _ = rollout.rollout(model, self.data, state, control)
                    states.append(out[0])
                    state = out[0, -1:]
                return np.concatenate(states)

            return roll
        starts = np.arange(0, self.periods, chunk)
        if self.periods % chunk or not np.isin(self.changes, starts).all():
            raise ValueError(f"chunks of {chunk} periods split a payload segment or the run")
        models = [self.models[k] for k in starts]
        initial = as_states(run, starts)
        control = controls.reshape(starts.size, chunk * self.substeps, -1)

        def roll_chunks(rollout: mujoco.rollout.Rollout) -> np.ndarray:
            out, _ = rollout.rollout(models, self.data, initial, control)
            return out.reshape(-1, out.shape[-1])

        return roll_chunks


def trajectory_gap(run, substeps: int, states: np.ndarray, at: tuple[float, ...]) -> tuple[str, bool]:
    """Joint-position gap [rad] of MuJoCo's states to the native log, and whether MuJoCo blew up.

    MuJoCo resets a state that blows up (``mjWARN_BADQPOS``, ``BADQVEL``, ``BADQACC``) to the
    model's reference state, clock included, and steps on; the gap is given up to there.
    """
    nq = run.q.shape[1]
    rows = np.arange(1, run.t.size)  # Log row k is the end of step k * substeps.
    at_rows = states[rows * substeps - 1]
    reset = np.flatnonzero(np.abs(at_rows[:, 0] - run.t[rows]) > 1e-9)
    end = reset[0] if reset.size else rows.size
    gap = np.max(np.abs(at_rows[:end, 1 : 1 + nq] - run.q[rows[:end]]), axis=1)
    times = run.t[rows[:end]]
    found = sorted({min(int(np.searchsorted(times, t - 1e-9)), times.size - 1) for t in at})
    text = ", ".join(f"{gap[i]:.1e} at {times[i]:g} s" for i in found)
    if reset.size:
        return text + f"; blew up, reset by MuJoCo at {run.t[rows[end]]:g} s", True
    return text + f"; max {gap.max():.1e}", False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed calls of each (best is kept)")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    without_coulomb = replace(scenario, coulomb_friction=np.zeros_like(scenario.coulomb_friction))
    robot = load_robot(scenario.robot)
    timing = resolve_run(scenario, make_controller(CONTROLLER, robot, scenario.dt)).timing
    substeps, periods = timing.substeps, timing.steps
    steps, timestep = periods * substeps, timing.dt / substeps
    chunk = round(CHUNK / timing.dt)
    print(
        f"{SCENARIO} {CONTROLLER}, {timing.duration:g} s: {periods} control periods of "
        f"{timing.dt:g} s x {substeps} RK4 step(s) = {steps} RK4 steps of {timestep:g} s; "
        f"mujoco {mujoco.__version__}"
    )
    dynamics_agreement(robot, scenario, timestep)

    runs = {
        "paper-exp": native_run(scenario, robot)(),
        "no Coulomb": native_run(without_coulomb, robot)(),
    }
    replays = {name: MujocoReplay(robot, scenario, periods, substeps, name) for name in FRICTION}
    damping = replays["damping"]
    at = (0.01, 0.1, 1.0, 10.0, 20.0)
    with mujoco.rollout.Rollout(nthread=0) as rollout:
        print("2. MuJoCo with damping from each logged native state for one control period")
        for name, run in runs.items():
            ends = damping.replay(run, chunk=1)(rollout)[substeps - 1 :: substeps][:-1]
            q_gap = np.abs(ends[:, 1 : 1 + robot.nq] - run.q[1:]).max()
            v_gap = np.abs(ends[:, 1 + robot.nq :] - run.v[1:]).max()
            print(f"   native {name}: max gap q {q_gap:.1e} rad, v {v_gap:.1e} rad/s")
        print("   and open loop for the whole run (no feedback: it drifts off)")
        warnings: list[str] = []
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(warnings.append)  # MuJoCo's report of the blow-up, kept here
        try:
            for name, run in runs.items():
                gap, _ = trajectory_gap(run, substeps, damping.replay(run)(rollout), at)
                print(f"   native {name}: q gap [rad] {gap}")
        finally:
            mujoco.set_mju_user_warning(previous)
        for warning in dict.fromkeys(warnings):
            print(f"   MuJoCo: {warning}")

        competitors = {
            "native generated": native_run(scenario, robot),
            "native pinocchio": native_run(scenario, robot, "pinocchio"),
            "native generated, no Coulomb": native_run(without_coulomb, robot),
        }
        replayed = {f"mujoco {name}": (runs["paper-exp"], replay) for name, replay in replays.items()}
        replayed["mujoco damping, no-Coulomb run"] = (runs["no Coulomb"], damping)
        for label, (run, replay) in replayed.items():
            competitors[label] = lambda roll=replay.replay(run, chunk): roll(rollout)
        times = race(competitors, args.repeats)

    print(
        f"3. wall times, best of {args.repeats}: native with the controller; MuJoCo open loop on a "
        f"native run's torques, restarted from its state every {CHUNK:g} s"
    )
    blew_up = {}
    for label, (seconds, cpu, value) in times.items():
        print(
            f"   {label:<31s} {seconds * 1e3:7.1f} ms {seconds / steps * 1e9:6.0f} ns/RK4 step "
            f"(CPU {cpu * 1e3:.1f} ms)"
        )
        if label in replayed:
            gap, blew_up[label] = trajectory_gap(replayed[label][0], substeps, value, at)
            print(f"     q gap to that native run [rad]: {gap}")

    print("4. MuJoCo / native, wall time (CPU time), same process")
    for label in replayed:
        for native in ("native generated", "native pinocchio"):
            ratio = times[label][0] / times[native][0]
            measured = f"{ratio:.2f}x ({times[label][1] / times[native][1]:.2f}x)"
            text = f"{label} / {native}"
            if blew_up[label]:
                line(text, measured, "(blew up)", True)
            elif label == "mujoco damping" and native == "native generated":
                line(text, measured, ">= 5x", ratio >= 5)
            else:
                line(text, measured, "(report)", True)


if __name__ == "__main__":
    main()
