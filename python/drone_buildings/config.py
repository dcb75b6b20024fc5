"""The env's keyword arguments, read from the one table in the core (``src/env/arguments.rs``,
exposed as ``drone_buildings._core.env_arguments()``): the signatures of ``gym.make``'s env,
``make_vec``'s and the stable-baselines3 VecEnv, the env's docstring, the README's table and
the command line's help are all drawn from it here. Nothing here checks a value: the core
converts and validates every argument and raises ``ConfigError`` naming it.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Mapping
from typing import Any

from drone_buildings._core import ConfigError, env_arguments

#: Every keyword argument of ``DroneBuildings-v0``, in signature order: dicts of ``name``,
#: ``type``, ``default``, ``allowed``, ``unit``, ``help``, ``choices``, ``keys``.
ARGUMENTS: tuple[dict[str, Any], ...] = tuple(env_arguments())
NAMES: tuple[str, ...] = tuple(a["name"] for a in ARGUMENTS)
DEFAULTS: dict[str, Any] = {a["name"]: a["default"] for a in ARGUMENTS}
BY_NAME: dict[str, dict[str, Any]] = {a["name"]: a for a in ARGUMENTS}

_P = inspect.Parameter


def key_defaults(name: str) -> dict[str, Any]:
    """The defaults of an options argument's keys, as the core declares them (``depth_camera``:
    ``width``, ``height``, ...; ``city``: ``size_x``, ...); empty for a realism group."""
    return {k["name"]: k["default"] for k in BY_NAME[name]["keys"] or () if k.get("default") is not None}


def parameters(kind: Any = _P.POSITIONAL_OR_KEYWORD, skip: tuple[str, ...] = ()) -> list[inspect.Parameter]:
    """The table's arguments as ``inspect.Parameter``s (for a generated ``__signature__``)."""
    return [_P(a["name"], kind, default=a["default"], annotation=a["type"]) for a in ARGUMENTS if a["name"] not in skip]


def signature(
    *leading: inspect.Parameter, kind: Any = _P.POSITIONAL_OR_KEYWORD, skip: tuple[str, ...] = ()
) -> inspect.Signature:
    """``leading`` parameters, then the table's arguments."""
    return inspect.Signature([*leading, *parameters(kind, skip)])


def bind(args: tuple[Any, ...], kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Positional arguments named in table order, merged with the keyword ones. Unknown
    names are left for the core to refuse (with the list of allowed ones)."""
    if len(args) > len(NAMES):
        raise ConfigError(f"at most {len(NAMES)} positional arguments ({', '.join(NAMES)}); got {len(args)}")
    out = dict(zip(NAMES, args))
    for k, v in kwargs.items():
        if k in out:
            raise ConfigError(f"argument {k!r} given twice (by position and by name)")
        out[k] = v
    if "scenario" in out:
        out["scenario"] = named_tiles(out["scenario"])
    return out


_TILE_RE = re.compile(r"^(?P<town>[a-z]+)/r(?P<row>\d+)c(?P<col>\d+)(?:/(?P<pair>\d+))?$")


def named_tiles(scenario: Any) -> Any:
    """``scenario`` with every real-map tile name (``"helsinki/r1c3/0"``: town, row, column and
    mission, docs/benchmark.md; the mission 0 when left out) replaced by its ``Scenario``, in a
    list too; anything else as it is (the core resolves it)."""
    if isinstance(scenario, (list, tuple)):
        return type(scenario)(named_tiles(s) for s in scenario)
    if isinstance(scenario, str) and (m := _TILE_RE.match(scenario)):
        from drone_buildings.benchmark import tiles

        if m["town"] in tiles.TOWNS:
            return tiles.tile(int(m["row"]), int(m["col"]), int(m["pair"] or 0), name=m["town"])
    return scenario


def _default_text(a: dict[str, Any]) -> str:
    d = a["default"]
    if d is None:
        return "None"
    return repr(d) if isinstance(d, str) else f"{d:g}" if isinstance(d, float) else str(d)


def _keys_text(a: dict[str, Any]) -> str:
    return "; ".join(
        f"``{k['name']}``"
        + (f" ({k['unit']})" if k["unit"] else "")
        + f": {k['help']}"
        + ("" if k.get("default") is None else f" (default {k['default']:g})")
        for k in a["keys"] or ()
    )


def arguments_doc() -> str:
    """The "Arguments" section of ``DroneBuildingsEnv``'s docstring, from the table."""
    lines = []
    for a in ARGUMENTS:
        unit = f", {a['unit']}" if a["unit"] else ""
        text = f"- ``{a['name']}`` (default ``{_default_text(a)}``{unit}): {a['help']}. Allowed: {a['allowed']}."
        if a["keys"]:
            text += f" Keys: {_keys_text(a)}."
        lines.append(text)
    return "\n".join(lines)


def arguments_table() -> str:
    """The README's table of the env's arguments (between its ``env-arguments`` markers)."""
    rows = ["| argument | default | unit | allowed | meaning |", "|---|---|---|---|---|"]
    for a in ARGUMENTS:
        meaning = a["help"] + (f"; keys: {_keys_text(a).replace('``', '`')}" if a["keys"] else "")
        rows.append(f"| `{a['name']}` | `{_default_text(a)}` | {a['unit']} | {a['allowed']} | {meaning} |")
    return "\n".join(rows)


def help_text() -> str:
    """One line per argument, for command-line help: ``name=default (allowed)``."""
    return "; ".join(f"{a['name']}={_default_text(a)}" for a in ARGUMENTS)
