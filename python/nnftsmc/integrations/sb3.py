"""The vector environment as a Stable-Baselines3 ``VecEnv`` (``pip install 'nnftsmc[sb3]'``).

:class:`TrackingVecEnv` wraps :class:`nnftsmc.integrations.gym.TrackingVectorEnv` (every vehicle stepped in one
call into the core, across cores) in SB3's interface: ``reset()`` returns the observations, ``step`` returns
``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated`` and, per environment, SB3's
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` when its episode ended (the
environment has already reset, as SB3 expects). Seeds follow SB3: ``seed(s)`` gives environment ``i`` the seed
``s + i`` at the next ``reset()``, which is what the vector environment does with ``reset(seed=s)``.

.. code-block:: python

    from stable_baselines3 import PPO
    from nnftsmc.integrations.sb3 import TrackingVecEnv
    env = TrackingVecEnv(64, mode="residual")
    PPO("MlpPolicy", env).learn(100_000)

Keyword arguments go to :class:`~nnftsmc.integrations.gym.TrackingVectorEnv`. ``get_attr``, ``set_attr`` and
``env_method`` reach the one vector environment's attributes (the environments are not separate Python
objects): ``get_attr(name)`` returns its value once per requested index.
"""

from __future__ import annotations

from typing import Any, Iterable, List, Optional, Sequence, Union

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("nnftsmc.integrations.sb3 needs stable-baselines3: pip install 'nnftsmc[sb3]'") from e

from .gym import TrackingVectorEnv

__all__ = ["TrackingVecEnv"]

_Indices = Union[None, int, Iterable[int]]


class TrackingVecEnv(VecEnv):
    """:class:`~nnftsmc.integrations.gym.TrackingVectorEnv` behind SB3's ``VecEnv`` (module docs)."""

    render_mode = None

    def __init__(self, num_envs: int, scenario: Any = 3, **kwargs: Any) -> None:
        kwargs.setdefault("copy", True)  # SB3 keeps the previous observation while it steps
        self.venv = TrackingVectorEnv(num_envs, scenario, **kwargs)
        super().__init__(self.venv.num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: Optional[np.ndarray] = None

    def reset(self):  # type: ignore[override]
        seeds = self._seeds
        seed = seeds[0] if seeds and seeds[0] is not None else None
        obs, infos = self.venv.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self._split(infos)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, 4)

    def step_wait(self):  # type: ignore[override]
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out = self._split(infos)
        if "_final_obs" in infos:
            for i in np.flatnonzero(dones):
                out[i]["terminal_observation"] = infos["final_obs"][i].copy()
                out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                if terminated[i]:
                    out[i]["reason"] = infos["reason"][i]
        return obs, rewards.astype(np.float32), dones, out

    def _split(self, infos: dict) -> List[dict]:
        keys = [k for k in infos if not k.startswith("_") and k not in ("final_obs", "reason")]
        return [{k: infos[k][i] for k in keys} for i in range(self.num_envs)]

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: _Indices) -> Sequence[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: _Indices = None) -> List[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: _Indices = None) -> None:
        if self._indices(indices) != list(range(self.num_envs)):
            raise ValueError("indices: the environments share their attributes; set them for all at once")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: _Indices = None, **method_kwargs: Any) -> list:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: _Indices = None) -> List[bool]:
        return [False for _ in self._indices(indices)]
