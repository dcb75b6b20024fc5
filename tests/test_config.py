"""The env's keyword arguments are declared once, in the core's table (src/env/config.rs,
``_core.env_arguments()``), and every consumer agrees with it: the signatures of the env,
the batched envs and the SB3 VecEnv, the docstring, the README's table, the stubs and the
command-line help. Unknown arguments are refused everywhere; ``max_episode_steps`` and
``render_mode`` reach the batch; huge finite actions are clipped without warnings
(docs/architecture.md)."""

from __future__ import annotations

import inspect
import re
import warnings
from pathlib import Path

import drone_buildings as db
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ActionError, ConfigError, _core, config
from drone_buildings.vector import DroneBuildingsVectorEnv

ROOT = Path(__file__).resolve().parent.parent
NAMES = [a["name"] for a in _core.env_arguments()]


def test_the_table_has_every_argument_once():
    assert len(NAMES) == len(set(NAMES))
    assert NAMES[0] == "scenario" and "render_mode" in NAMES and "max_episode_steps" in NAMES
    for a in _core.env_arguments():
        assert a["help"] and a["allowed"] and a["type"], a


def _params(obj) -> dict[str, inspect.Parameter]:
    return dict(inspect.signature(obj).parameters)


@pytest.mark.parametrize("obj", [db.DroneBuildingsEnv, DroneBuildingsVectorEnv])
def test_signatures_are_the_table(obj):
    params = _params(obj)
    for a in _core.env_arguments():
        p = params[a["name"]]
        assert p.default == a["default"] and type(p.default) is type(a["default"]), a["name"]
        assert p.annotation == a["type"], a["name"]
    assert [n for n in params if n in NAMES] == NAMES


def test_sb3_signatures_are_the_table():
    sb3 = pytest.importorskip("drone_buildings.sb3")
    for obj in (sb3.make_vec_env, sb3.DroneBuildingsVecEnv):
        params = _params(obj)
        assert [n for n in params if n in NAMES] == NAMES
        assert all(params[a["name"]].default == a["default"] for a in _core.env_arguments())


def test_readme_table_is_the_rendering_of_the_table():
    text = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- env-arguments:begin -->\n(.*?)\n<!-- env-arguments:end -->", text, re.S)
    assert m, "README.md has no env-arguments block"
    assert m.group(1) == config.arguments_table(), (
        "README.md's argument table differs from the core's table; paste drone_buildings.config.arguments_table()"
    )


def test_stubs_declare_every_argument_with_its_type():
    stub = (ROOT / "python" / "drone_buildings" / "_core.pyi").read_text()
    m = re.search(r"# env-arguments:begin\n(.*?)\n\s*# env-arguments:end", stub, re.S)
    assert m, "_core.pyi has no env-arguments block"
    rows = [tuple(x.strip() for x in line.split(":", 1)) for line in m.group(1).splitlines()]
    assert rows == [(a["name"], a["type"]) for a in _core.env_arguments()]


def test_docstring_and_cli_help_name_every_argument():
    doc = db.DroneBuildingsEnv.__doc__ or ""
    from drone_buildings.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    help_text = sub.choices["evaluate"].format_help()
    for a in _core.env_arguments():
        assert f"``{a['name']}`` (default" in doc, a["name"]
        assert f"{a['name']}=" in " ".join(help_text.split()), a["name"]
    assert "{arguments}" not in doc and "{observation_table}" not in doc


def test_unknown_arguments_are_config_errors_naming_the_allowed_ones():
    for make in (
        lambda: gym.make("DroneBuildings-v0", lidar_ray=4),
        lambda: gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", lidar_ray=4),
        lambda: db.DroneBuildingsEnv(lidar_ray=4),
    ):
        with pytest.raises(ConfigError, match="lidar_ray") as e:
            make()
        assert all(n in str(e.value) for n in NAMES)
    sb3 = pytest.importorskip("drone_buildings.sb3")
    with pytest.raises(ConfigError, match="lidar_ray.*allowed: scenario"):
        sb3.make_vec_env(2, lidar_ray=4)


@pytest.mark.parametrize(
    ("name", "value", "allowed"),
    [
        ("lidar_rays", -1, "an integer from 0 to 360"),
        ("control_hz", 7, "divides 100"),
        ("action_type", "jet", '"velocity"'),
        ("success_radius", float("nan"), "above 0"),
        ("wind", {"gusts": 1.0}, "speed"),
        ("city", {"density": 5.0}, "a dict of"),
        ("lidar_ray", 4, "lidar_rays"),
    ],
)
def test_config_errors_name_the_argument_and_what_it_allows(name, value, allowed):
    kw = {"scenario": "random"} if name == "city" else {}
    with pytest.raises(ConfigError) as e:
        gym.make("DroneBuildings-v0", **kw, **{name: value})
    assert e.value.argument == name, str(e.value)
    assert allowed in e.value.allowed, e.value.allowed
    # the message is what it was: the argument, the value and what is allowed
    assert name in str(e.value)


def test_config_errors_about_no_one_argument_have_none_fields():
    e = ConfigError("not about one argument")
    assert e.argument is None and e.allowed is None
    with pytest.raises(ConfigError) as e:
        # two arguments that do not go together: the error is about neither alone
        gym.make("DroneBuildings-v0", action_type="rotor", velocity_frame="body")
    assert e.value.argument is None and e.value.allowed is None


def test_every_gym_make_argument_reaches_the_batch():
    kwargs = {a["name"]: a["default"] for a in _core.env_arguments()}
    kwargs.update(lidar_rays=4, control_hz=20, max_episode_steps=7, render_mode="rgb_array")
    v = gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    single = gym.make("DroneBuildings-v0", **kwargs)  # max_episode_steps: gymnasium's TimeLimit
    obs, _ = v.reset(seed=5)
    o, _ = single.reset(seed=5)
    np.testing.assert_array_equal(obs[0], o)
    a = np.full((2, 4), 0.2, np.float32)
    for t in range(7):
        obs, r, te, tr, _ = v.step(a)
        o, ri, tei, tri, _ = single.step(a[0])
        np.testing.assert_array_equal(obs[0], o)
        assert (te[0], tr[0]) == (tei, tri) and tr[0] == (t == 6), t
    # env 0's picture: the single env's, trail and all
    frame = v.render()
    assert frame is not None and frame.ndim == 3
    np.testing.assert_array_equal(frame, single.render())
    assert v.metadata["render_fps"] == 20 and single.metadata["render_fps"] == 20


def test_max_episode_steps_is_the_env_limit_in_agent_steps():
    for hz, n in ((100, 3), (20, 11), (1, 2)):
        env = db.DroneBuildingsEnv(control_hz=hz, max_episode_steps=n)
        assert env.core.max_steps == n
        env.reset(seed=0)
        for _ in range(n):
            *_, te, tr, _ = env.step(np.zeros(4, np.float32))
        assert tr and not te
    with pytest.raises(ConfigError, match="not both"):
        db.DroneBuildingsEnv(max_episode_s=3.0, max_episode_steps=3)
    with pytest.raises(ConfigError, match="max_episode_steps"):
        db.DroneBuildingsEnv(max_episode_steps=0)


def test_spec_max_episode_steps_is_the_time_limit_and_changes_nothing():
    env = gym.make("DroneBuildings-v0", control_hz=1)
    assert env.spec is not None and env.spec.max_episode_steps == env.unwrapped.core.max_steps
    wrapped = gym.wrappers.TimeAwareObservation(env)
    assert wrapped.reset(seed=0)[0].shape == (env.observation_space.shape[0] + 1,)
    # a TimeLimit made from the spec ends the episode where the env does
    again = gym.make(env.spec)
    assert isinstance(again, gym.wrappers.TimeLimit)
    lengths = []
    for e in (env, again):
        e.reset(seed=0)
        steps = 0
        while True:
            *_, te, tr, _ = e.step(np.zeros(4, np.float32))
            steps += 1
            if te or tr:
                break
        lengths.append((steps, te, tr))
    assert lengths[0] == lengths[1] and lengths[0][2]
    # random cities: a bound no city's own limit exceeds
    r = gym.make("DroneBuildings-v0", scenario="random")
    for seed in range(5):
        r.reset(seed=seed)
        assert r.unwrapped.core.max_steps <= r.spec.max_episode_steps


@pytest.mark.parametrize("huge", [1e300, -1e300, 3.5e38, np.finfo(np.float64).max])
def test_huge_finite_actions_are_clipped_without_warnings(huge):
    env = db.DroneBuildingsEnv()
    twin = db.DroneBuildingsEnv()
    env.reset(seed=0)
    twin.reset(seed=0)
    action = np.array([huge, 0.1, -0.2, 0.3])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = env.step(action)
        out_list = env.step(list(action))
    np.testing.assert_array_equal(out[0], twin.step(np.clip(action, -1, 1).astype(np.float32))[0])
    np.testing.assert_array_equal(out_list[0], twin.step(np.clip(action, -1, 1).astype(np.float32))[0])
    v = DroneBuildingsVectorEnv(2)
    w = DroneBuildingsVectorEnv(2)
    v.reset(seed=0)
    w.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = v.step(np.stack([action, action]))[0]
    np.testing.assert_array_equal(got, w.step(np.clip(np.stack([action, action]), -1, 1).astype(np.float32))[0])


def test_non_finite_actions_still_raise():
    env = db.DroneBuildingsEnv()
    env.reset(seed=0)
    v = DroneBuildingsVectorEnv(2)
    v.reset(seed=0)
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ActionError, match="finite"):
            env.step(np.array([bad, 0, 0, 0]))
        with pytest.raises(ActionError):
            v.step(np.array([[bad, 0, 0, 0], [0, 0, 0, 0]]))


def test_sb3_vec_env_takes_max_episode_steps_and_huge_actions():
    sb3 = pytest.importorskip("drone_buildings.sb3")
    venv = sb3.make_vec_env(2, max_episode_steps=3)
    venv.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            _, _, dones, infos = venv.step(np.full((2, 4), 1e300))
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)


def test_sb3_vec_env_renders_env_0_and_records_video(tmp_path):
    # SB3's VecVideoRecorder needs render_mode "rgb_array" and pictures from get_images();
    # the batch draws env 0, the same picture as a single env reset with the same seed
    sb3 = pytest.importorskip("drone_buildings.sb3")
    pytest.importorskip("moviepy")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    venv = sb3.make_vec_env(3, render_mode="rgb_array", control_hz=20)
    assert venv.render_mode == "rgb_array" and venv.metadata["render_fps"] == 20
    venv.seed(5)
    venv.reset()
    frame = venv.render()
    single = gym.make("DroneBuildings-v0", render_mode="rgb_array", control_hz=20)
    single.reset(seed=5)
    assert frame is not None and np.array_equal(frame, single.render())
    rec = VecVideoRecorder(venv, str(tmp_path), record_video_trigger=lambda s: s == 0, video_length=10)
    rec.reset()
    for _ in range(12):
        rec.step(np.zeros((3, 4), np.float32))
    rec.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0


def test_python_reads_the_observation_layout():
    env = db.DroneBuildingsEnv(lidar_rays=3)
    layout = env.core.observation_layout()
    assert list(layout) == ["position", "target_offset", "velocity", "attitude", "rates", "ranges"]
    assert layout["ranges"]["stop"] == env.observation_space.shape[0]
    for name in layout:
        assert f"``{name}``" in (db.DroneBuildingsEnv.__doc__ or "")
