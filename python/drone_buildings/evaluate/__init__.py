"""Scripted evaluation: every policy on every scenario, one record per episode.

``evaluate(policies, scenarios, episodes=1, seed=0, workers=None, out="results")`` (and the
``drone-buildings evaluate`` command) flies each policy on each scenario in worker processes
(``spawn``, so it behaves the same on every platform and never forks the Rust thread pool) and
appends one JSON line per finished episode to ``out/results.jsonl`` (flushed and fsynced, so
an interrupted run loses no finished episode). A rerun into the same folder skips the
episodes already there. ``results.csv`` and ``summary.md`` are derived from the JSON lines;
``drone-buildings report`` draws the pictures. docs/evaluation.md is the guide.

The package, one module per concern (every public name is re-exported here)::

    records    EpisodeRecord, the results folder: results.jsonl, results.csv, file names
    stats      confidence intervals (Student t, Wilson) and the summary table
    scenarios  scenario specs: case1, random:N, random:A-B, path.toml, Scenario objects
    policies   the registry of policy specs (POLICY_KINDS: random, hover, sb3:<algo>:<zip>,
               planner-pid[-sensed]:<alg>) and their adapters
    episode    the episode loop every caller flies (fly_episode); one episode as a worker flies
               it (Task, run_episode)
    runners    local worker processes and Ray tasks (backend="local" | "ray")
    harness    evaluate() itself
    cli        the drone-buildings evaluate options and main

Use ``from drone_buildings.evaluate import evaluate`` or ``drone_buildings.evaluate.evaluate(...)``.
"""

from __future__ import annotations

from drone_buildings.evaluate.cli import add_evaluate_arguments, evaluate_main
from drone_buildings.evaluate.episode import Task, fly_episode, run_episode
from drone_buildings.evaluate.harness import evaluate
from drone_buildings.evaluate.policies import (
    POLICY_KINDS,
    SB3_ALGOS,
    SIMPLE_POLICIES,
    HoverPolicy,
    ParsedSpec,
    PolicyKind,
    PolicySpec,
    RandomPolicy,
    SB3Policy,
    build_policy,
    check_spec,
    parse_policies,
    parse_spec,
)
from drone_buildings.evaluate.records import (
    FIELDS,
    OPTIMAL_CLEARANCE_M,
    RESULTS_CSV,
    RESULTS_JSONL,
    SCENARIO_DIR,
    SUMMARY_MD,
    TRAJECTORY_DIR,
    TRAJECTORY_DT_S,
    EpisodeRecord,
    episode_key,
    read_records,
    write_csv,
)
from drone_buildings.evaluate.runners import BACKENDS, RAY_MAX_RETRIES, RAY_TASKS_PER_CPU
from drone_buildings.evaluate.scenarios import ScenarioItem, parse_scenarios
from drone_buildings.evaluate.stats import SUMMARY_METRICS, mean_ci, summarize, summary_markdown, wilson_ci

__all__ = [
    "BACKENDS",
    "FIELDS",
    "OPTIMAL_CLEARANCE_M",
    "POLICY_KINDS",
    "RAY_MAX_RETRIES",
    "RAY_TASKS_PER_CPU",
    "RESULTS_CSV",
    "RESULTS_JSONL",
    "SB3_ALGOS",
    "SCENARIO_DIR",
    "SIMPLE_POLICIES",
    "SUMMARY_MD",
    "SUMMARY_METRICS",
    "TRAJECTORY_DIR",
    "TRAJECTORY_DT_S",
    "EpisodeRecord",
    "HoverPolicy",
    "ParsedSpec",
    "PolicyKind",
    "PolicySpec",
    "RandomPolicy",
    "SB3Policy",
    "ScenarioItem",
    "Task",
    "add_evaluate_arguments",
    "build_policy",
    "check_spec",
    "episode_key",
    "evaluate",
    "evaluate_main",
    "fly_episode",
    "mean_ci",
    "parse_policies",
    "parse_scenarios",
    "parse_spec",
    "read_records",
    "run_episode",
    "summarize",
    "summary_markdown",
    "wilson_ci",
    "write_csv",
]
