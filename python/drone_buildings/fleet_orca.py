"""The sensed variant of the fleet baseline: every drone follows its own exact shortest path and
avoids the other drones by optimal reciprocal collision avoidance (ORCA; van den Berg, Guy, Lin
and Manocha 2011, "Reciprocal n-body collision avoidance"), computed from what it observes of
its neighbours: the fleet's neighbour slots (relative position and velocity), and of the
buildings: its horizontal lidar's hits. No plan is shared and no drone waits; each chooses, at
every agent step, the horizontal velocity nearest to its preferred one outside the velocity
obstacles of its neighbours, each drone taking half of the avoidance, and of the hits near it,
which it avoids wholly as still obstacles (docs/fleet-baseline.md).

    from drone_buildings.fleet_orca import fly_fleet_orca
    rec = fly_fleet_orca("case1", n_drones=4, seed=0)

The drone flies velocity actions (the env's onboard velocity loops, 10 Hz): first straight up
to the cruise altitude, then along its path, aiming at a point ``lookahead`` metres ahead of its
nearest point on the path at ``speed``; ORCA changes that preferred velocity in the horizontal
plane, within ``speed``, for a combined radius ``separation`` and a time horizon ``horizon``.
The linear programs are the incremental ones of the RVO2 library's algorithm (a velocity on
the nearest feasible half-plane boundary, and when the constraints cannot all hold, the
velocity that violates the worst of them least).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drone_buildings._core import ConfigError, CoreFleet

#: The neighbour slots the variant reads (as many drones as it can avoid at once).
NEIGHBOURS = 8
#: Where the lidar's ranges start in the ``"state"`` observation, and where its yaw is.
STATE_RANGES_AT = 15
YAW_AT = 11
#: The env's default lidar range, m.
DEFAULT_LIDAR_RANGE_M = 30.0
EPS = 1e-9


def _det(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def orca_lines(
    vel: np.ndarray,
    rel_pos: np.ndarray,
    rel_vel: np.ndarray,
    radius: float,
    horizon: float,
    dt: float,
    share: float = 0.5,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The ORCA half-planes (point, unit direction; the permitted side is to the left of the
    direction) of a drone with horizontal velocity ``vel`` against neighbours at ``rel_pos``
    (theirs minus its) moving at ``rel_vel`` (theirs minus its), each taking ``share`` of the
    avoidance (a half; all of it against what does not avoid back, a building), for a combined
    ``radius`` and time ``horizon``; a neighbour already within the radius is resolved within
    one agent step ``dt``."""
    lines = []
    for p, dv in zip(rel_pos, rel_vel):
        v = -dv  # own velocity relative to the neighbour's
        dist2 = float(p @ p)
        r2 = radius * radius
        if dist2 > r2:
            w = v - p / horizon
            w2 = float(w @ w)
            dot1 = float(w @ p)
            if dot1 < 0.0 and dot1 * dot1 > r2 * w2:
                # the cut-off circle's side
                wl = math.sqrt(w2)
                unit = w / wl
                direction = np.array([unit[1], -unit[0]])
                u = (radius / horizon - wl) * unit
            else:
                # a leg of the cone
                leg = math.sqrt(dist2 - r2)
                if _det(p, w) > 0.0:
                    direction = np.array([p[0] * leg - p[1] * radius, p[0] * radius + p[1] * leg]) / dist2
                else:
                    direction = -np.array([p[0] * leg + p[1] * radius, -p[0] * radius + p[1] * leg]) / dist2
                u = float(v @ direction) * direction - v
        else:
            w = v - p / dt
            wl = math.sqrt(float(w @ w)) or EPS
            unit = w / wl
            direction = np.array([unit[1], -unit[0]])
            u = (radius / dt - wl) * unit
        lines.append((vel + share * u, direction))
    return lines


def lidar_points(ranges: np.ndarray, yaw: float, lidar_range: float, within: float) -> np.ndarray:
    """The horizontal lidar's hits within ``within`` m, as points relative to the drone ((K, 2),
    m): ray ``k`` of ``n`` points ``yaw + 2 pi k / n`` (anticlockwise from ahead), ``ranges`` over
    ``lidar_range`` as the observation holds them; a ray that reads its full range hit nothing."""
    r = np.asarray(ranges, dtype=np.float64) * lidar_range
    n = len(r)
    a = yaw + 2.0 * np.pi * np.arange(n) / max(n, 1)
    hit = (r < within) & (r < lidar_range * (1.0 - 1e-6))
    return np.stack([r[hit] * np.cos(a[hit]), r[hit] * np.sin(a[hit])], axis=1)


def _lp1(lines, i, radius, opt, direction_opt, result):
    point, d = lines[i]
    dot = float(point @ d)
    disc = dot * dot + radius * radius - float(point @ point)
    if disc < 0.0:
        return None  # the speed circle misses the line
    s = math.sqrt(disc)
    t_left, t_right = -dot - s, -dot + s
    for j in range(i):
        pj, dj = lines[j]
        denom = _det(d, dj)
        numer = _det(dj, point - pj)
        if abs(denom) <= EPS:
            if numer < 0.0:
                return None  # parallel and on the wrong side
            continue
        t = numer / denom
        if denom >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return None
    if direction_opt:
        t = t_right if float(opt @ d) > 0.0 else t_left
    else:
        t = min(max(float(d @ (opt - point)), t_left), t_right)
    return point + t * d


def _lp2(lines, radius, opt, direction_opt):
    if direction_opt:
        result = opt * radius
    elif float(opt @ opt) > radius * radius:
        result = opt / math.sqrt(float(opt @ opt)) * radius
    else:
        result = opt.copy()
    for i, (point, d) in enumerate(lines):
        if _det(d, point - result) > 0.0:  # the result is on the wrong side of line i
            new = _lp1(lines, i, radius, opt, direction_opt, result)
            if new is None:
                return i, result
            result = new
    return len(lines), result


def _lp3(lines, begin, radius, result):
    distance = 0.0
    for i in range(begin, len(lines)):
        point, d = lines[i]
        if _det(d, point - result) > distance:
            projected = []
            for j in range(i):
                pj, dj = lines[j]
                det = _det(d, dj)
                if abs(det) <= EPS:
                    if float(d @ dj) > 0.0:
                        continue  # same direction
                    p = 0.5 * (point + pj)
                else:
                    p = point + (_det(dj, point - pj) / det) * d
                dd = dj - d
                n = math.sqrt(float(dd @ dd)) or EPS
                projected.append((p, dd / n))
            opt = np.array([-d[1], d[0]])
            k, new = _lp2(projected, radius, opt, True)
            if k == len(projected):
                result = new
            distance = _det(d, point - result)
    return result


def orca_velocity(pref: np.ndarray, lines: list, max_speed: float) -> np.ndarray:
    """The horizontal velocity nearest ``pref`` within ``max_speed`` on the permitted side of
    every line; when they cannot all hold, the one that violates the worst least."""
    k, result = _lp2(lines, max_speed, pref, False)
    if k < len(lines):
        result = _lp3(lines, k, max_speed, result)
    return result


class _Follower:
    """One drone's preferred velocity along its path."""

    def __init__(self, path: np.ndarray, cruise: float, speed: float, lookahead: float) -> None:
        self.path = np.asarray(path, dtype=np.float64)
        self.cruise, self.speed, self.lookahead = cruise, speed, lookahead
        seg = np.diff(self.path, axis=0)
        self.seg = seg
        self.seg_len = np.linalg.norm(seg, axis=1)
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.s = 0.0  # progress along the path, m (never goes back)
        self.airborne = False

    def point_at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.cum[-1])
        k = min(int(np.searchsorted(self.cum, s, side="right")) - 1, len(self.seg) - 1)
        if self.seg_len[k] <= 0:
            return self.path[k + 1].copy()
        return self.path[k] + self.seg[k] * ((s - self.cum[k]) / self.seg_len[k])

    def preferred(self, pos: np.ndarray) -> tuple[np.ndarray, float]:
        """(horizontal velocity, vertical velocity) wanted at ``pos``."""
        vz = float(np.clip(1.0 * (self.cruise - pos[2]), -1.0, 1.0))
        if not self.airborne:
            if pos[2] < self.cruise - 0.5:
                return np.zeros(2), vz
            self.airborne = True
        # progress: the nearest point of the path ahead of the last progress, within 5 m of it
        best, best_s = math.inf, self.s
        for k in range(len(self.seg)):
            if self.cum[k + 1] < self.s or self.cum[k] > self.s + 5.0 + self.lookahead:
                continue
            a, d = self.path[k], self.seg[k]
            L2 = float(d @ d)
            t = 0.0 if L2 == 0 else float(np.clip((pos[:2] - a) @ d / L2, 0.0, 1.0))
            q = a + t * d
            dist = float(np.linalg.norm(pos[:2] - q))
            s = self.cum[k] + t * self.seg_len[k]
            if dist < best and s >= self.s - 1e-9:
                best, best_s = dist, s
        self.s = max(self.s, best_s)
        carrot = self.point_at(self.s + self.lookahead)
        to = carrot - pos[:2]
        n = float(np.linalg.norm(to))
        left = self.cum[-1] - self.s
        v = min(self.speed, 0.5 * (left + n))  # slow down into the target
        return (to / n * v if n > EPS else np.zeros(2)), vz


def fly_fleet_orca(
    scenario: Any = "random",
    *,
    n_drones: int | None = None,
    missions: list[Any] | None = None,
    seed: int | None = 0,
    speed: float = 2.0,
    separation: float = 2.0,
    horizon: float = 5.0,
    lookahead: float = 2.0,
    clearance: float = 2.0,
    orca: bool = True,
    buildings: bool = True,
    building_radius: float = 1.0,
    building_horizon: float = 2.0,
    max_episode_s: float = 3600.0,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """One episode flown by the sensed variant (``orca=False``: the same followers without the
    avoidance); returns ``{"drones": [...], "fleet": {...}}`` with the fields of
    ``fleet_baseline.fly_fleet``'s records that apply (no delays, no plan). With ``buildings``
    (the default), each drone also avoids what its horizontal lidar sees: every hit within
    reach is a still obstacle of radius ``building_radius`` (the drone's 0.35 m and a margin)
    over ``building_horizon`` s, avoided wholly by the drone (ORCA's half-planes with no share
    for the other side), so that the avoidance of the other drones does not push it into a
    building."""
    for name, v, lo, hi in (
        ("speed", speed, 0.0, 5.0),
        ("separation", separation, 0.0, 100.0),
        ("horizon", horizon, 0.0, 60.0),
        ("lookahead", lookahead, 0.0, 50.0),
        ("building_radius", building_radius, 0.0, 10.0),
        ("building_horizon", building_horizon, 0.0, 60.0),
    ):
        if not (math.isfinite(v) and lo < v <= hi):
            raise ConfigError(f"{name} = {v!r}; allowed: more than {lo} and at most {hi}")
    core = CoreFleet(
        scenario=scenario,
        n_drones=n_drones,
        missions=missions,
        action_type="velocity",
        velocity_frame="world",
        observation="state",
        neighbours=NEIGHBOURS,
        max_episode_s=max_episode_s,
        **env_kwargs,
    )
    obs, _ = core.reset(seed)
    n = core.n_drones
    single = core.single_observation_len
    rays = single - STATE_RANGES_AT
    lidar_range = float(env_kwargs.get("lidar_range", DEFAULT_LIDAR_RANGE_M))
    reach = speed * building_horizon + building_radius
    map_ = core.scenario
    followers, optima = [], []
    for start, target in core.missions:
        s = map_.with_ends(list(start), list(target))
        path = s.optimal_path(clearance)
        optima.append(float(s.optimal_length(clearance)))
        followers.append(_Follower(path, float(target[2]), speed, lookahead))
    dt = 1.0 / core.control_hz
    actions = np.zeros((n, 4), np.float32)
    last_infos: list[dict[str, Any]] = [{} for _ in range(n)]
    ended = np.zeros(n, bool)
    while not ended.all():
        live = core.live
        for i in range(n):
            if not live[i]:
                continue
            row = obs[i]
            pos, vel = row[0:3].astype(np.float64), row[6:9].astype(np.float64)
            pref, vz = followers[i].preferred(pos)
            v = pref
            if orca and followers[i].airborne:
                slots = row[single:].reshape(NEIGHBOURS, 7)
                near = slots[
                    (slots[:, 0] > 0) & (np.linalg.norm(slots[:, 1:3], axis=1) < speed * horizon * 2 + separation)
                ]
                lines = []
                if buildings and rays > 0:
                    hits = lidar_points(row[STATE_RANGES_AT:single], float(row[YAW_AT]), lidar_range, reach)
                    if len(hits):
                        still = np.zeros_like(hits) - vel[:2]  # their velocity (none) minus its
                        lines += orca_lines(vel[:2], hits, still, building_radius, building_horizon, dt, share=1.0)
                if len(near):
                    lines += orca_lines(
                        vel[:2],
                        near[:, 1:3].astype(np.float64),
                        near[:, 4:6].astype(np.float64),
                        separation,
                        horizon,
                        dt,
                    )
                if lines:
                    v = orca_velocity(pref, lines, speed)
            actions[i, 0] = v[0] / 5.0
            actions[i, 1] = v[1] / 5.0
            actions[i, 2] = vz / 2.0
            actions[i, 3] = 0.0
        obs, _, term, trunc, infos = core.step(actions)
        for i in range(n):
            if live[i]:
                last_infos[i] = infos[i]
                if term[i] or trunc[i]:
                    ended[i] = True
    drones = []
    for i in range(n):
        info = last_infos[i]
        c = info.get("collision")
        drones.append(
            dict(
                success=bool(info.get("is_success")),
                collision=c,
                contact=None if c is None else c.split(" ")[0],
                time=float(info.get("time", 0.0)),
                flown_length=float(info.get("path_length", 0.0)),
                optimal_length=optima[i],
                flown_over_optimal=(float(info["path_length"]) / optima[i]) if info.get("is_success") else None,
            )
        )
    contacts = {k: sum(d["contact"] == k for d in drones) for k in ("drone", "building", "ground", "out_of_bounds")}
    success = all(d["success"] for d in drones)
    ratios = [d["flown_over_optimal"] for d in drones if d["flown_over_optimal"]]
    fleet = dict(
        success=success,
        reached=sum(d["success"] for d in drones),
        contacts=contacts,
        min_separation=float(core.min_separation),
        makespan=max(d["time"] for d in drones) if success else None,
        flown_over_optimal=float(np.mean(ratios)) if ratios else None,
    )
    return dict(drones=drones, fleet=fleet)
