"""The one episode loop of the package, ``fly_episode``: the ``fly`` and ``paper`` commands, the
evaluation harness (``drone_buildings.evaluate.episode``) and the docs' scripts fly through it,
so a policy meets the same calls in the same order wherever it flies. A leaf: it needs numpy
and nothing of the package, so the baselines and the harness both import it without a circle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

OnStep = Callable[[int, dict[str, Any], bool], None]


def fly_episode(
    env: Any, policy: Any, seed: int = 0, *, on_step: OnStep | None = None, finish: bool = True
) -> dict[str, Any]:
    """Flies one episode of ``policy`` through ``env``, reset with ``seed``.

    ``policy`` is any object with stable-baselines3's ``predict(obs, state=None,
    episode_start=None, deterministic=True)``: the planner-PID baseline, an SB3 model, the
    harness's ``random`` and ``hover``. Its ``reset(env)``, if it has one, is called after
    ``env.reset``; ``predict`` then gets the recurrent state back and ``episode_start`` true on
    the first step only, and acts deterministically. ``on_step(steps, info, done)`` is called
    after the reset (and the policy's reset) with ``steps`` 0, and after every step.

    With ``finish`` (the default), a policy with ``finish(observation, contact)`` (the planner-PID
    baseline) is told how the episode ended, and its answer and its ``log()`` come back as
    ``metrics`` and ``log``; the harness passes ``finish=False``, as it measures the flight on
    the env's true state itself and keeps no log.

    Returns a dict: ``obs`` (the last observation), ``info`` (the last step's), ``return``,
    ``steps``, ``terminated``, ``truncated``, and ``metrics`` and ``log`` as above.
    """
    obs, info = env.reset(seed=seed)
    if callable(getattr(policy, "reset", None)):
        policy.reset(env)
    if on_step is not None:
        on_step(0, info, False)
    shape = env.action_space.shape
    first, later = np.ones((1,), bool), np.zeros((1,), bool)
    state, start = None, first
    total, steps = 0.0, 0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        start = later
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, np.float32).reshape(shape))
        total += float(reward)
        steps += 1
        done = bool(terminated or truncated)
        if on_step is not None:
            on_step(steps, info, done)
        if done:
            break
    out: dict[str, Any] = {
        "obs": obs,
        "info": info,
        "return": total,
        "steps": steps,
        "terminated": terminated,
        "truncated": truncated,
    }
    if finish and callable(getattr(policy, "finish", None)):
        out["metrics"] = policy.finish(obs, contact=info["collision"] is not None)
        if callable(getattr(policy, "log", None)):
            out["log"] = policy.log()
    return out
