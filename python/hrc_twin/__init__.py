"""HRC Twin from Python: the scheduling environment with action masks, its vectorized form,
the policies of the registry and trained runs, and their export to PyTorch (docs/python.md).

The C++ core (hrc_twin._core) steps the twin; this package gives it Gymnasium's interfaces:
real `gymnasium` spaces and a `gymnasium.Env` subclass when gymnasium can be imported, the same
interfaces duck-typed otherwise (Debian's archive has no gymnasium).
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import (CellError, CheckpointError, Config, ConfigError, EnvState, IoError, ModelError,
                    PolicyNameError, RenderError)
from .spaces import AutoresetMode, Box, Discrete, MultiDiscrete, gymnasium

__all__ = [
    "Env", "VecEnv", "Config", "EnvState", "make_config", "load_policy", "policy_names",
    "episode_columns", "evaluate", "export_torch", "torch_policy", "ConfigError", "CellError",
    "ModelError", "CheckpointError", "PolicyNameError", "RenderError", "IoError", "AutoresetMode",
]

Overrides = Union[None, str, Sequence[str], Mapping[str, Any]]


def _override_list(overrides: Overrides) -> List[str]:
    """`section.key=value` strings from a string, a list of them or a {key: value} dict."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        out = []
        for key, value in overrides.items():
            if isinstance(value, bool):
                value = "true" if value else "false"
            elif isinstance(value, (list, tuple)):
                value = "[" + ", ".join(str(v) for v in value) + "]"
            out.append(f"{key}={value}")
        return out
    return [str(o) for o in overrides]


def make_config(config: Union[None, str, os.PathLike, Config] = None, overrides: Overrides = None,
                *, cell: Optional[str] = None, perception: Optional[str] = None,
                physics: Optional[str] = None) -> Config:
    """Returns the validated config the apps would use: the embedded defaults, then the YAML
    file `config` (as --config), then `overrides` (as --set: "section.key=value" strings or a
    {key: value} dict), then the shorthands `cell` (env.cell), `perception` (perception.mode) and
    `physics` (env.physics). An existing Config is copied with the overrides applied. Raises
    ConfigError with the app's message (file, key and accepted range)."""
    extra = _override_list(overrides)
    for key, value in (("env.cell", cell), ("perception.mode", perception),
                       ("env.physics", physics)):
        if value is not None:
            extra.append(f"{key}={value}")
    if isinstance(config, Config):
        return config.with_overrides(extra)
    return Config("" if config is None else os.fspath(config), extra)


def policy_names() -> List[str]:
    """Returns the registered policy names (greedy, the planners, ...), as hrc_eval lists them."""
    return [name for name, _, _ in _core.policy_names()]


def episode_columns() -> List[str]:
    """Returns the per-episode columns of `hrc_eval --csv` (after policy, physics and seed): the
    keys of info["episode"] besides seed, r and l."""
    return _core.episode_columns()


def _observation_space(config: Config):
    # every field maps its raw range [lo, hi] onto [-1, 1] and is clipped there
    n = config.obs_dim
    return Box(low=-1.0, high=1.0, shape=(n,), dtype=np.float32)


_EnvBase = gymnasium.Env if gymnasium is not None else object


class _CellFacts:
    """What Env and VecEnv both tell of their config and C++ environment (`_env`): the cell's
    actions, the observation table and their sizes."""

    def _make(self, config, overrides, cell, perception, physics):
        self.config = make_config(config, overrides, cell=cell, perception=perception,
                                  physics=physics)
        self.action_names: List[str] = self.config.action_names
        self.observation_table: List[dict] = self.config.observation_table
        self.single_observation_space = _observation_space(self.config)
        self.single_action_space = Discrete(self.config.num_actions)

    @property
    def obs_dim(self) -> int:
        return self._env.obs_dim

    @property
    def num_actions(self) -> int:
        return self._env.num_actions

    @property
    def unwrapped(self):
        return self


class Env(_CellFacts, _EnvBase):
    """One scheduling environment: a decision step runs the chosen action to its next decision
    event (Gymnasium v1 signatures). Observations are float32 in [-1, 1] (the observation table
    of the config's perception mode); actions are the cell's action indices; only the actions
    of `action_masks()` (also info["action_mask"]) are valid, and stepping another raises
    ValueError. reset(seed=None) continues from the last seed + 1 (0 first)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, config: Union[None, str, os.PathLike, Config] = None,
                 overrides: Overrides = None, *, cell: Optional[str] = None,
                 perception: Optional[str] = None, physics: Optional[str] = None,
                 render_mode: Optional[str] = "rgb_array"):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: accepted None or 'rgb_array'")
        self._make(config, overrides, cell, perception, physics)
        self._env = _core.Env(self.config)
        self.render_mode = render_mode
        self.observation_space = self.single_observation_space
        self.action_space = self.single_action_space
        self._next_seed = 0

    @property
    def done(self) -> bool:
        """Whether the episode has ended (step() then raises until the next reset())."""
        return self._env.done

    @property
    def sim_time_s(self) -> float:
        return self._env.sim_time_s

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts the episode of `seed` (the seed hrc_eval gives episode i: --seed + i) and
        returns (obs, info) with info["action_mask"] and info["seed"]."""
        if options:
            raise ValueError(f"reset(options=...): no options are accepted, got {sorted(options)}")
        seed = self._next_seed if seed is None else _seed_int(seed)
        if gymnasium is not None:
            super().reset(seed=seed)
        self._next_seed = seed + 1
        obs, mask = self._env.reset(seed)
        return obs, {"action_mask": mask, "seed": seed}

    def step(self, action):
        """Runs `action` to the next decision. Returns (obs, reward, terminated, truncated, info);
        info holds action_mask, halt, halts, halted_s, slowed_s, proximity_s, speed_override,
        separation_m, sim_time_s, duration_s, success, physics_fault, redundant_tool_change,
        needless_wait, and at the episode's end "episode" (hrc_eval --csv's columns)."""
        action = _action_int(action)
        if not 0 <= action < self.num_actions:  # (beyond the C++ int: TypeError there)
            raise ValueError(f"action {action} outside [0, {self.num_actions - 1}]")
        obs, _, reward, terminated, truncated, info = self._env.step(action)
        return obs, reward, terminated, truncated, info

    def action_masks(self) -> np.ndarray:
        """The valid actions now (bool, num_actions): sb3-contrib's MaskablePPO reads this."""
        return self._env.action_mask()

    def observe(self) -> np.ndarray:
        """The observation of the current state."""
        return self._env.observe()

    def render(self) -> Optional[np.ndarray]:
        """An RGB frame (render.height, render.width, 3) of the twin now, drawn through OSMesa
        (the config's render.* keys: size and camera), with the overlay of hrc_render."""
        if self.render_mode is None:
            return None
        return self._env.render()

    def close(self):
        self._env.close()

    # the twin as a value: for planners written in Python
    def snapshot(self) -> EnvState:
        """Returns the complete state (twin and decision process); the environment is unchanged."""
        return self._env.snapshot()

    def restore(self, state: EnvState):
        """Restores an exact copy of `state` (a snapshot of an environment of the same cell)."""
        self._env.restore(state)

    def fork(self, state: EnvState, human_seed: int):
        """Restores `state` with a new future of the human drawn from `human_seed` (the planners'
        branches: the same seed gives the same future)."""
        self._env.fork(state, int(human_seed))

    def state_from_bytes(self, data: bytes) -> EnvState:
        """Reads a state written by EnvState.to_bytes()."""
        return self._env.state_from_bytes(data)

    def episode(self) -> dict:
        """The statistics of the episode so far, under hrc_eval --csv's column names."""
        return self._env.episode()

    def __repr__(self):
        return (f"hrc_twin.Env(cell={self.config.cell_name!r}, perception={self.config.perception!r}, "
                f"physics={self.config.physics!r})")


def _seed_int(seed) -> int:
    """`seed` as an int in [0, 2^64 - 1] (Python and NumPy integers; else ValueError)."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed {seed!r}: expected an integer in [0, 2^64 - 1]")
    seed = int(seed)
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed {seed}: expected an integer in [0, 2^64 - 1]")
    return seed


def _action_int(action) -> int:
    a = np.asarray(action)
    if a.ndim != 0 or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"action {action!r}: expected one integer action index")
    return int(a)


class VecEnv(_CellFacts):
    """N environments stepped together by the C++ VecEnv's thread pool (the GIL released while
    they step), with Gymnasium's vector signatures and same-step autoreset: where an episode
    ends, the returned observation is the next episode's first and infos hold final_obs (rows
    valid where infos["_final_obs"]) and final_info (the ended episodes' statistics, as arrays
    with the mask "_episode"). Environment i runs the episodes of seeds seed + i + N * k, so
    N * K episodes cover hrc_eval's seeds seed ... seed + N * K - 1.

    The arrays returned are the C++ batch buffers themselves (read-only views, no copies): the
    next step overwrites them. Pass copy=True for copies (or copy before torch.from_numpy,
    which warns on a read-only array)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 8, config: Union[None, str, os.PathLike, Config] = None,
                 overrides: Overrides = None, *, cell: Optional[str] = None,
                 perception: Optional[str] = None, physics: Optional[str] = None,
                 threads: int = 0, seed: int = 0, copy: bool = False):
        self._make(config, overrides, cell, perception, physics)
        self._env = _core.VecEnv(self.config, int(num_envs), int(threads), _seed_int(seed))
        self.num_envs = self._env.num_envs
        self.copy = copy
        self.observation_space = Box(low=-1.0, high=1.0, shape=(self.num_envs, self.obs_dim),
                                     dtype=np.float32)
        self.action_space = MultiDiscrete(np.full(self.num_envs, self.num_actions))
        self._bind()
        self.closed = False

    def _bind(self):
        self._buf = self._env.buffers()
        for a in self._buf.values():
            a.flags.writeable = False

    @property
    def threads(self) -> int:
        return self._env.threads

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self.copy else a

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts every environment's episode. With a `seed`, the episode counters restart at it
        (environment i's next episode is seed + i); without, the episodes in progress restart.
        Returns (obs, infos) with infos["action_mask"]."""
        if options:
            raise ValueError(f"reset(options=...): no options are accepted, got {sorted(options)}")
        self._env.reset(None if seed is None else _seed_int(seed))
        self._bind()
        return self._out(self._buf["obs"]), {"action_mask": self._out(self._buf["action_mask"])}

    def step(self, actions):
        """Steps environment i with actions[i] (valid under its mask; else ValueError naming it).
        Returns (obs, rewards, terminations, truncations, infos)."""
        self._env.step(self._actions(actions))
        b = self._buf
        infos: Dict[str, Any] = {"action_mask": self._out(b["action_mask"])}
        ended = b["terminated"] | b["truncated"]
        if ended.any():
            episode = self._episode_arrays(self._env.finished())
            infos["final_obs"] = b["final_obs"].copy()
            infos["_final_obs"] = ended
            infos["final_info"] = {"episode": episode, "_episode": ended}
            infos["_final_info"] = ended
            infos["episode"] = episode
            infos["_episode"] = ended
        return (self._out(b["obs"]), self._out(b["reward"]), self._out(b["terminated"]),
                self._out(b["truncated"]), infos)

    def _actions(self, actions) -> np.ndarray:
        """`actions` as the int32 array the C++ side reads, refusing what the cast would change:
        non-integers (1.5 would truncate to 1) and values outside [0, num_actions - 1] (2^32
        would wrap to 0); the C++ side checks the shape and the masks."""
        a = np.asarray(actions)
        if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions: expected integer action indices, got dtype {a.dtype}")
        if a.ndim == 1:
            bad = np.flatnonzero((a < 0) | (a >= self.num_actions))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"actions[{i}] = {a[i]} outside [0, {self.num_actions - 1}]")
        return a.astype(np.int32)

    def _episode_arrays(self, finished) -> Dict[str, np.ndarray]:
        n = self.num_envs
        out: Dict[str, np.ndarray] = {}
        for env_index, episode in finished:
            for key, value in episode.items():
                if key not in out:
                    dtype = (np.float64 if isinstance(value, float) else
                             np.uint64 if key == "seed" else np.int64)
                    out[key] = np.zeros(n, dtype=dtype)
                out[key][env_index] = value
        return out

    def action_masks(self) -> np.ndarray:
        """The valid actions of every environment now (bool, (num_envs, num_actions))."""
        return self._out(self._buf["action_mask"])

    def close(self):
        """Stops the environments' worker threads; the environment cannot be used after."""
        self._buf = {}
        self._env = None
        self.closed = True

    def __repr__(self):
        return (f"hrc_twin.VecEnv(num_envs={self.num_envs}, cell={self.config.cell_name!r}, "
                f"perception={self.config.perception!r}, physics={self.config.physics!r})")


class Policy:
    """A policy of the registry (greedy, the planners, ...) or a trained run, one instance per
    environment. `act(env)` works for every policy (heuristics and planners read the twin);
    a trained run is also a callable `policy(obs, mask)` on one observation (returns an int) or
    a batch (returns an int64 array), as hrc_eval acts with it."""

    def __init__(self, name: str, config: Config):
        self._policy = _core.Policy(os.fspath(name), config)
        self.config = config

    @property
    def name(self) -> str:
        return self._policy.name

    @property
    def label(self) -> str:
        return self._policy.label

    @property
    def learned(self) -> bool:
        """Whether the policy acts from the observation alone (a trained run)."""
        return self._policy.learned

    def reset(self, seed: int):
        """Called at the start of each episode with its seed (sampling policies, planners)."""
        self._policy.reset(int(seed))

    def act(self, env: Env) -> int:
        """The action for the current decision of `env`."""
        return self._policy.act(env._env)

    def __call__(self, obs, mask):
        obs = np.asarray(obs, dtype=np.float32)
        mask = np.asarray(mask, dtype=bool)
        if not self.learned:
            raise TypeError(f"policy {self.name!r} reads the twin, not the observation: "
                            "call policy.act(env)")
        if obs.ndim == 1:
            return int(self._policy.predict(obs[None, :], mask[None, :])[0])
        return self._policy.predict(obs, mask)

    def evaluate(self, obs, mask):
        """(action, masked action probabilities, value or None) of one observation."""
        return self._policy.evaluate(np.asarray(obs, dtype=np.float32),
                                     np.asarray(mask, dtype=bool))

    def __repr__(self):
        return f"hrc_twin.Policy({self.name!r})"


def load_policy(run_or_name: Union[str, os.PathLike], config: Union[None, str, Config] = None,
                overrides: Overrides = None, **shorthands) -> Policy:
    """Returns the policy `run_or_name`: a registered name (see policy_names()) or a run folder
    / checkpoint file (e.g. "docs/runs/proactive"), checked against the config's observation
    layout and cell as hrc_eval checks it (CheckpointError naming the file and both layouts)."""
    return Policy(os.fspath(run_or_name), make_config(config, overrides, **shorthands))


def evaluate(policy: Union[Policy, str], episodes: int = 5, seed: int = 1000,
             env: Optional[Env] = None, **env_args) -> List[dict]:
    """Runs `episodes` episodes of seeds seed, seed + 1, ... (hrc_eval --episodes --seed) on
    `env` (made from env_args if not given) and returns their info["episode"] dicts."""
    env = env if env is not None else Env(**env_args)
    if not isinstance(policy, Policy):
        policy = load_policy(policy, env.config)
    out = []
    for i in range(episodes):
        policy.reset(seed + i)
        obs, info = env.reset(seed=seed + i)
        while True:
            if policy.learned:
                action = policy(obs, info["action_mask"])
            else:
                action = policy.act(env)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                out.append(info["episode"])
                break
    return out


def torch_policy(run: Union[str, os.PathLike], config: Union[None, str, Config] = None,
                 overrides: Overrides = None, **shorthands):
    """Returns the trained run's actor as a torch.nn.Module (Debian's python3-torch): forward(obs
    [B, obs_dim] float32, mask [B, num_actions] bool) -> actions [B] int64, the first largest
    valid logit, as hrc_eval acts."""
    from .torch_export import build_module
    cfg = make_config(config, overrides, **shorthands)
    return build_module(_core.export_network(os.fspath(run), cfg), cfg.action_names)


def export_torch(run: Union[str, os.PathLike], path: Union[str, os.PathLike],
                 config: Union[None, str, Config] = None, overrides: Overrides = None,
                 **shorthands) -> str:
    """Writes the trained run's actor as TorchScript to `path` (load it with torch.jit.load,
    without hrc_twin) and returns the path."""
    module = torch_policy(run, config, overrides, **shorthands)
    from .torch_export import save_scripted
    return save_scripted(module, os.fspath(path))
