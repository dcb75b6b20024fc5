"""Loading stable-baselines3 checkpoints anywhere: ``load_sb3(path)``.

A checkpoint's ``data`` (the JSON inside the ``.zip``) holds some of its entries as cloudpickle
blobs (``":serialized:"``): the spaces, the policy class, the schedules, the rollout's last
observation, the episode buffers. They unpickle only where the modules they name exist: a
checkpoint saved under numpy 2 names ``numpy._core``, so under numpy 1.x ``PPO.load`` fails
with ``ModuleNotFoundError: numpy._core``. None of them is needed to act: the weights are
``torch`` state dicts, and the spaces follow from the env arguments the sidecar records.

``load_sb3`` therefore unpickles nothing (but a ``policy_kwargs`` its JSON cannot rebuild). It
reads the zip's JSON itself, makes the env from the sidecar (``gym.make("DroneBuildings-v0",
**sidecar)``; spaces do not depend on the map), checks the spaces the JSON records in plain text
against the env's, and passes SB3 ``custom_objects`` for every serialized key it finds, whatever
the SB3 version:

=============================  ==========================================================
key                            replaced by
=============================  ==========================================================
``observation_space``,         the env's
``action_space``
``policy_class``               the algorithm's alias of the class the JSON names
                               (``MlpPolicy``, ``MultiInputPolicy``, ``MlpLstmPolicy`` ...),
                               else ``Mlp*`` / ``MultiInput*`` by the env's observation space
schedules (``lr_schedule``,    SB3's constant schedule of the value the JSON records
``clip_range``, ...)           (``ConstantSchedule(val=...)``), else of SB3's default
``ep_info_buffer``,            empty deques of the recorded window
``ep_success_buffer``
``train_freq``                 one step (it only paces training)
``policy_kwargs``              rebuilt from the JSON (classes imported by their recorded name);
                               unpickled only if a value is neither plain nor a class
anything else                  ``None`` (``_last_obs``, ``_last_episode_starts``,
                               ``rollout_buffer_class``, ``action_noise``, ...: SB3 rebuilds
                               or resets them before training)
=============================  ==========================================================

The weights are SB3's own ``set_parameters(..., exact_match=True)``: the model predicts what
``PPO.load`` would, action for action (``tests/test_checkpoints.py``). Schedules become
constants: a model trained further after ``load_sb3`` uses the recorded value (a linear schedule
is lost).
"""

from __future__ import annotations

import base64
import json
import re
import zipfile
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from drone_buildings._core import ConfigError

__all__ = [
    "CheckpointMismatch",
    "custom_objects",
    "detect_algo",
    "load_sb3",
    "read_data",
    "read_sidecar",
    "sb3_class",
    "sidecar_path",
    "space_mismatch",
]

ENV_ID = "DroneBuildings-v0"
#: sb3-contrib's algorithms, by lower-case name (the others are stable_baselines3's upper-case names)
_CONTRIB = {
    "recurrentppo": "RecurrentPPO",
    "maskableppo": "MaskablePPO",
    "qrdqn": "QRDQN",
    "tqc": "TQC",
    "trpo": "TRPO",
    "ars": "ARS",
    "crossq": "CrossQ",
}
#: the policies' modules, as the JSON records them, to the algorithm that owns them
_MODULE_ALGO = (
    ("sb3_contrib.common.recurrent", "recurrentppo"),
    ("sb3_contrib.common.maskable", "maskableppo"),
    ("sb3_contrib.qrdqn", "qrdqn"),
    ("sb3_contrib.tqc", "tqc"),
    ("sb3_contrib.crossq", "crossq"),
    ("stable_baselines3.sac", "sac"),
    ("stable_baselines3.td3", "td3"),
    ("stable_baselines3.dqn", "dqn"),
)
_DEFAULT_SCHEDULE = {"lr_schedule": 3e-4, "learning_rate": 3e-4, "clip_range": 0.2}


class CheckpointMismatch(ConfigError):
    """The checkpoint's spaces (or weights) do not fit the env its sidecar (or the caller) makes."""


def sidecar_path(path: str | Path) -> Path | None:
    """The env sidecar of a checkpoint: ``<path>.env.json``, else ``model.env.json`` beside it
    (``examples/train_sb3.py``'s ``final.zip`` shares ``model.zip``'s); ``None`` if neither exists."""
    p = Path(path)
    for side in (p.with_suffix(".env.json"), p.with_name("model.env.json")):
        if side.is_file():
            return side
    return None


def read_sidecar(path: str | Path) -> dict[str, Any]:
    """The ``gym.make`` arguments a checkpoint was trained with (its sidecar; ``{}`` if none)."""
    side = sidecar_path(path)
    return json.loads(side.read_text()) if side is not None else {}


def read_data(path: str | Path) -> dict[str, Any]:
    """The checkpoint's ``data`` JSON as stored: serialized entries stay ``{":serialized:": ...}``."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, OSError) as e:
        raise ConfigError(f"{path}: not a stable-baselines3 checkpoint ({type(e).__name__}: {e})") from e


def _serialized(entry: Any) -> bool:
    return isinstance(entry, dict) and ":serialized:" in entry


def _recorded_class(entry: Any) -> tuple[str, str]:
    """(module, class name) of a serialized class, from the JSON's ``__module__`` and method reprs."""
    if not isinstance(entry, dict):
        return "", ""
    module = str(entry.get("__module__", ""))
    for v in entry.values():
        m = re.match(r"<function (\w+)\.", str(v))
        if m:
            return module, m.group(1)
    return module, ""


def detect_algo(data: dict[str, Any]) -> str:
    """The algorithm that wrote ``data`` (lower case, as ``sb3:<algo>:`` takes it): from the module
    of the recorded policy class and the keys, PPO when nothing says otherwise."""
    module, _ = _recorded_class(data.get("policy_class"))
    if "_last_lstm_states" in data:
        return "recurrentppo"
    for prefix, algo in _MODULE_ALGO:
        if module.startswith(prefix):
            return algo
    if module.startswith("stable_baselines3.common") and "clip_range" not in data and "n_epochs" not in data:
        return "a2c"
    return "ppo"


def sb3_class(algo: str) -> type:
    """The algorithm class for a name (``ppo``, ``sac``, ``td3``, ``a2c``, ``dqn``, ``recurrentppo`` ...)."""
    name = algo.lower()
    try:
        if name in _CONTRIB:
            try:
                import sb3_contrib
            except ImportError as e:
                raise ConfigError(f"sb3:{name} policies need sb3-contrib: pip install 'drone-buildings[sb3]'") from e
            return getattr(sb3_contrib, _CONTRIB[name])
        import stable_baselines3 as sb3
    except ImportError as e:
        raise ConfigError("sb3 policies need stable-baselines3: pip install 'drone-buildings[sb3]'") from e
    cls = getattr(sb3, name.upper(), None)
    if not isinstance(cls, type):
        raise ConfigError(f"unknown stable-baselines3 algorithm {algo!r}")
    return cls


def _policy_class(algo_cls: type, entry: Any, observation_space: Any) -> type:
    from gymnasium import spaces

    aliases: dict[str, type] = dict(getattr(algo_cls, "policy_aliases", {}))
    _, name = _recorded_class(entry)
    for cls in aliases.values():
        if cls.__name__ == name:
            return cls
    prefix = "MultiInput" if isinstance(observation_space, spaces.Dict) else "Mlp"
    for alias, cls in aliases.items():
        if alias.startswith(prefix):
            return cls
    raise ConfigError(f"{algo_cls.__name__} has no {prefix} policy (aliases: {', '.join(aliases)})")


def _constant_schedule(value: float) -> Any:
    try:  # SB3 >= 2.6: a picklable class
        from stable_baselines3.common.utils import ConstantSchedule

        return ConstantSchedule(value)
    except ImportError:
        from stable_baselines3.common.utils import get_schedule_fn

        return get_schedule_fn(value)


def _schedule_value(key: str, entry: dict[str, Any], data: dict[str, Any]) -> float:
    for v in entry.values():
        m = re.search(r"val=([-+0-9.eE]+|inf|nan)", str(v))
        if m:
            return float(m.group(1))
    lr = data.get("learning_rate")
    if key == "lr_schedule" and isinstance(lr, (int, float)):
        return float(lr)
    return _DEFAULT_SCHEDULE.get(key, 0.0)


def _is_schedule(key: str, entry: dict[str, Any]) -> bool:
    kind = str(entry.get(":type:", ""))
    return (
        key.endswith("_schedule")
        or key in ("clip_range", "clip_range_vf", "learning_rate")
        or "Schedule" in kind
        or "function" in kind
    )


def _named_class(text: Any) -> Any:
    """The class a JSON string ``"<class 'torch.nn.modules.activation.ReLU'>"`` names, imported by
    name (not unpickled); ``None`` if the string names none that imports."""
    import importlib

    m = re.fullmatch(r"<class '([\w.]+)\.(\w+)'>", str(text))
    if not m:
        return None
    try:
        return getattr(importlib.import_module(m.group(1)), m.group(2))
    except (ImportError, AttributeError):
        return None


def _policy_kwargs(entry: dict[str, Any]) -> dict[str, Any]:
    """A serialized ``policy_kwargs`` (it holds a class: A2C's RMSprop, an activation function)
    from the JSON's first-level record: plain values as they are, classes imported by name; the
    pickle only if some value is neither (a ``ConfigError`` if that fails too)."""
    out: dict[str, Any] = {}
    for k, v in entry.items():
        if k.startswith(":"):
            continue
        if isinstance(v, str) and v.startswith("<"):
            cls = _named_class(v)
            if cls is None:
                break
            out[k] = cls
        else:
            out[k] = v
    else:
        return out
    try:
        import cloudpickle

        return cloudpickle.loads(base64.b64decode(entry[":serialized:"]))
    except Exception as e:  # noqa: BLE001 - any unpickling failure
        raise ConfigError(
            f"the checkpoint's policy_kwargs hold {k}={v}, which neither imports nor unpickles here ({e})"
        ) from e


def custom_objects(data: dict[str, Any], algo_cls: type, env: Any) -> dict[str, Any]:
    """A replacement for every serialized entry of ``data`` (see the module's table)."""
    out: dict[str, Any] = {}
    for key, entry in data.items():
        if not _serialized(entry):
            continue
        if key == "observation_space":
            out[key] = env.observation_space
        elif key == "action_space":
            out[key] = env.action_space
        elif key == "policy_class":
            out[key] = _policy_class(algo_cls, entry, env.observation_space)
        elif key == "policy_kwargs":  # shapes the network: rebuilt from the JSON's plain record
            out[key] = _policy_kwargs(entry)
        elif key in ("ep_info_buffer", "ep_success_buffer"):
            out[key] = deque(maxlen=int(data.get("_stats_window_size", 100) or 100))
        elif key == "train_freq":
            out[key] = (1, "step")
        elif _is_schedule(key, entry):
            out[key] = _constant_schedule(_schedule_value(key, entry, data))
        else:
            out[key] = None
    return out


def _parse_array(text: Any) -> np.ndarray | None:
    """A numpy array from its ``str`` as the JSON records it; ``None`` if summarised (``...``)."""
    if not isinstance(text, str) or "..." in text:
        return None
    try:
        return np.array([float(t) for t in text.replace("[", " ").replace("]", " ").split()])
    except ValueError:
        return None


def space_mismatch(entry: Any, space: Any) -> str | None:
    """How a space as the JSON records it differs from ``space`` (``None``: no difference seen).

    The JSON keeps a serialized space's type and, in plain text, its first-level attributes: a
    Box's shape, dtype and bounds (as numpy prints them), a Discrete's ``n``."""
    from gymnasium import spaces

    if not isinstance(entry, dict):
        return None
    m = re.search(r"'([\w.]+)'", str(entry.get(":type:", "")))
    kind = m.group(1).rsplit(".", 1)[-1] if m else ""
    if kind and kind != type(space).__name__:
        return f"{kind} vs the env's {space}"
    if isinstance(space, spaces.Box):
        shape = entry.get("_shape")
        if shape is not None and tuple(shape) != space.shape:
            return f"shape {tuple(shape)} vs the env's {space.shape}"
        dtype = entry.get("dtype")
        if dtype is not None and np.dtype(str(dtype)) != space.dtype:
            return f"dtype {dtype} vs the env's {space.dtype}"
        for bound in ("low", "high"):
            stored = _parse_array(entry.get(bound))
            env_bound = np.asarray(getattr(space, bound), dtype=float).ravel()
            if stored is not None and (stored.size != env_bound.size or not np.allclose(stored, env_bound)):
                return f"{bound} bounds differ from the env's ({entry.get(bound)} vs {env_bound})"
    elif isinstance(space, spaces.Discrete):
        n = entry.get("n")
        if isinstance(n, int) and n != int(space.n):
            return f"n {n} vs the env's {space.n}"
    return None


def load_sb3(
    path: str | Path,
    algo: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    device: str = "cpu",
    env: Any = None,
) -> Any:
    """A stable-baselines3 model from a checkpoint, without unpickling any of its parts.

    ``path``: the ``.zip``. ``algo``: ``"ppo"``, ``"sac"``, ``"td3"``, ``"a2c"``, ``"dqn"``,
    ``"recurrentppo"`` ... (``None``: ``detect_algo`` of the zip's JSON). ``env_kwargs``:
    ``gym.make`` arguments over the sidecar's (``read_sidecar``). ``env``: an env (or VecEnv) to
    take the spaces from instead of making one. ``device``: torch's (``"cpu"``).

    Raises ``ConfigError`` if the file is not a checkpoint or the algorithm's package is missing,
    and ``CheckpointMismatch`` (a ``ConfigError``) naming the difference when the spaces the
    checkpoint records, or its weights' sizes, do not fit the env's spaces. The model has no env
    attached (as ``PPO.load(path)``); ``model.observation_space`` is the env's."""
    data = read_data(path)
    cls = sb3_class(algo or detect_algo(data))
    made = None
    if env is None:
        import gymnasium as gym

        import drone_buildings  # noqa: F401 - registers the env id

        kw = {**read_sidecar(path), **(env_kwargs or {})}
        env = made = gym.make(ENV_ID, **kw)
    try:
        for what in ("observation", "action"):
            why = space_mismatch(data.get(f"{what}_space"), getattr(env, f"{what}_space"))
            if why:
                raise CheckpointMismatch(f"the model's {what} space does not match the env: {why}")
        objects = custom_objects(data, cls, env)
        try:
            return cls.load(path, device=device, custom_objects=objects, print_system_info=False)
        except RuntimeError as e:  # the weights do not fit the networks built for the env's spaces
            if "size mismatch" in str(e):
                sizes = "; ".join(re.findall(r"size mismatch for [^\n]*", str(e))[:3])
                raise CheckpointMismatch(
                    f"the model's weights do not fit the env's spaces (observation {env.observation_space}, "
                    f"action {env.action_space}): {sizes}"
                ) from e
            raise
    finally:
        if made is not None:
            made.close()
