"""The paper's baseline as a policy: plan with a metaheuristic, turn the plan into a flyable
trajectory, and fly it with six PID loops (gains hand-set, or tuned by chaotic PSO offline
or online), acting through ``DroneBuildings-v0`` exactly as an agent does.

``PlannerPidPolicy.predict`` has stable-baselines3's signature, so one evaluation loop runs
the baseline and trained agents alike; at its simplest::

    env = gym.make("DroneBuildings-v0", scenario="case1")
    policy = PlannerPidPolicy(algorithm="hybrid", speed=1.0)
    obs, info = env.reset(seed=0)
    policy.reset(env)
    while True:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break

``fly_episode(env, policy, seed)`` is that loop as the package flies it everywhere (the
commands, the evaluation harness, the docs' scripts), returning the flight's metrics and log.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from drone_buildings._core import (
    ConfigError,
    PidPilot,
    Pilot,
    PlanningError,
    ResetNeeded,
    Scenario,
    SensedPilot,
    Trajectory,
    baseline_kinds,
    gain_bounds,
    hand_set_gains,
)
from drone_buildings._core import tune_pid as _tune_pid
from drone_buildings.env import observation_slice

# The package's one episode loop, which flies this policy as it flies any other; named here too
# because the tests and the docs' scripts import it from this module.
from drone_buildings.loop import fly_episode
from drone_buildings.planning import PLAN_DEFAULTS, PlanResult, plan

__all__ = [
    "BASELINE_KINDS",
    "CoreBaseline",
    "PlannerPidPolicy",
    "TunedGains",
    "Trajectory",
    "fly_episode",
    "gain_bounds",
    "hand_set_gains",
    "tune_pid",
]

#: Every baseline of the core's table (``_core.baseline_kinds()``), by name: its ``help`` and
#: ``options`` (each ``name``, ``default``, ``help``). ``CoreBaseline`` flies any of them, and
#: the harness takes each as ``baseline:<name>[:key=value,...]``.
BASELINE_KINDS: dict[str, dict[str, Any]] = {k["name"]: k for k in baseline_kinds()}


def check_baseline(kind: str, options: Mapping[str, Any]) -> None:
    """``ConfigError`` naming what is allowed when ``kind`` is not a baseline of the core's
    table or an option is not one of its options (their values are checked when it is built)."""
    if kind not in BASELINE_KINDS:
        raise ConfigError(f"unknown baseline {kind!r}; allowed: {', '.join(BASELINE_KINDS)}")
    names = [o["name"] for o in BASELINE_KINDS[kind]["options"]]
    for k in options:
        if k not in names:
            raise ConfigError(f"unknown option {k!r} of baseline {kind!r}; allowed: {', '.join(names)}")


#: The sensed kind's option defaults, which ``PlannerPidPolicy(knowledge="sensed")`` shares.
_SENSED_DEFAULTS: dict[str, Any] = {o["name"]: o["default"] for o in BASELINE_KINDS["sensed"]["options"]}


class CoreBaseline:
    """Any baseline of the core's table (``BASELINE_KINDS``: ``"pid"``, the paper's method on
    the whole map; ``"sensed"``, the same knowing only what its lidar has seen), flown through
    the env as an agent is, with stable-baselines3's ``predict``. ``reset(env)`` after each
    ``env.reset``; the first ``predict`` builds the pilot from the env (``Pilot.build``: its
    first observation, scenario, configuration and episode realism; the GIL released while the
    full baseline plans), told the env's observation noise and, with wind or drag, running its
    disturbance observer. ``options`` are the kind's (``BASELINE_KINDS[kind]["options"]``).

    With the same options, ``CoreBaseline("pid", algorithm=a, speed=v, seed=s)`` flies exactly
    as ``PlannerPidPolicy(a, v, seed=s)`` and ``CoreBaseline("sensed", ...)`` as
    ``PlannerPidPolicy(..., knowledge="sensed")``, action for action (tests/test_baselines.py):
    this is the contract's door, the policy class the paper pipeline's (its plan, trajectory and
    gain tuning open to inspection)."""

    env_kwargs: dict[str, Any] = {"action_type": "rotor", "control_hz": 100, "observation": "state"}

    def __init__(self, kind: str, **options: Any) -> None:
        check_baseline(kind, options)
        self.kind = kind
        self.options = dict(options)
        self.name = f"baseline:{kind}"
        self.pilot: Pilot | None = None
        self._core: Any = None
        self._reference: np.ndarray | None = None

    def reset(self, env: gym.Env) -> None:
        """Binds the policy to ``env``'s new episode (call after ``env.reset``); the pilot is
        built on the first ``predict``."""
        core = getattr(env.unwrapped, "core", None)
        if core is None:
            raise ConfigError(f"baseline {self.kind!r} needs a DroneBuildings-v0 env")
        self._core = core
        self.pilot = None
        self._reference = None

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """The rotor action for ``observation``, as stable-baselines3's ``predict``."""
        if self._core is None:
            raise ResetNeeded("call policy.reset(env) after env.reset() before predict()")
        obs = np.asarray(observation, dtype=np.float32)
        batched = obs.ndim == 2
        if batched and obs.shape[0] != 1:
            raise ConfigError(f"a baseline flies one env; got a batch of {obs.shape[0]} observations")
        flat = np.ascontiguousarray(obs[0] if batched else obs)
        if self.pilot is None:
            self.pilot = Pilot.build(self.kind, self._core, **self.options)
        self._reference = self.pilot.reference()[0]
        a = self.pilot.act(flat)
        return (a[None, :] if batched else a), state

    def reference(self) -> np.ndarray | None:
        """The reference position (m) the last ``predict`` tracked (for a sensed pilot, the one
        it held before that step's replan, if any); ``None`` before the first."""
        return self._reference

    def tracking_error(self) -> float | None:
        """Largest tracking error after take-off so far, m, as the pilot sees it."""
        return None if self.pilot is None else self.pilot.tracking_error

    def finish(self, observation: np.ndarray, contact: bool) -> dict[str, Any]:
        """Records the final observation; returns the flight's metrics."""
        if self.pilot is None:
            raise ResetNeeded("call policy.reset(env) and predict first")
        return dict(self.pilot.finish(np.ascontiguousarray(np.asarray(observation, np.float32)), contact))

    def log(self) -> dict[str, np.ndarray]:
        """The pilot's per-step log (empty with ``record=False``)."""
        if self.pilot is None:
            raise ResetNeeded("call policy.reset(env) and predict first")
        return self.pilot.log()

    def __getstate__(self) -> dict[str, Any]:
        # pickled to the harness's workers before an episode: the kind and options
        return {"kind": self.kind, "options": self.options, "name": self.name}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["kind"], **state["options"])


@dataclass(frozen=True)
class TunedGains(Mapping[str, float]):
    """The 18 named PID gains chaotic PSO found (a mapping ``name -> value``), with the
    tracking mean-squared error they reach (``cost``, m^2), the hand-set gains' error on the
    same simulation (``hand_set_cost``), the best cost per iteration and the evaluations."""

    gains: Mapping[str, float]
    cost: float
    hand_set_cost: float
    history: tuple[float, ...]
    evaluations: int

    def __getitem__(self, key: str) -> float:
        return self.gains[key]

    def __iter__(self):
        return iter(self.gains)

    def __len__(self) -> int:
        return len(self.gains)


def tune_pid(
    scenario: Scenario,
    trajectory: Trajectory,
    seed: int = 0,
    iterations: int = 10,
    population: int = 12,
    window: tuple[float, float] | None = None,
    twr: float = 2.0,
) -> TunedGains:
    """Chaotic PSO over the 18 gains within the paper's Table 6 ranges; fitness is the tracking
    mean-squared error of a closed-loop simulation of ``trajectory`` (over ``window`` seconds
    if given). Deterministic for a seed."""
    r = _tune_pid(scenario, trajectory, seed=seed, iterations=iterations, population=population, window=window, twr=twr)
    return TunedGains(dict(r["gains"]), r["cost"], r["hand_set_cost"], tuple(r["history"]), r["evaluations"])


class PlannerPidPolicy:
    """Planner + six-PID baseline (the paper's section 3).

    ``reset(env)`` plans for the env's scenario with ``algorithm`` (``cpso``, ``firefly``,
    ``bees``, ``hybrid`` or ``visibility``), builds the trajectory at ``speed`` m/s, optionally
    tunes the gains offline (``tune=True``), and starts the pilot; ``predict(obs)`` returns
    the rotor action. Acts with ``action_type="rotor"`` at 100 Hz (``env_kwargs``).
    ``online_tuning=True`` re-tunes the gains during flight over a receding horizon.

    ``knowledge="full"`` (the default) plans on the whole map. ``knowledge="sensed"`` knows no
    building at the start: it reads nothing but the observation (state, target offset, lidar)
    and the env's sensor settings (``lidar_rays``, ``lidar_range``), keeps a ``SeenMap`` of the
    lidar hits, plans toward the target treating unseen space as free, and replans with
    ``algorithm`` whenever the trajectory ahead (``lookahead`` m) meets a newly seen obstacle,
    through a transition continuous in position, velocity and acceleration (or, if that is not
    clear, by braking to rest along the current path first). The flight volume ``bounds`` and
    the cruise altitude are mission knowledge given up front: ``bounds`` defaults to the env's
    flight volume (what the egocentric observation's bounds slice gives an agent; before
    ``reset`` the paper city's ``(0, 0, 0)`` .. ``(360, 200, 12)``) and the cruise
    altitude to the target's altitude (both paper cases and the cities fly at the target's
    altitude). Offline tuning (``tune=True``) needs the whole trajectory up front and is not
    available with ``knowledge="sensed"``; neither is ``online_tuning``.

    State estimation (``knowledge="full"``): ``obs_noise`` (a dict of ``position`` m,
    ``velocity`` m/s, ``attitude`` rad, ``rates`` rad/s deviations) tunes a Kalman filter between
    the observation and the PID loops; with ``obs_noise=None`` ``reset(env)`` reads the env's own
    ``obs_noise`` setting. ``disturbance_observer`` adds a disturbance acceleration per axis to
    the filter and feeds it forward into the position loops; ``None`` (the default) turns it on
    when the env has wind, gusts or drag configured, and the filter's model then knows the env's
    linear drag coefficient (not the wind). With no noise and no observer the observation goes
    to the loops untouched, so noiseless, windless flights are unchanged. ``estimator`` holds
    the settings the last ``reset`` chose.
    """

    env_kwargs: dict[str, Any] = {"action_type": "rotor", "control_hz": 100, "observation": "state"}

    def __init__(
        self,
        algorithm: str = "hybrid",
        speed: float = 1.0,
        online_tuning: bool = False,
        seed: int = 0,
        *,
        tune: bool = False,
        gains: Mapping[str, float] | None = None,
        clearance: float = PLAN_DEFAULTS["clearance"],
        iterations: int = PLAN_DEFAULTS["iterations"],
        population: int = PLAN_DEFAULTS["population"],
        record: bool = True,
        knowledge: str = "full",
        bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None,
        lookahead: float = _SENSED_DEFAULTS["lookahead"],
        obs_noise: Mapping[str, float] | None = None,
        disturbance_observer: bool | None = None,
    ):
        if not (isinstance(speed, (int, float)) and np.isfinite(speed) and 0 < speed <= 20):
            raise ConfigError(f"speed = {speed!r} must be in (0, 20] m/s")
        self.algorithm = algorithm
        self.speed = float(speed)
        self.online_tuning = bool(online_tuning)
        self.seed = int(seed)
        self.tune = bool(tune)
        self.gains = dict(gains) if gains is not None else None
        self.clearance = float(clearance)
        self.iterations = int(iterations)
        self.population = int(population)
        self.record = bool(record)
        if knowledge not in ("full", "sensed"):
            raise ConfigError(f"knowledge = {knowledge!r} must be 'full' or 'sensed'")
        self.knowledge = knowledge
        if knowledge == "sensed" and (self.tune or self.online_tuning):
            raise ConfigError(
                "knowledge='sensed' flies without the map up front: tune and online_tuning are not available"
            )
        self.bounds = None if bounds is None else (tuple(map(float, bounds[0])), tuple(map(float, bounds[1])))
        self.lookahead = float(lookahead)
        self.obs_noise = None if obs_noise is None else {k: float(v) for k, v in obs_noise.items()}
        self.disturbance_observer = None if disturbance_observer is None else bool(disturbance_observer)
        self.estimator: dict[str, Any] = {}
        self.plan: PlanResult | None = None
        self.trajectory: Trajectory | None = None
        self.tuned: TunedGains | None = None
        self.pilot: PidPilot | SensedPilot | None = None
        self.name = f"planner-pid:{algorithm}" if knowledge == "full" else f"planner-pid-sensed:{algorithm}"
        self._sensed_pending = False

    def reset(self, env: gym.Env) -> None:
        """Plans and builds the trajectory for ``env``'s current scenario (call after
        ``env.reset``)."""
        u = env.unwrapped
        core = getattr(u, "core", None)
        if core is None:
            raise ConfigError("PlannerPidPolicy needs a DroneBuildings-v0 env")
        if core.action_type != "rotor" or core.control_hz != 100:
            raise ConfigError(
                f"PlannerPidPolicy acts with action_type='rotor' at control_hz=100; the env has "
                f"action_type={core.action_type!r}, control_hz={core.control_hz}"
            )
        if self.knowledge == "sensed":
            self._reset_sensed(core)
            # the flight volume is mission knowledge, as the egocentric observation's bounds
            # slice gives it to an agent: the env's own unless given (its bounds only, never the
            # buildings; an env that hides its scenario leaves the paper city's)
            scen = getattr(u, "scenario", None)
            if scen is not None:
                b = np.asarray(scen.bounds, np.float64)
                self._sensed_env["bounds"] = (tuple(b[:3]), tuple(b[3:]))
            return
        scenario = u.scenario
        self.plan = plan(
            scenario,
            self.algorithm,
            seed=self.seed,
            iterations=self.iterations,
            population=self.population,
            clearance=self.clearance,
        )
        if not self.plan.collision_free:
            raise PlanningError(f"{self.algorithm} found no collision-free path on {scenario.name}")
        self.trajectory = Trajectory(scenario, self.plan.waypoints, speed=self.speed)
        twr = core.tf_max / core.tf_hover
        gains = self.gains
        if self.tune:
            self.tuned = tune_pid(scenario, self.trajectory, seed=self.seed, twr=twr)
            gains = dict(self.tuned.gains)
        self.estimator = self._estimator_settings(core)
        self.pilot = PidPilot(
            self.trajectory,
            gains,
            online=self.online_tuning,
            seed=self.seed,
            twr=twr,
            record=self.record,
            **self.estimator,
        )
        if hasattr(u, "set_planned_path"):
            u.set_planned_path(self.plan.waypoints)

    def _estimator_settings(self, core: Any) -> dict[str, Any]:
        # What the pilot's estimator is told: the noise the user gave, else the env's own
        # obs_noise; the disturbance observer as the user said, else on when the env has wind,
        # gusts or drag configured, its model then knowing the env's linear drag coefficient.
        realism = core.realism
        noise = (
            self.obs_noise
            if self.obs_noise is not None
            else {k: v for k, v in realism["obs_noise"].items() if k in ("position", "velocity", "attitude", "rates")}
        )
        windy = any(w != 0.0 for w in realism["wind"]) or realism["gust"] > 0.0 or realism["drag_linear"] > 0.0
        dob = windy if self.disturbance_observer is None else self.disturbance_observer
        return {"obs_noise": noise, "disturbance_observer": dob, "drag": realism["drag_linear"] if dob else 0.0}

    def _reset_sensed(self, core: Any) -> None:
        # The pilot is built from the first observation (in predict): nothing here reads the map.
        self._sensed_env = {
            "lidar_rays": int(core.lidar_rays),
            "lidar_range": float(core.lidar_range),
            "twr": float(core.tf_max / core.tf_hover),
        }
        self.estimator = self._estimator_settings(core)
        self.pilot = None
        self.plan = None
        self.trajectory = None
        self._sensed_pending = True

    def _start_sensed(self, obs: np.ndarray) -> None:
        position, offset = observation_slice("position"), observation_slice("target_offset")
        target = obs[position].astype(np.float64) + obs[offset].astype(np.float64)
        e = self._sensed_env
        lo, hi = self.bounds if self.bounds is not None else e.get("bounds", ((0.0, 0.0, 0.0), (360.0, 200.0, 12.0)))
        self.pilot = SensedPilot(
            obs,
            self.algorithm,
            speed=self.speed,
            gains=self.gains,
            seed=self.seed,
            twr=e["twr"],
            lidar_rays=e["lidar_rays"],
            lidar_range=e["lidar_range"],
            bounds_min=list(lo),
            bounds_max=list(hi),
            cruise_altitude=float(target[2]),
            clearance=self.clearance,
            iterations=self.iterations,
            population=self.population,
            lookahead=self.lookahead,
            record=self.record,
            **self.estimator,
        )
        self._sensed_pending = False

    def replans(self) -> list[dict[str, Any]]:
        """Every plan of a ``knowledge="sensed"`` flight so far (the first included): ``t``,
        ``cpu_s`` (thread CPU time), ``wall_s``, ``plan_s``, ``clearance``, ``obstacles``,
        ``waypoints``, ``ok``; empty for ``knowledge="full"``."""
        return list(self.pilot.replans()) if isinstance(self.pilot, SensedPilot) else []

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """The rotor action for ``observation``, as stable-baselines3's ``predict``."""
        if self.pilot is None and not getattr(self, "_sensed_pending", False):
            raise ResetNeeded("call policy.reset(env) after env.reset() before predict()")
        obs = np.asarray(observation, dtype=np.float32)
        if self.pilot is None:
            self._start_sensed(np.ascontiguousarray(obs.reshape(-1) if obs.ndim == 2 and obs.shape[0] == 1 else obs))
        assert self.pilot is not None
        if obs.ndim == 2:
            if obs.shape[0] != 1:
                raise ConfigError(f"PlannerPidPolicy flies one env; got a batch of {obs.shape[0]} observations")
            return self._act(np.ascontiguousarray(obs[0]))[None, :], state
        return self._act(np.ascontiguousarray(obs)), state

    def _act(self, obs: np.ndarray) -> np.ndarray:
        assert self.pilot is not None
        if isinstance(self.pilot, SensedPilot):
            idle = self.pilot.settling  # sitting on the ground for its filter: tracking nothing yet
            a = self.pilot.act(obs)
            self._reference = None if idle else self.pilot.last_reference()[0]
            return a
        assert self.trajectory is not None
        self._reference = self.trajectory.sample(self.pilot.time)[0]
        return self.pilot.act(obs)

    def reference(self) -> np.ndarray | None:
        """Where the last ``predict`` aimed the drone: the reference position (m) its
        controller tracked at that observation's time; ``None`` before the first. The
        evaluation harness measures the tracking error against it on the env's true state."""
        return getattr(self, "_reference", None)

    def tracking_error(self) -> float | None:
        """Largest 3-D tracking error after take-off so far, m, as the pilot sees it (on the
        observation or its estimate; the harness measures the true one, ``reference``)."""
        return None if self.pilot is None else self.pilot.tracking_error

    def finish(self, observation: np.ndarray, contact: bool) -> dict[str, Any]:
        """Records the final observation; returns the flight's metrics."""
        if self.pilot is None:
            raise ResetNeeded("call policy.reset(env) first")
        return dict(self.pilot.finish(np.ascontiguousarray(np.asarray(observation, np.float32)), contact))

    def log(self) -> dict[str, np.ndarray]:
        """The pilot's log of the flight so far, one row per step (time, desired and flown
        position, velocity and attitude, rotor commands, speed, saturation; empty with
        ``record=False``): what ``plots.flight_figures`` draws."""
        if self.pilot is None:
            raise ResetNeeded("call policy.reset(env) first")
        return self.pilot.log()
