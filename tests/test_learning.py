"""What the env offers an agent that learns (docs/learning.md): the egocentric observation and
its seen-map patch, the velocity frames, tasks (start, target distance, reset options,
set_task), the reward options (path progress, time cost, clearance, stall), city parameters,
the curriculum helper, and the errors for bad settings. Each checked against something
independent: the state observation, the exact shortest path, the scenario's geometry."""

from __future__ import annotations

import copy
import math
import pickle

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ConfigError, Scenario
from drone_buildings.curriculum import Curriculum

EGO = dict(observation="egocentric", action_type="velocity", control_hz=10, lidar_rays=16)


def _rollout(env, seed, steps, rng_seed=0, options=None):
    rng = np.random.default_rng(rng_seed)
    obs, info = env.reset(seed=seed, options=options)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        step = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def _side_distance(p, d, sides) -> float:
    """Distance from p along the unit direction d to the rectangle's side, by sampling the
    exits of the four side lines (independent of the Rust slab form)."""
    x0, y0, x1, y1 = sides
    if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
        return 0.0
    ts = []
    for axis, lo, hi in ((0, x0, x1), (1, y0, y1)):
        for wall in (lo, hi):
            if abs(d[axis]) > 1e-12:
                t = (wall - p[axis]) / d[axis]
                q = p + t * d
                other = 1 - axis
                if t >= 0 and sides[other] - 1e-9 <= q[other] <= sides[other + 2] + 1e-9:
                    ts.append(t)
    return min(ts)


def _ego_from_state(s: np.ndarray, rays: int, ceiling: float, sides=None, range_m: float = 20.0) -> np.ndarray:
    """The egocentric vector computed here from a state-layout observation."""
    pos, off, vel, att, rates = s[0:3], s[3:6], s[6:9], s[9:12], s[12:15]
    c, n = math.cos(att[2]), math.sin(att[2])
    rot = lambda v: np.array([c * v[0] + n * v[1], -n * v[0] + c * v[1]])  # noqa: E731
    d = float(np.linalg.norm(off.astype(np.float64)))
    fx, fy = rot(off.astype(np.float64))
    vx, vy = rot(vel.astype(np.float64))
    e = [
        fx / d,
        fy / d,
        off[2] / d,
        math.log1p(d) / 6,
        vx / 5,
        vy / 5,
        vel[2] / 5,
        att[0] / math.pi,
        att[1] / math.pi,
        n,
        c,
        rates[0] / 5,
        rates[1] / 5,
        rates[2] / 5,
        pos[2] / ceiling,
    ]
    out = [np.array(e), s[15 : 15 + rays]]
    if sides is not None:
        p = pos[:2].astype(np.float64)
        dirs = [(c, n), (-n, c), (-c, -n), (n, -c)]  # forward, left, back, right
        out.append(np.array([min(1.0, _side_distance(p, np.array(d), sides) / range_m) for d in dirs]))
    return np.concatenate(out)


@pytest.mark.parametrize("scenario", ["case1", "random"])
def test_egocentric_is_the_state_observation_in_the_heading_frame(scenario):
    kw = dict(EGO, velocity_frame="body")
    a = gym.make("DroneBuildings-v0", scenario=scenario, **kw)
    b = gym.make("DroneBuildings-v0", scenario=scenario, **{**kw, "observation": "state"})
    ra, rb = _rollout(a, 5, 200), _rollout(b, 5, 200)
    assert len(ra) == len(rb) > 20
    ceiling = a.unwrapped.scenario.bounds[5] if hasattr(a.unwrapped.scenario, "bounds") else None
    bounds = np.asarray(a.unwrapped.scenario.bounds, dtype=np.float64)
    ceiling, sides = float(bounds[5]), (bounds[0], bounds[1], bounds[3], bounds[4])
    range_m = a.unwrapped.core.lidar_range
    for (oa, r1, *_), (ob, r2, *_) in zip(ra, rb):
        assert r1 == r2  # same episode, only the observation differs
        assert a.observation_space.contains(oa)
        np.testing.assert_allclose(oa, _ego_from_state(ob, 16, ceiling, sides, range_m), rtol=1e-5, atol=1e-5)
        assert abs(np.linalg.norm(oa[0:3]) - 1) < 1e-5  # a unit vector to the target
    layout = a.unwrapped.core.observation_layout()
    assert list(layout) == [
        "target_direction",
        "target_distance",
        "velocity",
        "attitude",
        "rates",
        "altitude",
        "ranges",
        "bounds",
    ]
    assert "position" not in layout
    low, high = a.unwrapped.core.observation_bounds()
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(np.abs(high) <= 200)


def test_default_observation_and_baselines_read_the_state_layout():
    env = gym.make("DroneBuildings-v0")
    assert "position" in env.unwrapped.core.observation_layout()
    assert db.PlannerPidPolicy("hybrid").env_kwargs["observation"] == "state"


def test_seen_patch_marks_only_seen_buildings():
    env = gym.make("DroneBuildings-v0", scenario="case1", seen_patch=11, **EGO, velocity_frame="yaw_hold")
    s = env.unwrapped.scenario
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.core.observation_layout()
    sl = layout["seen_patch"]
    assert sl["stop"] - sl["start"] == 121 and sl["stop"] + 4 == env.observation_space.shape[0]  # then the bounds
    seen_any = False
    for _ in range(120):
        obs, _, te, tr, _ = env.step(np.array([0.6, 0.4, 0.3, 0.0], np.float32))
        st = env.unwrapped.core.state()
        patch = obs[sl["start"] : sl["stop"]].reshape(11, 11)
        yaw = st[8]
        c, n = math.cos(yaw), math.sin(yaw)
        for r in range(11):
            for k in range(11):
                if patch[r, k] != 1.0:
                    continue
                seen_any = True
                f, lat = (r - 5) * 2.0, (k - 5) * 2.0
                x, y = st[0] + c * f - n * lat, st[1] + n * f + c * lat
                # an occupied patch cell lies within a patch cell (plus a map cell) of a building or the bounds
                near = any(b[0] - 3 <= x <= b[2] + 3 and b[1] - 3 <= y <= b[3] + 3 for b in s.buildings)
                out = not (3 <= x <= 357 and 3 <= y <= 197)
                assert near or out, (x, y)
        if te or tr:
            break
    assert seen_any


def test_velocity_frames():
    # yaw_hold: the yaw rate command is ignored and the heading stays
    env = gym.make("DroneBuildings-v0", scenario="case1", **{**EGO, "observation": "state"}, velocity_frame="yaw_hold")
    env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(np.array([0, 0, 0.5, 1.0], np.float32))
    assert abs(obs[11]) < 1e-3
    # body: after turning, a forward command flies along the heading
    env = gym.make("DroneBuildings-v0", scenario="random", **{**EGO, "observation": "state"}, velocity_frame="body")
    env.reset(seed=1)
    for _ in range(20):
        obs, *_ = env.step(np.array([0, 0, 0.5, 0.8], np.float32))
    for _ in range(25):
        obs, *_ = env.step(np.array([0.5, 0, 0, 0], np.float32))
    yaw, v = obs[11], obs[6:8]
    assert abs(yaw) > 0.5
    assert np.dot(v / np.linalg.norm(v), [math.cos(yaw), math.sin(yaw)]) > 0.95
    with pytest.raises(ConfigError, match="velocity_frame"):
        gym.make("DroneBuildings-v0", velocity_frame="body")  # rotor actions


@pytest.mark.parametrize("scenario", ["case1", "case2", "random"])
def test_target_distance_lies_on_the_exact_shortest_path(scenario):
    env = gym.make("DroneBuildings-v0", scenario=scenario, target_distance=(20, 80), start="air")
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        s = env.unwrapped.scenario
        d = s.optimal_length(2.0)  # the shortest path to a point on the shortest path is its prefix
        assert 20 - 1e-6 <= d <= 80 + 1e-6, d
        assert obs[2] == pytest.approx(s.cruise_altitude)  # in the air
    # a fixed distance
    obs, _ = env.reset(seed=0, options={"target_distance": 50.0})
    assert env.unwrapped.scenario.optimal_length(2.0) == pytest.approx(50.0, abs=1e-6)


def test_reset_options_apply_once_and_set_task_persists():
    env = gym.make("DroneBuildings-v0", scenario="case1")
    full = Scenario.builtin("case1").target
    env.reset(seed=0, options={"target_distance": 40, "start": "air"})
    assert tuple(env.unwrapped.scenario.target) != tuple(full)
    env.reset(seed=0)
    assert tuple(env.unwrapped.scenario.target) == tuple(full)
    env.unwrapped.set_task(target_distance=(30, 60))
    assert env.unwrapped.task == {"start": "ground", "target_distance": (30.0, 60.0)}
    env.reset(seed=3)
    assert 30 - 1e-6 <= env.unwrapped.scenario.optimal_length(2.0) <= 60 + 1e-6


def test_bad_task_settings_raise_and_leave_the_env_as_it_was():
    env = gym.make("DroneBuildings-v0", scenario="case1", **EGO)
    twin = gym.make("DroneBuildings-v0", scenario="case1", **EGO)
    env.reset(seed=2)
    twin.reset(seed=2)
    a = np.array([0.2, 0.1, 0.3, 0], np.float32)
    env.step(a)
    twin.step(a)
    bad = [
        ({"target_distance": 1000}, "beyond the shortest path"),
        ({"target_distance": -5}, "target_distance"),
        ({"target_distance": (50, 10)}, "target_distance"),
        ({"start": "space"}, "ground"),
        ({"start": 3}, "start"),
        ({"speed": 3}, "allowed: start, target_distance"),
        ([("start", "air")], "must be a dict"),
        ("air", "must be a dict"),
    ]
    for opts, msg in bad:
        with pytest.raises(ConfigError, match=msg):
            env.reset(seed=9, options=opts)
        with pytest.raises(ConfigError):
            env.unwrapped.set_task(**opts) if isinstance(opts, dict) else env.unwrapped.set_task(x=opts)
    # the episode goes on exactly as the twin's
    for _ in range(5):
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = twin.step(a)
        assert r1 == r2 and np.array_equal(o1, o2)
    for kwargs, msg in [
        (dict(observation="ego"), 'allowed: "state" or "egocentric"'),
        (dict(target_distance=400.0), "beyond the shortest path"),
        (dict(seen_patch=5), "egocentric"),
        (dict(city={"walls": 0.5}), "random"),
        (dict(scenario="random", city={"wall": 0.5}), "allowed: size_x"),
        (dict(scenario="random", city={"walls": 2}), "walls"),
        (dict(stall_s=0), "stall_s"),
    ]:
        with pytest.raises(ConfigError, match=msg):
            gym.make("DroneBuildings-v0", **kwargs)


def test_path_progress_and_reward_terms():
    base = dict(scenario="case1", effort_weight=0.0)
    env = gym.make("DroneBuildings-v0", **base, progress="path")
    env.reset(seed=0)
    core = env.unwrapped.core
    s = env.unwrapped.scenario
    radius = 0.35  # the drone's radius (GEODESIC_CLEARANCE_M)
    dz = s.target[2] - s.start[2]
    assert core.progress_distance() == pytest.approx(math.hypot(s.optimal_length(radius), dz), rel=1e-9)
    # the progress rewards telescope: their sum is the drop of the path distance
    d0, total = core.progress_distance(), 0.0
    for _ in range(300):
        _, r, te, tr, _ = env.step(np.array([0.02, 0.02, 0.02, 0.02], np.float32))
        total += r
        if te or tr:
            break
    assert total == pytest.approx(d0 - core.progress_distance(), abs=1e-9)
    # time cost: exactly time_cost * dt less per step; clearance: never more
    a = gym.make("DroneBuildings-v0", **base)
    b = gym.make("DroneBuildings-v0", **base, time_cost=0.5, clearance_weight=1.0)
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(50):
        act = np.array([0.05, 0.05, 0.05, 0.05], np.float32)
        ra, rb = a.step(act)[1], b.step(act)[1]
        assert rb <= ra - 0.5 * 0.01 + 1e-12


def test_stall_ends_an_episode():
    env = gym.make(
        "DroneBuildings-v0", scenario="case1", action_type="velocity", control_hz=10, stall_s=3.0, start="air"
    )
    env.reset(seed=0)
    for k in range(100):  # noqa: B007 (read after the loop)
        _, r, te, tr, info = env.step(np.zeros(4, np.float32))  # hovering makes no progress
        if te or tr:
            break
    assert te and info["stalled"] and info["collision"] is None and not info["is_success"]
    assert k + 1 == 30 and r < -99


def test_city_parameters_reach_every_entry_point():
    city = {"walls": 0.4, "setback": 8.0}
    want = Scenario.random(seed=7, walls=0.4, setback=8.0)
    assert len(want.buildings) > len(Scenario.random(seed=7).buildings) - 5
    env = gym.make("DroneBuildings-v0", scenario="random", city=city)
    env.reset(seed=7)
    assert env.unwrapped.scenario == want
    v = gym.make_vec(
        "DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", scenario="random", city=city
    )
    v.reset(seed=7)
    assert v.unwrapped.core.scenario(0) == want
    pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env

    s = make_vec_env(2, scenario="random", city=city)
    s.seed(7)
    s.reset()
    assert s.core.scenario(0) == want


def test_walls_are_square_to_the_target_line_and_leave_a_path():
    for seed in range(5):
        s = Scenario.random(seed=seed, walls=0.5)
        plain = Scenario.random(seed=seed)
        walls = [b for b in s.buildings if abs((b[2] - b[0]) - 3.0) < 1e-9]
        assert walls, seed  # thin in x: their faces look along the west-east target line
        assert s.optimal_length(2.0) >= plain.optimal_length(2.0) - 1e-6 or len(s.buildings) != len(plain.buildings)


def test_copies_and_batch_match_the_single_env():
    kw = dict(
        scenario="random",
        seen_patch=7,
        progress="path",
        time_cost=0.2,
        stall_s=10.0,
        target_distance=(30, 90),
        velocity_frame="yaw_hold",
        **EGO,
    )
    env = gym.make("DroneBuildings-v0", **kw)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):
        env.step(rng.uniform(-1, 1, 4).astype(np.float32))
    for cp in (pickle.loads(pickle.dumps(env.unwrapped)), copy.deepcopy(env.unwrapped)):
        r2 = np.random.default_rng(1)
        r3 = np.random.default_rng(1)
        e = copy.deepcopy(env.unwrapped)
        for _ in range(30):
            a = r2.uniform(-1, 1, 4).astype(np.float32)
            o1, x1, t1, u1, _ = e.step(a)
            o2, x2, t2, u2, _ = cp.step(r3.uniform(-1, 1, 4).astype(np.float32))
            assert np.array_equal(o1, o2) and x1 == x2
            if t1 or u1:
                break
    # make_vec: env i with seed s + i equals a single env with that seed
    single = gym.make("DroneBuildings-v0", **kw)
    v = gym.make_vec("DroneBuildings-v0", num_envs=3, vectorization_mode="vector_entry_point", **kw)
    obs, _ = v.reset(seed=10)
    o1, _ = single.reset(seed=12)
    assert np.array_equal(obs[2], o1)
    acts = np.random.default_rng(5).uniform(-1, 1, (20, 3, 4)).astype(np.float32)
    for t in range(20):
        obs, rew, te, tr, _ = v.step(acts[t])
        o1, r1, t1, u1, _ = single.step(acts[t, 2])
        assert np.array_equal(obs[2], o1) and rew[2] == r1
        if t1 or u1:
            break
    v.unwrapped.set_task(target_distance=45.0)
    v.reset(seed=0)
    assert v.unwrapped.core.scenario(1).optimal_length(2.0) == pytest.approx(45.0, abs=1e-6)


def test_curriculum_rises_with_success_and_refuses_bad_levels():
    c = Curriculum([20, (30, 60), None], promote_at=0.5, window=4)
    assert c.target_distance == 20.0
    for s in (True, False, True, False):
        c.record(s)
    assert c.level == 1 and c.target_distance == (30.0, 60.0)
    for _ in range(4):
        c.record(True)
    assert c.level == 2 and c.done and c.target_distance is None
    env = gym.make("DroneBuildings-v0", scenario="case1")
    c.apply(env)
    assert env.unwrapped.task["target_distance"] is None
    Curriculum([25.0]).apply(env)
    assert env.unwrapped.task["target_distance"] == (25.0, 25.0)
    for bad, msg in [
        ([], "at least one level"),
        ([0], "curriculum level"),
        (["far"], "curriculum level"),
        ([(50, 10)], "curriculum level"),
    ]:
        with pytest.raises(ConfigError, match=msg):
            Curriculum(bad)
    with pytest.raises(ConfigError, match="promote_at"):
        Curriculum([10], promote_at=1.5)
    with pytest.raises(ConfigError, match="window"):
        Curriculum([10], window=0)


def test_a_batch_takes_a_list_of_scenarios():
    v = gym.make_vec(
        "DroneBuildings-v0",
        num_envs=5,
        vectorization_mode="vector_entry_point",
        scenario=["case1", "random", "case2"],
        city={"walls": 0.3},
        **EGO,
    )
    obs, _ = v.reset(seed=20)
    core = v.unwrapped.core
    names = [core.scenario(i).name for i in range(5)]
    assert names[0] == names[3] == "paper-city/case1" and names[2] == "paper-city/case2"
    assert core.scenario(1) == Scenario.random(seed=21, walls=0.3) and core.scenario(4) == Scenario.random(
        seed=24, walls=0.3
    )
    # env 2 is a single case2 env reset with seed 22, step for step
    single = gym.make("DroneBuildings-v0", scenario="case2", **EGO)
    o, _ = single.reset(seed=22)
    assert np.array_equal(obs[2], o)
    acts = np.random.default_rng(3).uniform(-1, 1, (15, 5, 4)).astype(np.float32)
    for t in range(15):
        obs, rew, *_ = v.step(acts[t])
        o, r, *_ = single.step(acts[t, 2])
        assert np.array_equal(obs[2], o) and rew[2] == r
    copy_ = pickle.loads(pickle.dumps(v.unwrapped))
    assert [copy_.core.scenario(i).name for i in range(5)] == [core.scenario(i).name for i in range(5)]
    for bad in ([], ["case1"] * 6):
        with pytest.raises(ConfigError, match="scenario"):
            gym.make_vec("DroneBuildings-v0", num_envs=5, vectorization_mode="vector_entry_point", scenario=bad)
    with pytest.raises(ConfigError, match="city"):  # the city argument still needs a random entry... for each fixed one
        gym.make_vec(
            "DroneBuildings-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            scenario=["case1", "case2"],
            city={"walls": 0.3},
        )


def test_report_draws_learning_curves(tmp_path):
    from drone_buildings.evaluate import evaluate
    from drone_buildings.report import read_training_log, report

    evaluate(
        ["hover"],
        "case1",
        episodes=1,
        workers=1,
        out=str(tmp_path / "res"),
        progress=False,
        env_kwargs={"max_episode_s": 2.0},
    )
    log = tmp_path / "progress.csv"
    log.write_text(
        "time/total_timesteps,rollout/success_rate,rollout/ep_rew_mean,curriculum/level\n"
        "4096,0.0,-100,0\n8192,0.5,20,1\n12288,0.9,150,3\n"
    )
    assert read_training_log(log)["success"] == [0.0, 0.5, 0.9]
    files = report(str(tmp_path / "res"), str(tmp_path / "rep"), training={"seed 0": log})
    assert tmp_path / "rep" / "learning_curves.png" in files
    assert "learning_curves.png" in (tmp_path / "rep" / "index.html").read_text()
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ConfigError):
        report(str(tmp_path / "res"), str(tmp_path / "rep2"), training={"x": tmp_path / "missing.csv"})


def test_bounds_slice_is_the_distance_to_the_sides():
    """The egocentric bounds slice at the start of case1 (yaw 0: forward is +x, left +y) is the
    distance to each side of the flight volume over the lidar range, clipped to 1; the state
    layout has none."""
    env = gym.make("DroneBuildings-v0", scenario="case1", **EGO)
    obs, info = env.reset(seed=0)
    b = np.asarray(env.unwrapped.scenario.bounds, dtype=np.float64)
    x, y = info["true_position"][:2]
    rng = env.unwrapped.core.lidar_range
    sl = env.unwrapped.core.observation_layout()["bounds"]
    assert sl["stop"] == env.observation_space.shape[0] and sl["stop"] - sl["start"] == 4
    want = np.minimum(1.0, np.array([b[3] - x, b[4] - y, x - b[0], y - b[1]]) / rng)
    np.testing.assert_allclose(obs[sl["start"] : sl["stop"]], want, atol=1e-6)
    assert "bounds" not in gym.make("DroneBuildings-v0").unwrapped.core.observation_layout()


def test_a_scenario_list_flies_one_entry_per_reset_drawn_from_the_seed():
    """gym.make takes a list of scenarios (what rl-zoo3's env_kwargs can give): each reset flies
    one entry, drawn from the reset seed, so the same seed gives the same episode; set_task
    reaches every entry or none; copies keep the entry; bad lists raise ConfigError."""
    scen = ["random", "case1", "case2"]
    env = gym.make("DroneBuildings-v0", scenario=scen, **EGO)
    names = []
    for seed in range(30):
        env.reset(seed=seed)
        names.append(env.unwrapped.scenario.name)
    assert {n.split("_")[0] for n in names} >= {"paper-city/case1", "paper-city/case2"}
    assert sum(n.startswith("random") for n in names) >= 3
    # the same seed, the same entry and episode, in a fresh env too
    other = gym.make("DroneBuildings-v0", scenario=scen, **EGO)
    for seed in (3, 11, 3):
        a, _ = env.reset(seed=seed)
        b, _ = other.reset(seed=seed)
        assert env.unwrapped.scenario.name == other.unwrapped.scenario.name == names[seed]
        np.testing.assert_array_equal(a, b)
    # copies step as the original does
    env.reset(seed=7)
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    for t in twins:  # the current core is one of the list (pickle keeps the identity)
        assert any(c is t.unwrapped._core for c in t.unwrapped._cores)
    act = np.array([0.3, -0.2, 0.5, 0.0], dtype=np.float32)
    for _ in range(5):
        ref = env.step(act)[0]
        for t in twins:
            np.testing.assert_array_equal(t.step(act)[0], ref)
    # set_task: every entry, or none when one refuses (case1's path is 309.8 m long)
    env.unwrapped.set_task(target_distance=40.0)
    assert all(c.task()["target_distance"] == (40.0, 40.0) for c in env.unwrapped._cores)
    with pytest.raises(ConfigError, match="beyond the shortest path"):
        env.unwrapped.set_task(target_distance=400.0)
    assert all(c.task()["target_distance"] == (40.0, 40.0) for c in env.unwrapped._cores)
    with pytest.raises(ConfigError, match="empty list"):
        gym.make("DroneBuildings-v0", scenario=[])
    with pytest.raises(ConfigError, match='city needs a "random" entry'):
        gym.make("DroneBuildings-v0", scenario=["case1", "case2"], city={"walls": 0.1})


class _StraightAtTarget:
    """A policy with the predict() of stable-baselines3 that flies straight at the target
    (egocentric observation, yaw held at 0, so the heading frame is the world frame)."""

    def predict(self, obs, deterministic=True, **_):
        obs = np.asarray(obs, dtype=np.float32)
        act = np.zeros(obs.shape[:-1] + (4,), dtype=np.float32)
        act[..., 0:3] = obs[..., 0:3]
        return act, None


def test_validation_families_match_single_env_episodes():
    """drone_buildings.validation flies each family in one batch; each record equals the
    episode of a single env reset with the same seed and flown by the same policy."""
    from drone_buildings.validation import run_family, summary

    kw = dict(EGO, velocity_frame="yaw_hold", max_episode_s=60.0)
    pol = _StraightAtTarget()
    rows = run_family(pol, 6, "random", kw, seed=40)
    assert [r["seed"] for r in rows] == list(range(40, 46))
    for r in rows:
        env = gym.make("DroneBuildings-v0", scenario="random", **kw)
        obs, _ = env.reset(seed=r["seed"])
        while True:
            obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
            if term or trunc:
                break
        assert r["success"] == info["is_success"] and r["collision"] == info["collision"]
        assert r["path_length"] == pytest.approx(info["path_length"], rel=1e-12)
        assert r["optimal"] == pytest.approx(env.unwrapped.scenario.optimal_length(2.0), rel=1e-12)
    s = summary(rows)
    assert s["episodes"] == 6 and s["success"] == sum(r["success"] for r in rows) / 6
    assert s["crashes"] == sum(r["collision"] is not None for r in rows)


def test_wall_clock_and_validation_callbacks(tmp_path):
    """WallClockCallback ends learn() once its budget is spent; ValidationCallback evaluates at
    the end of training and saves the policy it scored best."""
    sb3 = pytest.importorskip("stable_baselines3")
    from drone_buildings.sb3 import make_vec_env
    from drone_buildings.validation import ValidationCallback, WallClockCallback
    from stable_baselines3.common.callbacks import CallbackList

    kw = dict(EGO, velocity_frame="yaw_hold", max_episode_s=5.0)
    venv = make_vec_env(2, scenario="random", **kw)
    model = sb3.PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    clock = WallClockCallback(minutes=0.0)
    val = ValidationCallback(kw, tmp_path / "best.zip", every=10**9, cities=3, case_seeds=1)
    model.learn(total_timesteps=10_000, callback=CallbackList([clock, val]))
    assert clock.stopped_at is not None and model.num_timesteps < 10_000
    assert len(val.history) == 1 and val.best_steps == model.num_timesteps
    assert set(val.history[0]) >= {"random_success", "case1_success", "case2_success", "score"}
    assert (tmp_path / "best.zip").is_file()
