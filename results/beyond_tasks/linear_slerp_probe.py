"""Does a linear slerp from the grasp to the pour spill on cup_pour? The issue wants it to.
`MUJOCO_GL=egl python results/beyond_tasks/linear_slerp_probe.py [--development N] [OUT.md]`.

For each situation (the stored `train` pair, then N of a development set drawn from seed 7,
never the 200 the report scores), the scripted expert's checked plan is executed three times: as
planned (upright until over the bowl), and with its orientation replaced by the linear slerp in
time to the pour's orientation, from the grasp's (from the grasp on: the issue's wording) and
from the lift's (from the end of the lift on: the cup leaves the coaster upright), the positions
and the timing kept. Each run records the first control tick at which a ball is
outside the cup (``cup_pour.balls_in_cup``), the cup's tilt from the vertical there and whether
the pour had started (``cup_pour.pour_started``): before it, that ball is a spill."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import envs
from envs.expert.run import run_expert
from envs.tasks import cup_pour as task_module
from experiments.table_format import to_markdown
from fwmg.atomic_file import write_text_atomic
from fwmg.quaternion import slerp_pair

TASK = task_module.NAME
DEVELOPMENT_SEED = 7


@dataclass(frozen=True)
class FirstLoss:
    """The first ball outside the cup in one run (all None if none left it)."""

    time: float | None = None
    tilt_deg: float | None = None
    pour_started: bool | None = None


def linear_slerp_plan(expert: envs.Plan, lift: int, pour: int) -> envs.Plan:
    """``expert`` with its orientations from plan point ``lift`` to ``pour`` slerped linearly in
    time between the two points' orientations."""
    T, Q = np.asarray(expert.time), expert.orientations.copy()
    for k in range(lift, pour + 1):
        Q[k] = slerp_pair(Q[lift], Q[pour], (T[k] - T[lift]) / (T[pour] - T[lift]))
    return envs.Plan(expert.positions, Q, expert.gripper, expert.time)


def first_loss(situation: envs.Situation, plan: envs.Plan) -> tuple[envs.TrialOutcome, FirstLoss]:
    """Run ``plan`` and watch for the first ball outside the cup."""
    env = envs.make(TASK, situation)
    config, ids = env.config, env.ids
    balls = np.array([env.model.body(f"ball{i}").id for i in range(task_module.N_BALLS)])
    seen: list[FirstLoss] = []

    def observe(model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        if seen or task_module.balls_in_cup(config, data, ids, data.xpos[balls]).all():
            return
        axis_z = float(data.xmat[ids.object_body].reshape(3, 3)[2, 2])
        tilt = math.degrees(math.acos(min(1.0, max(-1.0, axis_z))))
        seen.append(FirstLoss(t, tilt, task_module.pour_started(config, data, ids)))

    outcome = envs.run_trial(TASK, situation, plan, observer=observe, env=env)
    return outcome, seen[0] if seen else FirstLoss()


def probe(name: str, index: int, situation: envs.Situation) -> list[dict[str, object]]:
    """The expert's run and the linear slerp's in one situation, as table rows."""
    run = run_expert(TASK, situation, np.random.default_rng(index))
    expert = run.plan
    plan, T = expert.plan, np.asarray(expert.plan.time)
    after_grasp = np.flatnonzero(T >= expert.events[0])
    near_lift = np.linalg.norm(plan.positions[after_grasp] - expert.via_points["lift"], axis=1)
    lift = int(after_grasp[np.argmin(near_lift)])
    at_grasp = np.linalg.norm(plan.positions - expert.via_points["grasp"], axis=1) < 1e-6
    grasp = int(np.flatnonzero(at_grasp)[-1])  # the end of the dwell: the fingers closed
    pour = int(np.argmin(np.linalg.norm(plan.positions - expert.via_points["pour"], axis=1)))
    rows = []
    for orientation, candidate in (
        ("expert (upright carry)", plan),
        ("linear slerp, grasp to pour", linear_slerp_plan(plan, grasp, pour)),
        ("linear slerp, lift to pour", linear_slerp_plan(plan, lift, pour)),
    ):
        outcome, loss = first_loss(situation, candidate)
        rows.append(
            {
                "situation": f"{name} {index}",
                "orientation": orientation,
                "outcome": "success" if outcome.success else str(outcome.reason),
                "first ball out of the cup, s": "-" if loss.time is None else f"{loss.time:.2f}",
                "tilt there, deg": "-" if loss.tilt_deg is None else f"{loss.tilt_deg:.0f}",
                "pour started": "-" if loss.pour_started is None else str(loss.pour_started),
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", nargs="?", type=Path, help="write the table here (markdown)")
    parser.add_argument("--development", type=int, default=0, metavar="N")
    args = parser.parse_args()
    if args.development < 0:
        parser.error(f"--development must be >= 0, got {args.development}")
    train = envs.situation_set(TASK, "train")
    rng = envs.sampled_rng(TASK, DEVELOPMENT_SEED)
    development = envs.sample_situations(TASK, args.development, rng)
    rows = [row for i, s in enumerate(train) for row in probe("train", i, s)]
    rows += [row for i, s in enumerate(development) for row in probe("development", i, s)]
    table = to_markdown(list(rows[0]), [list(r.values()) for r in rows])
    print(table)
    if args.out is not None:
        header = (
            f"# {TASK}: the linear slerp from the grasp to the pour ({task_module.N_BALLS}"
            " balls)\n\n`python results/beyond_tasks/linear_slerp_probe.py"
            f" --development {args.development} {args.out}`"
            " (the module's docstring says what it does).\n\n"
        )
        write_text_atomic(args.out, header + table)


if __name__ == "__main__":
    main()
