"""dm_env environments of the tasks: ``envs.dm_env_for("flower_in_vase", rng)``.

The Gymnasium environment with a dm_env face: a :class:`TaskDmEnv` drives an
:class:`envs.wrappers.gym_env.TaskGymEnv`, which runs an :class:`envs.sim.episode.Episode` (the trial's mink
IK, joint impedance law and monitoring). Actions, observations, rewards, the success predicate
and the failure reasons are that env's, so the two interfaces cannot drift apart; this module
only translates between the two protocols.

* **action_spec** ``BoundedArray`` (8,) float64: the Gym action box (``control="pose"``: TCP
  position (3,) m and orientation (4,) wxyz in the world frame, then the gripper; or
  ``control="joint"``).
* **observation_spec** ``OrderedDict`` of ``BoundedArray``: the Gym observation's keys, shapes,
  dtypes and bounds, in the Gym ``Dict`` space's (alphabetical) order.
* **reward** 1.0 on the step that succeeds, else 0.0 (``reward_spec``: float64 scalar).
* **discount** 0.0 on the last step of an episode that terminated (success, or a failure reason
  of ``envs.sim.success.FAILURE_REASONS``: nothing follows it), 1.0 on a timeout at the horizon
  (``dm_env.truncation``: the state has a future the episode did not see) and on every other
  step.
* **reset()** draws a situation from ``rng`` (fresh in the task's ranges, or from the stored set
  ``situations``), or uses the fixed ``situation``. ``step()`` on a fresh env, or after a
  ``LAST`` step, resets and ignores the action (the dm_env contract).
* :attr:`TaskDmEnv.info`: the Gym ``info`` of the last time step (``reason``, ``detail``,
  ``success``, ``sim_time_s``, ``situation``, ``events``).
* :attr:`TaskDmEnv.physics`: a ``dm_control.mujoco.Physics`` on the current scene's own
  ``MjData`` (shared, not copied), which is what ``dm_control.viewer.launch(env, policy=...)``
  reads; :meth:`TaskDmEnv.plan_policy` makes a viewer policy that replays a plan.

Needs the ``dm`` extra (``pip install 'fwmg[dm]'``: dm-env, and dm-control for ``physics`` and
the viewer); ``import envs`` does not import it.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from envs.errors import EnvsError, MissingExtraError
from envs.sim.plan import Plan
from envs.sim.trial import TrialConfig
from envs.situation import Situation
from envs.wrappers.gym_env import ACTION_RATE_HZ, TaskGymEnv

_INSTALL = "pip install 'fwmg[dm]'"

try:
    import dm_env
    from dm_env import specs
except ImportError as exc:  # pragma: no cover - depends on the installed extras
    raise MissingExtraError(
        f"The dm_env interface needs the 'dm' extra (dm-env, dm-control): {_INSTALL}"
    ) from exc


def dm_env_for(
    task: str,
    rng: np.random.Generator,
    *,
    situation: Situation | None = None,
    control: str = "pose",
    action_rate_hz: float = ACTION_RATE_HZ,
    situations: str | None = None,
    obs_cameras: Sequence[str] = (),
    image_size: tuple[int, int] = (84, 84),
    trial_config: TrialConfig | None = None,
) -> TaskDmEnv:
    """The dm_env environment of ``task`` (arguments as :class:`TaskDmEnv`)."""
    return TaskDmEnv(
        task,
        rng,
        situation=situation,
        control=control,
        action_rate_hz=action_rate_hz,
        situations=situations,
        obs_cameras=obs_cameras,
        image_size=image_size,
        trial_config=trial_config,
    )


def _bounded_spec(space: spaces.Space[Any], name: str) -> specs.BoundedArray:
    if not isinstance(space, spaces.Box):
        raise TypeError(f"{name}: only Box spaces map onto a BoundedArray, got {space}.")
    return specs.BoundedArray(
        shape=space.shape, dtype=space.dtype, minimum=space.low, maximum=space.high, name=name
    )


class TaskDmEnv(dm_env.Environment):
    """A task as a ``dm_env.Environment`` (see the module docstring).

    Args:
        task: Registered task name.
        rng: Generator of the situations that ``reset`` draws.
        situation: If given, every episode starts in this situation (``rng`` is then unused).
        control: ``"pose"`` or ``"joint"`` (``envs.wrappers.gym_env.CONTROL_MODES``).
        action_rate_hz: Policy rate; a step runs ``round(1 / (rate * control_dt))`` ticks.
        situations: None (fresh situations in the task's ranges) or a stored set's name.
        obs_cameras: Scene cameras whose images (H, W, 3) uint8 join the observation.
        image_size: (height, width) of the observation images.
        trial_config: Controller and monitoring settings (``stop_on_failure`` is forced on).
    """

    def __init__(
        self,
        task: str,
        rng: np.random.Generator,
        *,
        situation: Situation | None = None,
        control: str = "pose",
        action_rate_hz: float = ACTION_RATE_HZ,
        situations: str | None = None,
        obs_cameras: Sequence[str] = (),
        image_size: tuple[int, int] = (84, 84),
        trial_config: TrialConfig | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise EnvsError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}.")
        if situation is not None and situation.task != task:
            raise EnvsError(f"Situation is for task {situation.task!r}, not {task!r}.")
        self.gym_env = TaskGymEnv(
            task,
            control=control,
            action_rate_hz=action_rate_hz,
            situations=situations,
            obs_cameras=obs_cameras,
            image_size=image_size,
            trial_config=trial_config,
        )
        self.gym_env.np_random = rng
        self.task = task
        self.situation = situation
        self.step_dt = self.gym_env.step_dt
        self._action_spec = _bounded_spec(self.gym_env.action_space, "action")
        observation_space = self.gym_env.observation_space
        assert isinstance(observation_space, spaces.Dict)
        self._observation_spec: OrderedDict[str, specs.BoundedArray] = OrderedDict(
            (key, _bounded_spec(space, key)) for key, space in observation_space.spaces.items()
        )
        self.info: dict[str, Any] = {}
        self._needs_reset: bool = True
        self._unstepped: dict[str, NDArray[Any]] | None = None  # made by ``physics``, not reset
        self._physics: Any = None
        self._physics_data: Any = None

    # -- dm_env.Environment ---------------------------------------------------------------------

    def reset(self) -> dm_env.TimeStep:
        """Start an episode: ``FIRST`` with the observation of the new situation."""
        if self._unstepped is not None:
            obs, self._unstepped = self._unstepped, None
        else:
            obs, self.info = self._gym_reset()
        self._needs_reset = False
        return dm_env.restart(self._observation(obs))

    def step(self, action: NDArray[np.float64]) -> dm_env.TimeStep:
        """Run one policy step (``ticks`` control ticks); resets instead after ``LAST``."""
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, self.info = self.gym_env.step(action)
        observation = self._observation(obs)
        self._needs_reset = terminated or truncated
        if terminated:
            return dm_env.termination(reward, observation)
        if truncated:
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def action_spec(self) -> specs.BoundedArray:
        return self._action_spec

    def observation_spec(self) -> OrderedDict[str, specs.BoundedArray]:
        return self._observation_spec

    def close(self) -> None:
        self.gym_env.close()

    # -- dm_control: physics and policies for the viewer ---------------------------------------

    @property
    def physics(self) -> Any:
        """``dm_control.mujoco.Physics`` on the current scene's ``MjData`` (shared).

        A new scene (``reset`` into another situation) gets a new ``Physics``: the viewer
        notices the new data and reloads. On a fresh env this makes the first episode's scene,
        which the next ``reset`` then starts without drawing another situation.
        """
        try:
            from dm_control.mujoco import Physics
            from dm_control.mujoco.wrapper import MjData
        except ImportError as exc:  # pragma: no cover - depends on the installed extras
            raise MissingExtraError(
                f"TaskDmEnv.physics (and dm_control.viewer) needs dm-control: {_INSTALL}"
            ) from exc
        if self.gym_env.task_env is None:
            self._unstepped, self.info = self._gym_reset()
        task_env = self.gym_env.task_env
        assert task_env is not None
        if self._physics_data is not task_env.data:
            self._physics = Physics(MjData(task_env.data))
            self._physics_data = task_env.data
        return self._physics

    def plan_actions(self, plan: Plan | Any) -> NDArray[np.float64]:
        """(S, 8) pose actions replaying ``plan`` as ``run_trial`` would
        (``envs.wrappers.gym_env.TaskGymEnv.plan_actions``)."""
        return self.gym_env.plan_actions(plan)

    def plan_policy(self, plan: Plan | Any) -> Callable[[dm_env.TimeStep], NDArray[np.float64]]:
        """A policy replaying ``plan`` (``dm_control.viewer.launch(env, policy=...)``).

        It restarts the plan at every ``FIRST`` step and holds its last action once the plan
        is done. The plan is one situation's: give the env that ``situation``.
        """
        actions = self.plan_actions(plan)
        count = [0]

        def policy(time_step: dm_env.TimeStep) -> NDArray[np.float64]:
            if time_step.first():
                count[0] = 0
            action = actions[min(count[0], len(actions) - 1)]
            count[0] += 1
            return action

        return policy

    # -- helpers --------------------------------------------------------------------------------

    def _gym_reset(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        options = None if self.situation is None else {"situation": self.situation}
        return self.gym_env.reset(options=options)

    def _observation(self, obs: dict[str, NDArray[Any]]) -> OrderedDict[str, NDArray[Any]]:
        return OrderedDict((key, obs[key]) for key in self._observation_spec)
