"""A curriculum of target distances: start with a target near the start along the exact
shortest path, and move it further each time the agent succeeds often enough
(docs/learning.md).

``Curriculum(levels=[20, 40, (40, 120), None])`` holds the levels, each a ``target_distance``
(a distance in metres, a range ``(low, high)``, or ``None``: the scenario's own target, which
should be the last). ``record(success)`` takes each finished episode's outcome; once the last
``window`` episodes of a level reach ``promote_at`` success, the next level starts.
``apply(env)`` sets the current level on anything with ``set_task(target_distance=...)``: the
single env, ``make_vec``'s batch, the stable-baselines3 VecEnv (``drone_buildings.sb3``).
``CurriculumCallback(curriculum)`` does both inside stable-baselines3's ``learn``, reading
``info["is_success"]`` of the episodes that end, and logs ``curriculum/level``.

Bad settings (no levels, a level that is not a distance, a range or ``None``, a threshold
outside (0, 1], a window below 1) raise ``ConfigError`` naming what is allowed.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

from drone_buildings._core import ConfigError

Level = "float | tuple[float, float] | None"


def _check_level(level: Any) -> float | tuple[float, float] | None:
    if level is None:
        return None
    if isinstance(level, (int, float)) and not isinstance(level, bool) and level > 0:
        return float(level)
    if (
        isinstance(level, (tuple, list))
        and len(level) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in level)
        and 0 < level[0] <= level[1]
    ):
        return (float(level[0]), float(level[1]))
    raise ConfigError(
        f"curriculum level {level!r}; allowed: a distance > 0 m, a range (low, high) with "
        "0 < low <= high, or None (the scenario's own target)"
    )


class Curriculum:
    """Target distances that rise as the success rate does (see the module's docstring)."""

    def __init__(self, levels: Sequence[Any], promote_at: float = 0.8, window: int = 200) -> None:
        if isinstance(levels, (str, bytes)) or not hasattr(levels, "__len__") or len(levels) == 0:
            raise ConfigError(
                f"a curriculum needs at least one level, got {levels!r}; allowed: a list of "
                "distances (m), ranges (low, high) or None"
            )
        if not (isinstance(promote_at, (int, float)) and 0 < promote_at <= 1):
            raise ConfigError(f"promote_at = {promote_at!r} must be a success rate in (0, 1]")
        if not (isinstance(window, int) and window >= 1):
            raise ConfigError(f"window = {window!r} must be an integer >= 1 (episodes)")
        self.levels = [_check_level(v) for v in levels]
        self.promote_at = float(promote_at)
        self.window = window
        self.level = 0
        self._recent: deque[bool] = deque(maxlen=window)
        self.history: list[tuple[int, int]] = []  # (episodes so far, level) at each promotion
        self.episodes = 0

    @property
    def target_distance(self) -> float | tuple[float, float] | None:
        """The current level's ``target_distance``."""
        return self.levels[self.level]

    @property
    def done(self) -> bool:
        """Whether the last level is on."""
        return self.level == len(self.levels) - 1

    def success_rate(self) -> float:
        """Success over this level's recent episodes (0 before any)."""
        return sum(self._recent) / len(self._recent) if self._recent else 0.0

    def record(self, success: bool) -> bool:
        """Takes one finished episode; returns whether the level went up."""
        self.episodes += 1
        self._recent.append(bool(success))
        if not self.done and len(self._recent) == self.window and self.success_rate() >= self.promote_at:
            self.level += 1
            self._recent.clear()
            self.history.append((self.episodes, self.level))
            return True
        return False

    def apply(self, env: Any) -> None:
        """Sets the current level on ``env``: its ``set_task``, the unwrapped env's, or through
        ``env_method("set_task", ...)`` on any stable-baselines3 VecEnv (``DummyVecEnv`` and
        ``SubprocVecEnv`` of single envs, as rl-zoo3 makes them, or the Rust batch)."""
        target = getattr(env, "set_task", None) or getattr(getattr(env, "unwrapped", None), "set_task", None)
        if target is None and hasattr(env, "env_method"):
            env.env_method("set_task", target_distance=self.target_distance)
            return
        if target is None:
            raise ConfigError(f"{type(env).__name__} has no set_task(target_distance=...)")
        target(target_distance=self.target_distance)


def curriculum_callback(levels: Sequence[Any], promote_at: float = 0.8, window: int = 200, verbose: int = 0) -> Any:
    """``CurriculumCallback(Curriculum(levels, promote_at, window))``: the form rl-zoo3's
    ``callback:`` entry of a hyperparameter file calls (``drone_buildings.curriculum.curriculum_callback``
    with these keyword arguments)."""
    return CurriculumCallback(Curriculum(levels, promote_at=promote_at, window=window), verbose=verbose)


def CurriculumCallback(curriculum: Curriculum, verbose: int = 0) -> Any:
    """A stable-baselines3 callback that records every finished episode's success in
    ``curriculum``, sets the next level on the training env when it rises, and logs
    ``curriculum/level`` and ``curriculum/success_rate``. Needs stable-baselines3."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Callback(BaseCallback):
        def _on_training_start(self) -> None:
            curriculum.apply(self.training_env)

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done and curriculum.record(bool(info.get("is_success", False))):
                    curriculum.apply(self.training_env)
                    if self.verbose:
                        print(
                            f"curriculum: level {curriculum.level} ({curriculum.target_distance!r}) "
                            f"at {self.num_timesteps} steps"
                        )
            self.logger.record("curriculum/level", curriculum.level)
            self.logger.record("curriculum/success_rate", curriculum.success_rate())
            return True

    return _Callback(verbose)
