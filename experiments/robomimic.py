"""The robomimic HDF5 format: one demo at the env's step rate (:class:`EpisodeData`) and the
writer that files demos one by one (:class:`RobomimicWriter`).

robomimic layout (robomimic.readthedocs.io, "Dataset Structure"), N samples per demo:

* ``data`` attrs ``total`` (samples over the successful demos) and ``env_args`` (JSON:
  ``env_name`` the Gymnasium id, ``type`` 2 = robomimic's gym env type, ``env_kwargs`` the
  env constructor's arguments: ``gymnasium.make(env_name, **env_kwargs)`` rebuilds it), and
  ``fwmg_notes`` (JSON: what the file's arrays hold, where a reader needs to know).
* ``data/demo_<i>``: attrs ``num_samples`` = N, plus ``situation``, ``reason``, ``method``
  (JSON / strings); datasets ``obs/<key>`` (N, ...) and ``next_obs/<key>`` (the env's
  observation keys, images ``image_<camera>`` (N, H, W, 3) uint8 on request), ``actions``
  (N, 8): TCP target position, wxyz quaternion, gripper command, ``rewards`` (N,) 1 at the
  success step, ``dones`` (N,) 1 at the last step, ``states`` (N, nq + nv) MuJoCo
  ``qpos`` and ``qvel`` before the action.
* Failed generations: the same per-demo layout under ``failed/demo_<i>`` (robomimic reads only
  ``data``); ``mask/successful`` lists the ``data`` demos (a robomimic filter key).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from experiments.errors import UsageError

ROBOMIMIC_GYM_TYPE = 2
"""robomimic's ``EnvType.GYM_TYPE``."""


def _h5py() -> Any:
    try:
        import h5py
    except ImportError:
        raise UsageError(
            "writing HDF5 datasets needs h5py: pip install 'fwmg[datasets]'."
        ) from None
    return h5py


@dataclass
class EpisodeData:
    """One demo at the env's step rate: N observations (before each action) and N actions.

    Attributes:
        obs: key -> (N + 1, ...) observations; row N is the one after the last action.
        actions: (N, 8) actions.
        rewards: (N,) rewards.
        states: (N + 1, S) simulator states.
        success: Whether the demo succeeded.
        attrs: Extra per-demo attributes (JSON-safe values).
    """

    obs: dict[str, list[NDArray[Any]]] = field(default_factory=dict)
    actions: list[NDArray[np.float64]] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    states: list[NDArray[np.float64]] = field(default_factory=list)
    success: bool = False
    attrs: dict[str, Any] = field(default_factory=dict)

    def add_obs(self, obs: dict[str, NDArray[Any]], state: NDArray[np.float64]) -> None:
        for key, value in obs.items():
            self.obs.setdefault(key, []).append(np.asarray(value))
        self.states.append(np.asarray(state, dtype=np.float64))

    def __len__(self) -> int:
        return len(self.actions)


class RobomimicWriter:
    """Writes demos one by one into a robomimic HDF5 file (see the module docstring).

    Args:
        path: The ``.hdf5`` file (its folder is created; an existing file is replaced).
        env_args: ``data.attrs["env_args"]`` (``env_name``, ``type``, ``env_kwargs``: exactly
            the constructor's keyword arguments, ``gymnasium.make(env_name, **env_kwargs)``
            rebuilds the env, as robomimic does).
        notes: descriptions of the file's contents, JSON in ``data.attrs["fwmg_notes"]``.
    """

    def __init__(
        self, path: str | Path, env_args: dict[str, Any], notes: dict[str, str] | None = None
    ) -> None:
        h5py = _h5py()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(self.path.name + ".tmp")
        self.file = h5py.File(self._tmp, "w")
        self.data = self.file.create_group("data")
        self.data.attrs["env_args"] = json.dumps(env_args)
        if notes:
            self.data.attrs["fwmg_notes"] = json.dumps(notes)
        self.failed = self.file.create_group("failed")
        self.counts = {"data": 0, "failed": 0}
        self.total = 0

    def add(self, episode: EpisodeData) -> str:
        """Write one demo into ``data`` (success) or ``failed``; returns its path."""
        group_name = "data" if episode.success else "failed"
        parent = self.data if episode.success else self.failed
        name = f"demo_{self.counts[group_name]}"
        self.counts[group_name] += 1
        n = len(episode)
        g = parent.create_group(name)
        g.attrs["num_samples"] = n
        for key, value in episode.attrs.items():
            g.attrs[key] = (
                value if isinstance(value, str | int | float | bool) else json.dumps(value)
            )
        obs, next_obs = g.create_group("obs"), g.create_group("next_obs")
        for key, rows in episode.obs.items():
            stacked = np.stack(rows)
            images = stacked.dtype == np.uint8
            opts = {"compression": "gzip"} if images else {}
            obs.create_dataset(key, data=stacked[:n], **opts)
            next_obs.create_dataset(key, data=stacked[1 : n + 1], **opts)
        g.create_dataset("actions", data=np.asarray(episode.actions, dtype=np.float64))
        g.create_dataset("rewards", data=np.asarray(episode.rewards, dtype=np.float64))
        dones = np.zeros(n, dtype=np.int64)
        dones[-1:] = 1
        g.create_dataset("dones", data=dones)
        g.create_dataset("states", data=np.stack(episode.states[:n]))
        if episode.success:
            self.total += n
        return f"{group_name}/{name}"

    def close(self) -> Path:
        """Finish the file (``total``, ``mask/successful``) and move it into place."""
        self.data.attrs["total"] = self.total
        names = [f"demo_{i}" for i in range(self.counts["data"])]
        self.file.create_group("mask").create_dataset("successful", data=np.array(names, dtype="S"))
        self.file.close()
        self._tmp.replace(self.path)
        return self.path


def env_args(task: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """robomimic's ``env_args`` for the Gymnasium env of ``task``."""
    import envs

    return {"env_name": envs.gym_id(task), "type": ROBOMIMIC_GYM_TYPE, "env_kwargs": env_kwargs}
