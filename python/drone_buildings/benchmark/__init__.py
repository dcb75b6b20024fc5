"""The benchmark: named, versioned splits that differ from the training in known ways, and
the table that scores any policy on them (docs/benchmark.md).

    from drone_buildings import benchmark
    benchmark.splits()                       # every split of the newest version, by name
    benchmark.get_split("test-turned").items()   # its scenarios and reset seeds
    results = benchmark.run(["planner-pid:hybrid:speed=5"], splits="test-seeds,test-cases")
    print(benchmark.table_markdown(benchmark.table(results)))

``drone-buildings benchmark --policy P [--splits ...]`` is the same from the command line.
The package, one module per concern::

    protocol the versions and their splits (maps, seeds, env arguments), train_env_kwargs
    tiles    real-map tiles: Helsinki cut into 250 m squares
    run      run(), SPL and the tables
"""

from __future__ import annotations

from drone_buildings.benchmark.protocol import (
    FULL_NOISE,
    REALISM,
    RULES,
    TRAIN_CITY,
    TRAIN_REALISM,
    VERSION,
    VERSIONS,
    Split,
    get_split,
    splits,
    test_split_names,
    train_env_kwargs,
    train_realism,
)
from drone_buildings.benchmark.run import comparison_markdown, describe, read_results, run, spl, table, table_markdown
from drone_buildings.benchmark.tiles import grid, tile, tile_buildings, town, usable_tiles

__all__ = [
    "FULL_NOISE",
    "REALISM",
    "RULES",
    "TRAIN_CITY",
    "TRAIN_REALISM",
    "VERSION",
    "VERSIONS",
    "Split",
    "comparison_markdown",
    "describe",
    "get_split",
    "grid",
    "read_results",
    "run",
    "spl",
    "splits",
    "table",
    "table_markdown",
    "test_split_names",
    "tile",
    "tile_buildings",
    "town",
    "train_env_kwargs",
    "train_realism",
    "usable_tiles",
]
