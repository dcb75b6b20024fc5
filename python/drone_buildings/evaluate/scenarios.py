"""Scenario specs: ``case1``, ``case2`` (any built-in name), ``random:N`` (the procedural cities of
seeds 0..N-1, named ``random/<k>``, one episode each), ``random:A-B`` (seeds A..B-1), a path to a
``.toml`` file; or ``Scenario`` objects, or ``ScenarioItem`` s as they are."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from pathlib import Path

from drone_buildings._core import ConfigError, DroneBuildingsError, Scenario


@dataclasses.dataclass(frozen=True)
class ScenarioItem:
    """One scenario to fly: its record name, its family and how many episodes (reset seeds);
    ``seed``, when given, is its first reset seed instead of the run's (the benchmark's splits
    fix each scenario's seeds)."""

    name: str
    family: str
    scenario: Scenario
    episodes: int
    seed: int | None = None


_RANDOM_RE = re.compile(r"^random:(\d+)(?:-(\d+))?$")


def parse_scenarios(
    specs: str | Scenario | ScenarioItem | Sequence[str | Scenario | ScenarioItem], episodes: int = 1
) -> list[ScenarioItem]:
    """Scenario specs (see this module's docstring) to items; ``ConfigError`` on a bad spec.

    A comma-separated string is split. Fixed scenarios get ``episodes`` episodes each; every
    procedural city of ``random:N`` gets one."""
    if isinstance(specs, (str, Scenario, ScenarioItem)):
        specs = [specs]
    flat: list[str | Scenario | ScenarioItem] = []
    for s in specs:
        if isinstance(s, str):
            flat.extend(p.strip() for p in s.split(",") if p.strip())
        else:
            flat.append(s)
    if not flat:
        raise ConfigError("no scenarios given")
    if episodes < 1:
        raise ConfigError(f"episodes must be >= 1; got {episodes}")
    builtins = Scenario.builtin_names()
    items: list[ScenarioItem] = []
    for s in flat:
        if isinstance(s, ScenarioItem):  # as given (the benchmark's splits make them)
            items.append(s)
        elif isinstance(s, Scenario):
            items.append(ScenarioItem(s.name, s.name, s, episodes))
        elif not isinstance(s, str):
            raise ConfigError(f"a scenario must be a spec string or a Scenario; got {s!r}")
        elif s in builtins:
            items.append(ScenarioItem(s, s, Scenario.builtin(s), episodes))
        elif s.endswith(".toml"):
            if not Path(s).is_file():
                raise ConfigError(f"scenario file {s!r} does not exist")
            try:
                sc = Scenario.from_toml(s)
            except DroneBuildingsError as e:
                raise ConfigError(f"scenario file {s!r}: {e}") from e
            items.append(ScenarioItem(sc.name, sc.name, sc, episodes))
        elif m := _RANDOM_RE.match(s):
            a, b = (0, int(m.group(1))) if m.group(2) is None else (int(m.group(1)), int(m.group(2)))
            if b <= a:
                raise ConfigError(f"scenario spec {s!r} holds no cities")
            items.extend(ScenarioItem(f"random/{k}", "random", Scenario.random(seed=k), 1) for k in range(a, b))
        else:
            raise ConfigError(
                f"unknown scenario spec {s!r}; allowed: {', '.join(builtins)}, random:N (cities 0..N-1), "
                "random:A-B (cities A..B-1), or a path to a .toml file"
            )
    names = [it.name for it in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"scenario given twice: {', '.join(dup)}")
    return items
