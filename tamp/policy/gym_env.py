"""Gymnasium wrapper of the low-level stacking MDP, for trying other RL libraries on the problem.

One episode = one scene (drawn from ``problems`` or from the generator), padded to ``max_objects``.
Observation (Dict): scene-normalised positions, weights / W_max, Algorithm-1 layer / layers,
support matrix, free flags, the open stack's top (``max_objects`` = none), its load / W_max and
``action_mask`` (int8, the masks of tamp.policy.stacking_env: Eq. 17-19, plus the early close at
index ``max_objects`` when enabled). Reward: minus the increase of the plan time T, so an episode's
return is exactly -T. An action outside the mask changes nothing and earns 0 (episodes are
truncated after 4 x max_objects steps).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from tamp.generator import generate_scene
from tamp.grouping.problem import GroupingProblem
from tamp.policy.batch import make_batch
from tamp.policy.stacking_env import StackingEnv
from tamp.relations import get_relations


class StackingGymEnv(gym.Env):
    """Single-scene Gymnasium view of :class:`StackingEnv`."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        problems: Sequence[GroupingProblem] | None = None,
        *,
        max_objects: int = 50,
        n_range: tuple[int, int] = (9, 50),
        h_range: tuple[int, int] = (4, 8),
        close_action: bool = True,
    ) -> None:
        self.problems = list(problems or [])
        if any(p.m > max_objects for p in self.problems):
            raise ValueError(f"a problem has more than max_objects = {max_objects} objects")
        self.n_max = max_objects
        self.n_range = (max(n_range[0], h_range[0]), min(n_range[1], max_objects))
        self.h_range = h_range
        self.close_action = close_action
        n = max_objects
        self.observation_space = spaces.Dict(
            {
                "positions": spaces.Box(0.0, 1.0, (n, 2), np.float32),
                "weights": spaces.Box(0.0, 1.0, (n,), np.float32),
                "layers": spaces.Box(0.0, 1.0, (n,), np.float32),
                "support": spaces.MultiBinary((n, n)),
                "free": spaces.MultiBinary(n),
                "top": spaces.Discrete(n + 1),
                "load": spaces.Box(0.0, 1.0, (1,), np.float32),
                "action_mask": spaces.MultiBinary(n + 1),
            }
        )
        self.action_space = spaces.Discrete(n + 1)
        self._env: StackingEnv | None = None
        self._time = 0.0
        self._steps = 0

    def _draw(self) -> GroupingProblem:
        if self.problems:
            return self.problems[int(self.np_random.integers(len(self.problems)))]
        h = int(self.np_random.integers(self.h_range[0], self.h_range[1] + 1))
        n = int(self.np_random.integers(max(self.n_range[0], h), self.n_range[1] + 1))
        scene = generate_scene(n, h, int(self.np_random.integers(2**31)))
        return GroupingProblem(scene, get_relations(scene))

    def _partial_time(self) -> float:
        env = self._env
        b = env.batch
        placed = float((b.valid & ~env.free).sum())
        k = float(env.n_groups[0])
        handling = float(b.C1[0]) * (placed - float(b.per_object_form[0]) * k)
        transport = max(2 * k - 1, 0.0) * float(b.L1[0] / b.v2[0])
        return handling + float(env.path[0] / b.v1[0]) + transport

    def _obs(self) -> dict[str, Any]:
        env = self._env
        b = env.batch
        top = int(env.top[0])
        return {
            "positions": b.pos[0].numpy().astype(np.float32),
            "weights": b.weight_norm[0].numpy().astype(np.float32),
            "layers": (b.layer[0].float() / max(int(b.n_layers[0]), 1)).numpy().astype(np.float32),
            "support": b.support[0].numpy().astype(np.int8),
            "free": env.free[0].numpy().astype(np.int8),
            "top": self.n_max if top < 0 else top,
            "load": np.array([min(float(env.load[0] / b.w_max[0]), 1.0)], np.float32),
            "action_mask": env.action_mask[0].numpy().astype(np.int8),
        }

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        problem = self._draw()
        self._env = StackingEnv(make_batch([problem], pad_to=self.n_max), close_action=self.close_action)
        self._time = 0.0
        self._steps = 0
        return self._obs(), {"scene": problem.scene.name, "objects": problem.m}

    def step(self, action: int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self._env is None:
            raise RuntimeError("call reset() before step()")
        a = int(action)
        self._steps += 1
        valid = 0 <= a <= self.n_max and bool(self._env.action_mask[0, a])
        reward = 0.0
        if valid:
            self._env.step(torch.tensor([a]))
            now = self._partial_time()
            reward = self._time - now
            self._time = now
        terminated = self._env.all_done
        truncated = not terminated and self._steps >= 4 * self.n_max
        info = {"invalid_action": not valid}
        if terminated:
            info["plan_time_s"] = float(self._env.plan_time()[0])
            info["groups"] = self._env.groups()[0]
        return self._obs(), float(reward), terminated, truncated, info
