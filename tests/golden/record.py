"""Golden episodes: a fixed set of deterministic cases run through the public Python API of
whichever ``drone_buildings`` is importable, each reduced to sha256 digests of everything it
produced plus a few readable scalars.

``python tests/golden/record.py`` writes ``tests/golden/episodes.json`` next to this file;
``tests/test_golden.py`` re-runs every case against the installed build and compares. The
point is to prove that a change meant to keep behaviour (a refactor of the Rust crate, say)
keeps every episode bit for bit.

What goes into a digest (see ``_feed``): numpy arrays as dtype (little-endian), shape and raw
bytes; Python floats as float64 bytes; ints, bools, None and strings exactly; dicts with their
keys sorted. Keys that hold a measured duration (``TIMING_KEYS``) are dropped wherever they
appear: they differ from run to run. Nothing machine-dependent is recorded.

Inputs that come from numpy's random generator (the "random" actions) are digested too, in the
``actions`` field: if a numpy upgrade ever changed ``Generator.random``'s stream, the test
would name ``actions`` and not blame the build. Only ``Generator.random`` (bits to doubles)
is used, the one draw numpy's stream policy is least likely to touch.
"""

from __future__ import annotations

import hashlib
import json
import struct
import sys
from collections.abc import Callable
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import drone_buildings
import gymnasium as gym
import numpy as np
from drone_buildings import PlannerPidPolicy, Scenario, Trajectory, _core, plan, tune_pid

FORMAT = 1
EPISODES_JSON = Path(__file__).with_name("episodes.json")

# Measured durations (wall clock or CPU time): PlanResult.seconds / plan_path()["seconds"],
# the pilots' and simulate_flight's metrics cpu_s and tuning_cpu_s, the sensed pilot's
# replans() cpu_s, wall_s and plan_s.
TIMING_KEYS = frozenset({"seconds", "cpu_s", "tuning_cpu_s", "wall_s", "plan_s"})

ENV_ID = "DroneBuildings-v0"
ALGORITHMS = ("cpso", "firefly", "bees", "hybrid", "visibility")

REALISM = dict(
    wind={"velocity": (2.0, -1.0, 0.2), "gust": 0.8, "gust_tau": 1.5},
    drag={"linear": 0.3, "angular": 0.01},
    randomize=0.1,
    motor_tau=0.05,
    obs_noise={
        "position": 0.05,
        "velocity": 0.05,
        "attitude": 0.01,
        "rates": 0.02,
        "lidar": 0.02,
        "lidar_dropout": 0.1,
    },
)


# --- canonical bytes ---------------------------------------------------------------------


def _feed(h: Any, v: Any) -> None:
    """Feeds ``v`` into hash ``h`` as unambiguous, type-tagged bytes."""
    if v is None:
        h.update(b"N")
    elif isinstance(v, (bool, np.bool_)):
        h.update(b"B1" if v else b"B0")
    elif isinstance(v, (int, np.integer)):
        h.update(b"I%d;" % int(v))
    elif isinstance(v, (float, np.floating)):
        h.update(b"F" + struct.pack("<d", float(v)))
    elif isinstance(v, str):
        b = v.encode("utf-8")
        h.update(b"S%d;" % len(b) + b)
    elif isinstance(v, bytes):
        h.update(b"Y%d;" % len(v) + v)
    elif isinstance(v, np.ndarray):
        if v.dtype == object:
            h.update(b"O" + repr(v.shape).encode())
            for x in v.reshape(-1):
                _feed(h, x)
        else:
            a = np.ascontiguousarray(v, dtype=v.dtype.newbyteorder("<"))
            h.update(b"A" + a.dtype.str.encode() + repr(a.shape).encode() + b";")
            h.update(a.tobytes())
    elif isinstance(v, dict):
        keys = sorted((k for k in v if k not in TIMING_KEYS), key=str)
        h.update(b"D%d;" % len(keys))
        for k in keys:
            _feed(h, k)
            _feed(h, v[k])
    elif isinstance(v, (list, tuple)):
        h.update(b"L%d;" % len(v))
        for x in v:
            _feed(h, x)
    elif is_dataclass(v) and not isinstance(v, type):
        _feed(h, {f.name: getattr(v, f.name) for f in fields(v)})
    else:
        raise TypeError(f"no canonical bytes for {type(v).__name__}: {v!r}")


class Case:
    """The digests of one case: one per field (a named stream of values) and one over all of
    them in the order they were added, plus readable scalars."""

    def __init__(self) -> None:
        self._all = hashlib.sha256()
        self._fields: dict[str, Any] = {}
        self.scalars: dict[str, Any] = {}

    def add(self, field: str, value: Any) -> None:
        h = self._fields.get(field)
        if h is None:
            h = self._fields[field] = hashlib.sha256()
        _feed(h, value)
        _feed(self._all, field)
        _feed(self._all, value)

    def scalar(self, name: str, value: Any) -> None:
        if isinstance(value, (np.bool_, bool)):
            value = bool(value)
        elif isinstance(value, (np.integer, int)):
            value = int(value)
        elif isinstance(value, (np.floating, float)):
            value = float(value)
            if not np.isfinite(value):
                raise ValueError(f"scalar {name} = {value}: only finite numbers compare in JSON")
        elif value is not None and not isinstance(value, str):
            raise TypeError(f"scalar {name} must be a number, bool, str or None")
        self.scalars[name] = value
        _feed(self._all, "scalar:" + name)
        _feed(self._all, value)

    def result(self) -> dict[str, Any]:
        return {
            "sha256": self._all.hexdigest(),
            # 12 hex digits (48 bits) per field: enough to say which field changed
            "fields": {k: h.hexdigest()[:12] for k, h in sorted(self._fields.items())},
            "scalars": dict(sorted(self.scalars.items())),
        }


# --- env episodes ------------------------------------------------------------------------


def _u(rng: np.random.Generator, n: int = 4) -> np.ndarray:
    """``n`` uniform draws in [-1, 1)."""
    return rng.random(n) * 2.0 - 1.0


def _spaces(c: Case, env: Any) -> None:
    c.add(
        "spaces",
        [
            env.observation_space.low,
            env.observation_space.high,
            env.observation_space.shape,
            env.action_space.low,
            env.action_space.high,
        ],
    )


def _run_env(
    c: Case,
    env: gym.Env,
    steps: int,
    act: Callable[[np.ndarray, np.random.Generator], np.ndarray],
    rng_seed: int,
    reset_seed: int,
) -> None:
    """``steps`` steps of ``env`` with ``act(obs, rng)``; on an episode's end, a reset with the
    next seed (``reset_seed``, ``reset_seed + 1``, ...)."""
    _spaces(c, env)
    rng = np.random.default_rng(rng_seed)
    episodes = successes = collisions = truncations = 0
    total = 0.0
    obs, info = env.reset(seed=reset_seed)
    c.add("reset", [obs, info])
    for _ in range(steps):
        a = np.asarray(act(obs, rng), dtype=np.float32)
        c.add("actions", a)
        obs, reward, terminated, truncated, info = env.step(a)
        c.add("obs", obs)
        c.add("rewards", float(reward))
        c.add("flags", [bool(terminated), bool(truncated)])
        c.add("info", info)
        total += float(reward)
        if terminated or truncated:
            episodes += 1
            successes += bool(info["is_success"])
            collisions += info["collision"] is not None
            truncations += bool(truncated)
            obs, info = env.reset(seed=reset_seed + episodes)
            c.add("reset", [obs, info])
    c.add("scenario", env.unwrapped.scenario.to_toml())
    c.scalar("episodes", episodes)
    c.scalar("successes", successes)
    c.scalar("collisions", collisions)
    c.scalar("truncations", truncations)
    c.scalar("return", total)
    c.scalar("final_distance", info["distance"])


def _rotor_noise(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Rotor action: a climb with enough noise to tumble (episodes end on the ground, out of
    the bounds or against a building)."""
    u = _u(rng, 5)
    return np.clip(0.4 + 0.2 * u[4] + 0.3 * u[:4], -1.0, 1.0)


def _attitude_noise(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    u = _u(rng)
    return np.clip([0.1 + 0.2 * u[0], 0.3 * u[1], 0.3 * u[2], 0.5 * u[3]], -1.0, 1.0)


def _toward_target(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Velocity action: straight at the target (so the drone meets buildings), plus noise."""
    d = obs[3:6].astype(np.float64)
    u = _u(rng)
    return np.clip([d[0] / 20.0 + 0.3 * u[0], d[1] / 20.0 + 0.3 * u[1], d[2] / 2.0 + 0.2 * u[2], 0.3 * u[3]], -1.0, 1.0)


def _hover_noise_twr25(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Rotor action near hover at twr=2.5 (a = 2 / 2.5 - 1 = -0.2), climbing slowly."""
    return -0.19 + 0.05 * _u(rng)


def case_env_case1_rotor_100hz() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="case1", action_type="rotor", lidar_rays=16, control_hz=100)
    _run_env(c, env, 3000, _rotor_noise, rng_seed=1, reset_seed=100)
    return c


def case_env_case2_attitude_20hz() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="case2", action_type="attitude", control_hz=20)
    _run_env(c, env, 1500, _attitude_noise, rng_seed=2, reset_seed=200)
    return c


def case_env_random_velocity_10hz_8rays() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="random", action_type="velocity", lidar_rays=8, control_hz=10)
    _run_env(c, env, 1500, _toward_target, rng_seed=3, reset_seed=300)
    return c


def case_env_realism_velocity() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="case1", action_type="velocity", control_hz=20, **REALISM)
    _run_env(c, env, 1500, _toward_target, rng_seed=4, reset_seed=400)
    return c


def case_env_realism_rotor() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="case2", action_type="rotor", control_hz=100, lidar_rays=24, **REALISM)
    _run_env(c, env, 2000, _rotor_noise, rng_seed=5, reset_seed=500)
    return c


def case_env_no_lidar() -> Case:
    c = Case()
    env = gym.make(ENV_ID, scenario="case2", action_type="velocity", lidar_rays=0, control_hz=50)
    _run_env(c, env, 1500, _toward_target, rng_seed=6, reset_seed=600)
    return c


def case_env_options() -> Case:
    """Non-default lidar_range, success_radius, effort_weight, twr, rewards and a short
    max_episode_s (every episode ends truncated)."""
    c = Case()
    env = gym.make(
        ENV_ID,
        scenario="case1",
        lidar_rays=12,
        lidar_range=12.0,
        success_radius=3.0,
        effort_weight=0.05,
        max_episode_s=4.0,
        twr=2.5,
        success_reward=50.0,
        crash_penalty=20.0,
    )
    _run_env(c, env, 2000, _hover_noise_twr25, rng_seed=7, reset_seed=700)
    c.add("core", [env.unwrapped.core.max_steps, env.unwrapped.core.tf_max, env.unwrapped.core.tf_hover])
    return c


# --- batched envs ------------------------------------------------------------------------


def _run_vector(
    c: Case,
    venv: Any,
    steps: int,
    act: Callable[[np.ndarray, np.random.Generator], np.ndarray],
    rng_seed: int,
    reset_seed: int,
) -> None:
    _spaces(c, venv)
    rng = np.random.default_rng(rng_seed)
    obs, infos = venv.reset(seed=reset_seed)
    c.add("reset", [obs, infos])
    ended = 0
    total = 0.0
    for _ in range(steps):
        a = np.stack([act(o, rng) for o in obs]).astype(np.float32)
        c.add("actions", a)
        obs, rewards, terminated, truncated, infos = venv.step(a)
        c.add("obs", obs)
        c.add("rewards", np.asarray(rewards, dtype=np.float64))
        c.add("flags", [np.asarray(terminated), np.asarray(truncated)])
        c.add("info", infos)
        ended += int(np.count_nonzero(np.asarray(terminated) | np.asarray(truncated)))
        total += float(np.sum(rewards))
    c.scalar("episodes_ended", ended)
    c.scalar("return", total)
    c.scalar("final_distance_env0", infos["distance"][0])


def case_make_vec_case1_rotor() -> Case:
    c = Case()
    venv = gym.make_vec(
        ENV_ID, num_envs=8, vectorization_mode="vector_entry_point", scenario="case1", max_episode_s=1.0
    )
    _run_vector(c, venv, 300, _rotor_noise, rng_seed=8, reset_seed=800)
    return c


def case_make_vec_random_realism() -> Case:
    c = Case()
    venv = gym.make_vec(
        ENV_ID,
        num_envs=8,
        vectorization_mode="vector_entry_point",
        scenario="random",
        action_type="velocity",
        control_hz=10,
        lidar_rays=8,
        **REALISM,
    )
    _run_vector(c, venv, 300, _toward_target, rng_seed=9, reset_seed=900)
    for i in range(venv.num_envs):
        c.add("scenarios", venv.core.scenario(i).to_toml())
    return c


def case_sb3_make_vec_env() -> Case:
    from drone_buildings.sb3 import make_vec_env

    c = Case()
    venv = make_vec_env(n_envs=4, scenario="case2", action_type="attitude", control_hz=20, max_episode_s=3.0)
    _spaces(c, venv)
    rng = np.random.default_rng(10)
    c.add("seed", venv.seed(1000))
    obs = venv.reset()
    c.add("reset", obs)
    ended = 0
    total = 0.0
    for _ in range(300):
        a = np.stack([_attitude_noise(o, rng) for o in obs]).astype(np.float32)
        c.add("actions", a)
        obs, rewards, dones, infos = venv.step(a)
        c.add("obs", obs)
        c.add("rewards", np.asarray(rewards, dtype=np.float64))
        c.add("flags", np.asarray(dones))
        c.add("info", list(infos))
        ended += int(np.count_nonzero(dones))
        total += float(np.sum(rewards))
    c.scalar("episodes_ended", ended)
    c.scalar("return", total)
    return c


def case_snapshot_pickle() -> Case:
    """Snapshot bytes mid-episode (single env and batch), and a pickled copy stepped beside the
    original with the same actions. Equal snapshot bytes across builds, together with the
    round trip within a build, mean a new build reads the old build's pickles."""
    import pickle

    c = Case()
    env = gym.make(ENV_ID, scenario="random", action_type="velocity", control_hz=20, **REALISM)
    rng = np.random.default_rng(11)
    obs, _ = env.reset(seed=1100)
    for k in range(150):
        obs, _, te, tr, _ = env.step(_toward_target(obs, rng).astype(np.float32))
        if te or tr:  # a snapshot mid-episode: start the next one if this one ended
            obs, _ = env.reset(seed=1101 + k)
    c.add("snapshot", env.unwrapped.core.snapshot())
    copy = pickle.loads(pickle.dumps(env))
    same = True
    for _ in range(150):
        a = _toward_target(obs, rng).astype(np.float32)
        out = env.step(a)
        out_copy = copy.step(a)
        obs = out[0]
        c.add("original", list(out))
        c.add("copy", list(out_copy))
        same &= bool(
            np.array_equal(out[0], out_copy[0])
            and out[1:4] == out_copy[1:4]
            and out[4].keys() == out_copy[4].keys()
            and all(np.array_equal(out[4][k], out_copy[4][k]) for k in out[4])
        )
        if out[2] or out[3]:
            break
    c.scalar("copy_matches_original", same)

    # The batch's snapshot holds its thread count, whose default (0) is one per core: fixed
    # here, or the bytes would depend on the machine.
    venv = gym.make_vec(
        ENV_ID,
        num_envs=4,
        vectorization_mode="vector_entry_point",
        scenario="case2",
        max_episode_s=2.0,
        num_threads=2,
        **REALISM,
    )
    venv.reset(seed=1200)
    for _ in range(120):
        venv.step(np.stack([_rotor_noise(None, rng) for _ in range(4)]).astype(np.float32))
    c.add("vector_snapshot", venv.core.snapshot())
    vcopy = pickle.loads(pickle.dumps(venv))
    a = np.stack([_rotor_noise(None, rng) for _ in range(4)]).astype(np.float32)
    c.add("vector_copy_step", list(vcopy.step(a)))
    c.add("vector_step", list(venv.step(a)))
    c.scalar("snapshot_bytes", len(env.unwrapped.core.snapshot()))
    return c


# --- planners ----------------------------------------------------------------------------


def _plan_case(scenario: Scenario | str, algorithm: str) -> Case:
    c = Case()
    for seed in (0, 1):
        r = plan(scenario, algorithm, seed=seed)
        c.add("waypoints", r.waypoints)
        c.add("history", [r.history, r.history_evaluations])
        c.add("result", r)  # every field but seconds
        c.scalar(f"length_seed{seed}", r.length)
        c.scalar(f"evaluations_seed{seed}", r.evaluations)
    return c


def _plan_cases() -> dict[str, Callable[[], Case]]:
    out: dict[str, Callable[[], Case]] = {}
    for label, make in (
        ("case1", lambda: "case1"),
        ("case2", lambda: "case2"),
        ("random11", lambda: Scenario.random(seed=11)),
    ):
        for alg in ALGORITHMS:
            out[f"plan_{alg}_{label}"] = lambda make=make, alg=alg: _plan_case(make(), alg)
    return out


# --- the baseline policy through the env -------------------------------------------------


def _fly(c: Case, scenario: str, seed: int, **policy_kwargs: Any) -> None:
    env = gym.make(ENV_ID, scenario=scenario, **PlannerPidPolicy.env_kwargs)
    policy = PlannerPidPolicy(seed=seed, **policy_kwargs)
    obs, info = env.reset(seed=seed)
    c.add("reset", [obs, info])
    policy.reset(env)
    steps = 0
    total = 0.0
    while True:
        action, _ = policy.predict(obs)
        c.add("actions", action)
        obs, reward, terminated, truncated, info = env.step(action)
        c.add("obs", obs)
        c.add("rewards", float(reward))
        c.add("flags", [bool(terminated), bool(truncated)])
        c.add("info", info)
        steps += 1
        total += float(reward)
        if terminated or truncated:
            break
    metrics = policy.finish(obs, contact=info["collision"] is not None)
    c.add("metrics", metrics)
    c.add("log", policy.pilot.log())
    c.add("replans", policy.replans())
    if policy.plan is not None:
        c.add("waypoints", policy.plan.waypoints)
        c.scalar("plan_length", policy.plan.length)
    if policy.trajectory is not None:
        t = policy.trajectory
        c.add("trajectory", [t.duration, t.takeoff_duration, t.length, t.min_clearance, t.waypoints])
    c.scalar("steps", steps)
    c.scalar("return", total)
    c.scalar("success", info["is_success"])
    c.scalar("collision", info["collision"])
    c.scalar("final_distance", info["distance"])
    c.scalar("replans", len(policy.replans()))
    c.scalar("retunes", metrics["retunes"])


def case_policy_hybrid_case1_speed1() -> Case:
    c = Case()
    _fly(c, "case1", 0, algorithm="hybrid", speed=1.0)
    return c


def case_policy_hybrid_case1_speed3() -> Case:
    c = Case()
    _fly(c, "case1", 0, algorithm="hybrid", speed=3.0)
    return c


def case_policy_sensed_case2() -> Case:
    c = Case()
    _fly(c, "case2", 0, algorithm="hybrid", knowledge="sensed")
    return c


def case_policy_online_case1_speed3() -> Case:
    c = Case()
    _fly(c, "case1", 1, algorithm="cpso", speed=3.0, online_tuning=True)
    return c


# --- offline flight, tuning, trajectories, scenarios ------------------------------------


def case_trajectory_case2() -> Case:
    c = Case()
    sc = Scenario.builtin("case2")
    t = Trajectory(sc, plan(sc, "hybrid", seed=0).waypoints, speed=2.0)
    c.add("properties", [t.duration, t.takeoff_duration, t.length, t.speed, t.min_clearance, t.waypoints])
    c.add("samples", [t.sample(x) for x in np.linspace(0.0, t.duration, 23)])
    c.add("points", t.points(0.5))
    c.add("equations", t.equations())
    c.scalar("duration", t.duration)
    c.scalar("length", t.length)
    return c


def case_simulate_flight_case1() -> Case:
    c = Case()
    sc = Scenario.builtin("case1")
    t = Trajectory(sc, plan(sc, "hybrid", seed=0).waypoints, speed=1.0)
    metrics, log = _core.simulate_flight(sc, t)
    c.add("metrics", metrics)
    c.add("log", log)
    c.scalar("steps", metrics["steps"])
    c.scalar("final_distance", metrics["final_distance"])
    c.scalar("reached_target", metrics["reached_target"])
    t3 = Trajectory(sc, plan(sc, "visibility").waypoints, speed=3.0)
    metrics, log = _core.simulate_flight(sc, t3, online=True, seed=2, settle=2.0)
    c.add("metrics_online", metrics)
    c.add("log_online", log)
    c.scalar("online_retunes", metrics["retunes"])
    c.scalar("online_final_distance", metrics["final_distance"])
    return c


def case_tune_pid_case2() -> Case:
    c = Case()
    sc = Scenario.builtin("case2")
    t = Trajectory(sc, plan(sc, "visibility").waypoints, speed=2.0)
    tuned = tune_pid(sc, t, seed=3, iterations=4, population=6, window=(0.0, 40.0))
    c.add("tuned", tuned)
    c.add("defaults", [_core.hand_set_gains(), _core.gain_bounds()])
    metrics, log = _core.simulate_flight(sc, t, dict(tuned.gains))
    c.add("metrics", metrics)
    c.add("log", log)
    c.scalar("cost", tuned.cost)
    c.scalar("hand_set_cost", tuned.hand_set_cost)
    c.scalar("evaluations", tuned.evaluations)
    c.scalar("final_distance", metrics["final_distance"])
    return c


def case_scenarios() -> Case:
    c = Case()
    scs = [Scenario.builtin(n) for n in ("case1", "case2")]
    scs += [Scenario.random(seed=s) for s in (0, 1, 7, 42)]
    scs.append(Scenario.random(seed=5, size_x=240.0, size_y=150.0, density=0.5, height_min=8.0, ceiling=15.0))
    for sc in scs:
        text = sc.to_toml()
        c.add("toml", text)
        c.add("arrays", [sc.buildings, sc.start, sc.target, sc.bounds])
        c.add("numbers", [sc.name, len(sc), sc.cruise_altitude, sc.straight_line])
        c.add("optimal", [sc.optimal_length(2.0), sc.optimal_path(2.0)])
        c.add("roundtrip", Scenario.from_toml(text) == sc)
        c.scalar(f"{sc.name}:optimal_length", sc.optimal_length(2.0))
    return c


CASES: dict[str, Callable[[], Case]] = {
    "env_case1_rotor_100hz": case_env_case1_rotor_100hz,
    "env_case2_attitude_20hz": case_env_case2_attitude_20hz,
    "env_random_velocity_10hz_8rays": case_env_random_velocity_10hz_8rays,
    "env_realism_velocity": case_env_realism_velocity,
    "env_realism_rotor": case_env_realism_rotor,
    "env_no_lidar": case_env_no_lidar,
    "env_options": case_env_options,
    "make_vec_case1_rotor": case_make_vec_case1_rotor,
    "make_vec_random_realism": case_make_vec_random_realism,
    "sb3_make_vec_env": case_sb3_make_vec_env,
    "snapshot_pickle": case_snapshot_pickle,
    **_plan_cases(),
    "policy_hybrid_case1_speed1": case_policy_hybrid_case1_speed1,
    "policy_hybrid_case1_speed3": case_policy_hybrid_case1_speed3,
    "policy_sensed_case2": case_policy_sensed_case2,
    "policy_online_case1_speed3": case_policy_online_case1_speed3,
    "trajectory_case2": case_trajectory_case2,
    "simulate_flight_case1": case_simulate_flight_case1,
    "tune_pid_case2": case_tune_pid_case2,
    "scenarios": case_scenarios,
}

# Cases that need an optional package (the test skips them when it is missing).
REQUIRES: dict[str, str] = {"sb3_make_vec_env": "stable_baselines3"}


def run_case(name: str) -> dict[str, Any]:
    """The digests and scalars of case ``name``."""
    return CASES[name]().result()


def record_all() -> dict[str, Any]:
    """Every case's digests and scalars, keyed by case name."""
    return {"format": FORMAT, "cases": {name: run_case(name) for name in CASES}}


def dumps(data: dict[str, Any]) -> str:
    """JSON with sorted keys: one block per case, its fields and scalars on a line each."""
    line = lambda v: json.dumps(v, sort_keys=True)  # noqa: E731
    out = ["{", f' "format": {line(data["format"])},', ' "cases": {']
    names = sorted(data["cases"])
    for i, name in enumerate(names):
        case = data["cases"][name]
        out.append(f"  {line(name)}: {{")
        out.append(",\n".join(f"   {line(k)}: {line(case[k])}" for k in sorted(case)))
        out.append("  }" + ("," if i + 1 < len(names) else ""))
    out += [" }", "}", ""]
    text = "\n".join(out)
    assert json.loads(text) == data
    return text


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else EPISODES_JSON
    print(f"recording with {drone_buildings.__file__}", file=sys.stderr)
    out.write_text(dumps(record_all()))
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
