"""The pictures of a flight (docs/rendering.md): the 3-D views drawn by the core's rasterizer
(checked against a pinhole projection computed here in numpy), the top-down view's additions,
``render_view`` and its errors, and ``render_fps`` (one frame per agent step plays in real
time)."""

from __future__ import annotations

import drone_buildings  # noqa: F401  (registers the env)
import gymnasium as gym
import numpy as np
import pytest
from drone_buildings import ConfigError
from drone_buildings._core import Scenario, SceneRenderer
from drone_buildings.render import (
    RAY,
    TARGET,
    VIEW_SIZE,
    TopDownRenderer,
    aa_polyline,
    draw_text,
    nice_length,
    ray_ends,
)

W, H = 320, 240
SKY_TOP = np.array([150, 185, 225])
GROUND, GRID = np.array([196, 200, 186]), np.array([150, 156, 142])  # the ground keeps its colour


def is_ground(pixels: np.ndarray) -> bool:
    """Whether every pixel is the ground, a grid line or an antialiased blend of the two."""
    p = np.asarray(pixels, dtype=int).reshape(-1, 3)
    return bool(((p >= np.minimum(GROUND, GRID)) & (p <= np.maximum(GROUND, GRID))).all())


def one_box() -> Scenario:
    return Scenario(
        buildings=[[15.0, 15.0, 25.0, 25.0, 10.0]],
        start=[2.0, 2.0, 0.0],
        target=[38.0, 38.0, 5.0],
        bounds=[0.0, 0.0, 0.0, 40.0, 40.0, 20.0],
        name="box",
    )


def project(p, eye, look_at, fov_deg, w=W, h=H):
    """The camera convention of docs/rendering.md, written out independently: pixel (col, row)."""
    p, eye, look_at = (np.asarray(v, dtype=np.float64) for v in (p, eye, look_at))
    fwd = (look_at - eye) / np.linalg.norm(look_at - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    f = (h / 2) / np.tan(np.radians(fov_deg) / 2)
    d = p - eye
    z = d @ fwd
    return np.array([w / 2 + f * (d @ right) / z, h / 2 - f * (d @ up) / z])


def draw(r: SceneRenderer, eye, look_at, fov, position, euler=(0.0, 0.0, 0.0), trail=None, rays=None):
    out = np.zeros((r.height, r.width, 3), np.uint8)
    r.draw(
        out,
        np.asarray(eye, float),
        np.asarray(look_at, float),
        fov,
        np.asarray(position, float),
        np.asarray(euler, float),
        np.array([38.0, 38.0, 5.0]),
        trail,
        rays,
    )
    return out


def test_a_box_lands_where_the_projection_says():
    r = SceneRenderer(one_box(), W, H)
    assert (r.width, r.height) == (W, H) and r.triangles > 10
    eye, look_at, fov = [20.0, -10.0, 8.0], [20.0, 20.0, 4.0], 60.0
    img = draw(r, eye, look_at, fov, position=[2.0, 2.0, -50.0])  # the drone out of sight
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    # the box's front wall (y = 15, facing the camera): its four corners projected here, the
    # pixels well inside their quadrilateral are the wall's, one colour
    corners = np.array([project(c, eye, look_at, fov) for c in ([15, 15, 0], [25, 15, 0], [25, 15, 10], [15, 15, 10])])
    centre = corners.mean(axis=0)
    inner = centre + 0.6 * (corners - centre)
    from matplotlib.path import Path as MplPath

    cols, rows = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    inside = MplPath(inner).contains_points(np.stack([cols.ravel(), rows.ravel()], 1)).reshape(H, W)
    assert inside.sum() > 100
    wall = np.unique(img[inside], axis=0)
    assert len(wall) == 1, wall
    # not sky, not ground
    assert not is_ground(wall[0]) and wall[0][2] < 200
    # just outside the projected silhouette, left of the wall at its mid height: sky or ground
    mid_left = project([14.0, 15.0, 5.0], eye, look_at, fov)
    left = img[int(mid_left[1]), int(mid_left[0]) - 3]
    assert not np.array_equal(left, wall[0])
    # the top row is sky (its gradient starts at SKY_TOP), the bottom row ground or grid
    np.testing.assert_array_equal(img[0, 0], SKY_TOP)
    assert is_ground(img[-1])


def test_the_horizon_divides_sky_and_ground():
    r = SceneRenderer(one_box(), W, H)
    # level camera looking away from the box: the horizon is the middle row
    img = draw(r, [20.0, 10.0, 2.0], [20.0, -10.0, 2.0], 60.0, position=[2.0, 2.0, -50.0])
    assert is_ground(img[H // 2 + 3 :])
    above = img[: H // 2 - 3].reshape(-1, 3)
    assert (above[:, 2] >= 225).all()  # sky blue


def test_the_drone_is_drawn_where_it_is():
    r = SceneRenderer(one_box(), W, H)
    eye, look_at, fov = [20.0, -5.0, 6.0], [20.0, 10.0, 3.0], 60.0
    empty = draw(r, eye, look_at, fov, position=[20.0, -50.0, 3.0])  # behind the camera
    for p in ([18.0, 5.0, 3.0], [22.0, 5.0, 4.0]):
        img = draw(r, eye, look_at, fov, position=p)
        diff = (img != empty).any(axis=2)
        assert diff.sum() > 15
        rows, cols = np.nonzero(diff)
        want = project(p, eye, look_at, fov)
        assert abs(cols.mean() + 0.5 - want[0]) < 3 and abs(rows.mean() + 0.5 - want[1]) < 3, (
            cols.mean(),
            rows.mean(),
            want,
        )


def test_attitude_turns_the_drone():
    r = SceneRenderer(one_box(), W, H)
    eye, look_at, fov = [20.0, -5.0, 3.0], [20.0, 10.0, 3.0], 40.0
    level = draw(r, eye, look_at, fov, position=[20.0, 5.0, 3.0])
    rolled = draw(r, eye, look_at, fov, position=[20.0, 5.0, 3.0], euler=(0.6, 0.0, 0.0))
    assert (level != rolled).any()


def test_lines_and_trail_are_drawn_and_hidden_behind_the_box():
    r = SceneRenderer(one_box(), W, H)
    eye, look_at, fov = [20.0, -5.0, 3.0], [20.0, 20.0, 3.0], 60.0
    base = draw(r, eye, look_at, fov, position=[20.0, -50.0, 3.0])
    # a ray in front of the box is drawn; one behind it (y = 30) is hidden
    front = draw(r, eye, look_at, fov, position=[20.0, -50.0, 3.0], rays=np.array([[20.0, 5.0, 3.0]]))
    assert (front != base).any()
    behind = draw(
        r, eye, look_at, fov, position=[20.0, -50.0, 3.0], trail=np.array([[18.0, 30.0, 3.0], [22.0, 30.0, 3.0]])
    )
    np.testing.assert_array_equal(behind, base)


def test_bad_renderer_input_is_a_config_error():
    r = SceneRenderer(one_box(), W, H)
    with pytest.raises(ConfigError, match="view.*'side'|view = \"side\".*chase"):
        r.camera("side", np.zeros(3), 0.0)
    with pytest.raises(ConfigError, match="out must be a"):
        r.draw(np.zeros((10, 10, 3), np.uint8), np.zeros(3), np.ones(3), 60.0, np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(ConfigError, match="width"):
        SceneRenderer(one_box(), 4, 480)
    with pytest.raises(ConfigError, match="trail"):
        draw(r, [0.0, 0.0, 1.0], [1.0, 1.0, 1.0], 60.0, [0.0, 0.0, 1.0], trail=np.zeros((3, 2)))
    # still usable
    assert draw(r, [0.0, 0.0, 1.0], [1.0, 1.0, 1.0], 60.0, [0.0, 0.0, 1.0]).any()


@pytest.mark.parametrize("view", ["top", "chase", "orbit"])
def test_env_frames(view):
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array", render_view=view, scenario="case2")
    env.reset(seed=0)
    frames = []
    for _ in range(40):
        env.step(np.full(4, 0.1, np.float32))
        frames.append(env.render())
    f = frames[-1]
    assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3
    if view == "top":
        assert f.shape[:2] == (round(800 * 200 / 360), 800)
    else:
        assert f.shape[:2] == (VIEW_SIZE[1], VIEW_SIZE[0])
    assert not np.shares_memory(frames[-1], frames[-2])  # RecordVideo keeps every frame
    assert (frames[0] != frames[-1]).any()  # the drone rose, time went on
    env.close()


def test_render_view_defaults_to_top_and_is_checked():
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array")
    assert env.unwrapped.render_view == "top"
    env.reset(seed=0)
    for bad in ("side", 3, None):
        with pytest.raises(ConfigError, match=r"render_view.*allowed: \"top\", \"chase\" or \"orbit\""):
            gym.make("DroneBuildings-v0", render_mode="rgb_array", render_view=bad)
    # the first env is unharmed
    env.step(np.zeros(4, np.float32))
    assert env.render().shape[1] == 800
    with pytest.raises(ConfigError, match="render_view"):
        gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", render_view="side")


@pytest.mark.parametrize("hz", [10, 25, 50, 100])
def test_render_fps_is_the_control_rate(hz):
    env = gym.make("DroneBuildings-v0", control_hz=hz, render_mode="rgb_array")
    assert env.metadata["render_fps"] == hz == round(1.0 / env.unwrapped.dt)
    v = gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", control_hz=hz)
    assert v.metadata["render_fps"] == hz


def test_recorded_video_plays_in_real_time(tmp_path):
    pytest.importorskip("moviepy")
    from moviepy import VideoFileClip

    env = gym.make("DroneBuildings-v0", render_mode="rgb_array", render_view="chase", control_hz=25, max_episode_s=2.0)
    env = gym.wrappers.RecordVideo(env, str(tmp_path), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, info = env.step(np.full(4, 0.1, np.float32))
        done = term or trunc
    env.close()
    (video,) = tmp_path.glob("*.mp4")
    clip = VideoFileClip(str(video))
    try:
        assert clip.fps == pytest.approx(25, abs=0.01)
        # 51 frames (the reset's and 50 steps') at 25 frames/s: the episode's 2 s
        assert clip.duration == pytest.approx(info["time"], abs=0.1)
        assert clip.size == list(VIEW_SIZE)
    finally:
        clip.close()


def test_top_view_rays_follow_the_observation():
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array", lidar_rays=8, start="air")
    obs, _ = env.reset(seed=0)
    state = env.unwrapped.core.state()
    ends = env.unwrapped._rays(state)
    lay = env.unwrapped.core.observation_layout()["ranges"]
    d = np.linalg.norm(ends[:, :2] - state[:2], axis=1)
    np.testing.assert_allclose(d, obs[lay["start"] : lay["stop"]] * 30.0, rtol=1e-6)
    np.testing.assert_allclose(ends[:, 2], state[2])
    # ray 0 along the heading
    assert np.arctan2(*(ends[0, 1::-1] - state[1::-1])) == pytest.approx(state[8], abs=1e-6)
    frame = env.render()
    # the rays' colour, blended, is in the picture along ray 2 (a quarter turn from the heading)
    tr = TopDownRenderer(env.unwrapped.scenario)
    a = state[8] + np.pi / 2
    c, r = tr.to_px(state[:2] + 6.0 * np.array([np.cos(a), np.sin(a)]))
    patch = frame[int(r) - 2 : int(r) + 3, int(c) - 2 : int(c) + 3].reshape(-1, 3).astype(int)
    # blended from the background (236, 236, 228) towards orange: red kept, blue well down
    assert ((patch[:, 0] >= 236) & (patch[:, 2] < 160)).any()
    assert RAY[0] > RAY[1] > RAY[2]


def test_ray_ends_geometry():
    e = ray_ends(np.array([1.0, 2.0, 3.0]), np.pi / 2, np.array([0.5, 1.0, 0.25, 2.0]), 10.0)
    np.testing.assert_allclose(e, [[1, 7, 3], [-9, 2, 3], [1, -0.5, 3], [11, 2, 3]], atol=1e-12)
    assert ray_ends(np.zeros(3), 0.0, np.array([]), 10.0) is None


def test_antialiased_lines_share_their_cover():
    img = np.zeros((20, 40, 3), np.uint8)
    # a shallow line: each column gets two pixels whose covers sum to one
    aa_polyline(img, np.array([[2.5, 5.5], [32.5, 12.5]]), np.array([255, 255, 255], np.uint8))
    col = img[:, 10, 0].astype(int)
    assert 0 < (col > 0).sum() <= 2 and abs(col.sum() - 255) <= 2
    assert len(np.unique(img[..., 0])) > 5  # shades, not just on and off
    # a horizontal line through pixel centres: one full row
    img2 = np.zeros((10, 10, 3), np.uint8)
    aa_polyline(img2, np.array([[1.5, 4.5], [8.5, 4.5]]), np.array([200, 100, 50], np.uint8))
    np.testing.assert_array_equal(img2[4, 1:9], [[200, 100, 50]] * 8)
    assert not img2[3].any() and not img2[5].any()


def test_text_and_scale_bar():
    img = np.full((30, 120, 3), 255, np.uint8)
    draw_text(img, "T 1.5 S", 2, 2, box=None)
    assert (img == 20).all(axis=2).sum() > 20
    assert nice_length(73.0) == 50.0 and nice_length(19.9) == 10.0 and nice_length(2.0) == 2.0
    # the top view's bar: its length in pixels is the round length at the map's scale
    tr = TopDownRenderer(Scenario.builtin("case1"))
    frame = tr.draw(position=np.array([10.0, 15.0, 0.0]), yaw=0.0)
    row = frame[tr.height - 8]
    dark = (row == 20).all(axis=1)
    assert dark[8] and not dark[7]
    run = int(np.argmin(dark[8:]))  # the bar's run of dark pixels from column 8
    length = nice_length(0.2 * tr.width / tr.ppm)
    assert run == round(length * tr.ppm)


def test_human_mode_shows_the_3d_view_without_a_display(monkeypatch):
    """``render_mode="human"`` shows the same frames in a matplotlib figure; under the Agg
    backend (headless) no window opens."""
    import matplotlib

    matplotlib.use("Agg")
    shown = []
    from drone_buildings import render as render_module

    monkeypatch.setattr(
        render_module.TopDownRenderer, "show", lambda self, frame, pause_s: shown.append((frame.shape, pause_s))
    )
    monkeypatch.setattr(render_module.View3D, "show", lambda self, frame, pause_s: shown.append((frame.shape, pause_s)))
    env = gym.make("DroneBuildings-v0", render_mode="human", render_view="orbit", control_hz=20)
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    assert env.render() is None
    assert shown and all(s == ((480, 640, 3), 1 / 20) for s in shown)
    env.close()


def test_top_view_map_is_drawn_as_before():
    """The top view's map (background, buildings shaded by height, start) is the one drawn
    before the 3-D views came: each building's centre pixel has the colour
    ``200 - 150 h / h_max`` (bluer), away from the frame's overlays."""
    sc = Scenario.builtin("case1")
    env = gym.make("DroneBuildings-v0", scenario=sc, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    tr = TopDownRenderer(sc)
    b = sc.buildings
    hmax = b[:, 4].max()
    for x0, y0, x1, y1, h in b:
        c, r = tr.to_px(np.array([(x0 + x1) / 2, (y0 + y1) / 2]))
        shade = int(200 - 150 * h / hmax)
        want = (shade, shade, shade + 20 if shade < 235 else 255)
        assert tuple(int(v) for v in frame[int(r), int(c)]) == want
    # outside the text line, the scale bar and the drone's corner, the frame is the map but
    # for the target's disk
    f, base = frame[40:, 200:], tr._base[40:, 200:]
    changed = (f != base).any(axis=2)
    assert changed.any() and (f[changed] == TARGET).all()


def test_segments_are_drawn():
    r = SceneRenderer(one_box(), W, H)
    eye, look_at, fov = [20.0, -5.0, 3.0], [20.0, 20.0, 3.0], 60.0
    base = draw(r, eye, look_at, fov, position=[20.0, -50.0, 3.0])
    out = np.zeros_like(base)
    seg = np.array([[18.0, 5.0, 3.0, 22.0, 5.0, 3.0]])
    r.draw(
        out,
        np.array(eye),
        np.array(look_at),
        fov,
        np.array([20.0, -50.0, 3.0]),
        np.zeros(3),
        np.array([38.0, 38.0, 5.0]),
        None,
        None,
        0.23,
        seg,
    )
    changed = (out != base).any(axis=2)
    rows, cols = np.nonzero(changed)
    a, b = project(seg[0, :3], eye, look_at, fov), project(seg[0, 3:], eye, look_at, fov)
    assert changed.sum() >= abs(b[0] - a[0]) - 1 and abs(rows.mean() + 0.5 - a[1]) < 1.5
    with pytest.raises(ConfigError, match="segments"):
        r.draw(
            out, np.array(eye), np.array(look_at), fov, np.zeros(3), np.zeros(3), np.zeros(3), segments=np.zeros((1, 5))
        )


def test_batches_and_copies_draw_the_same_3d_frame():
    """make_vec's batch draws env 0 in its view, as the single env does; pickle and deepcopy
    copies (whose core comes back from a snapshot) draw the same frame again."""
    import copy
    import pickle

    kw = dict(render_mode="rgb_array", render_view="orbit", control_hz=20, lidar_rays=8)
    v = gym.make_vec("DroneBuildings-v0", num_envs=2, vectorization_mode="vector_entry_point", **kw)
    single = gym.make("DroneBuildings-v0", **kw)
    v.reset(seed=3)
    single.reset(seed=3)
    for _ in range(5):
        v.step(np.full((2, 4), 0.2, np.float32))
        single.step(np.full(4, 0.2, np.float32))
    frame = v.render()
    assert frame.shape == (VIEW_SIZE[1], VIEW_SIZE[0], 3)
    np.testing.assert_array_equal(frame, single.render())
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(v)).render(), frame)
    np.testing.assert_array_equal(copy.deepcopy(v).render(), frame)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(single.unwrapped)).render(), frame)


def test_render_frame_draws_any_view_and_refuses_an_unknown_one():
    env = gym.make("DroneBuildings-v0", render_mode="rgb_array", observation="egocentric", lidar_rays=8)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    assert u.render_frame("orbit").shape == (480, 640, 3) and u.render_frame("top").shape[1] == 800
    # the egocentric layout's ranges give the rays as the state one does
    lay = u.core.observation_layout()["ranges"]
    state = u.core.state()
    d = np.linalg.norm(u._rays(state)[:, :2] - state[:2], axis=1)
    np.testing.assert_allclose(d, obs[lay["start"] : lay["stop"]] * u.core.lidar_range, rtol=1e-6)
    with pytest.raises(ConfigError, match='render_view = "side"; allowed: "top", "chase" or "orbit"'):
        u.render_frame("side")
    assert u.render().shape[1] == 800


def test_depth_camera_frustum_is_drawn_where_the_camera_looks():
    """The 3-D views draw a depth camera's frustum: its corner rays are the image's edges
    (level drone: forward, +-tan(fov/2) left, +-tan(fov/2) h/w up, turned by the camera's pitch
    and the drone's yaw), and a chase frame with a camera differs from one without."""
    from drone_buildings.render import FRUSTUM_DRAW_M, camera_frustum

    cam = {"width": 64, "height": 32, "fov_deg": 90, "pitch_deg": 0}
    state = np.zeros(12)
    state[:3] = (10.0, 20.0, 5.0)
    seg = camera_frustum(state, cam, 30.0)
    assert seg.shape == (8, 6)
    d = np.array([1.0, 1.0, 0.5])  # forward, tan(45 deg) left, tan(45 deg) * 32 / 64 up
    np.testing.assert_allclose(seg[0, 3:], state[:3] + FRUSTUM_DRAW_M * d / np.linalg.norm(d), atol=1e-12)
    np.testing.assert_allclose(seg[:4, :3], np.tile(state[:3], (4, 1)))
    # yawed by 90 degrees and the camera pitched 90 degrees down: every corner below the drone,
    # at the reach (here the range, 2 m, is shorter)
    state[8] = np.pi / 2
    down = camera_frustum(state, {**cam, "pitch_deg": -90}, 2.0)
    ends = down[:4, 3:] - state[:3]
    np.testing.assert_allclose(np.linalg.norm(ends, axis=1), 2.0, atol=1e-12)
    assert np.all(ends[:, 2] < -0.5 * 2.0)
    # drawn: the same moment with and without a camera
    kw = dict(scenario="case1", render_mode="rgb_array", render_view="chase")
    a = gym.make("DroneBuildings-v0", **kw)
    b = gym.make("DroneBuildings-v0", depth_camera={"width": 32, "height": 24}, **kw)
    a.reset(seed=0)
    b.reset(seed=0)
    assert not np.array_equal(a.render(), b.render())
