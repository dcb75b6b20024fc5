"""The tables of figures in the docs, generated from the results files committed under
docs/eval/, so that no figure in them is copied by hand.

Each table sits in its markdown file between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``;
:data:`BLOCKS` names, for every such block, the file it is in, the function that renders it and
the committed files that function reads:

- ``benchmark-comparison`` (README.md, docs/evaluation.md) and ``benchmark-full``
  (docs/benchmark.md): the benchmark's splits, from the records of docs/eval/benchmark/
  (``drone-buildings benchmark ... --out docs/eval/benchmark``, the command in docs/benchmark.md);
- ``train-v1`` (docs/benchmark.md): the recipe's runs on ``train``, from their benchmark records
  under docs/eval/train-v1/;
- ``learned-evaluation`` (docs/evaluation.md): the shipped agent beside both baselines, from
  docs/eval/learned/results/ (the ``drone-buildings evaluate`` commands in docs/evaluation.md);
- ``learning-recipe`` (docs/learning.md): the recipe's three training seeds, from their
  training records docs/eval/learned/training/seed*.train.json (``examples/train_sb3.py``
  writes them as ``train.json``) and, for the shipped seed, docs/eval/learned/results/;
- ``learning-runs`` (docs/learning.md): the early training runs, from their transcription
  docs/eval/history/runs.json (their models and logs were not kept; the file says so);
- ``learning-conditions`` (docs/learning.md): the shipped agent outside its training
  conditions, from docs/eval/learned/conditions.jsonl (``docs/learning_eval.py ... --out``,
  the loop in docs/learning.md).

    python docs/tables.py            # prints every table
    python docs/tables.py --update   # rewrites the blocks between the markers
    python docs/tables.py --check    # exits 1, naming them, when blocks differ from their files

``tests/test_tables.py`` fails when a block and its files disagree. A table whose figures have
no committed file behind them is not here: its caption in the docs says so.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

from drone_buildings import benchmark
from drone_buildings.evaluate.records import read_records
from drone_buildings.evaluate.stats import summarize

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EVAL = HERE / "eval"
RECORDS = EVAL / "benchmark"
LEARNED_RESULTS = EVAL / "learned" / "results"
TRAINING = EVAL / "learned" / "training"
HISTORY = EVAL / "history" / "runs.json"
CONDITIONS = EVAL / "learned" / "conditions.jsonl"
TRAIN_V1 = EVAL / "train-v1"
#: The shipped agent and the baselines it is compared with, as the runs name them.
AGENT = "sb3:ppo:docs/eval/learned/model.zip"
BASELINES = ("planner-pid:hybrid:speed=5", "planner-pid-sensed:hybrid:speed=5")
ORDER = BASELINES + (AGENT, "random", "hover")
#: The learned agent's evaluation: the baselines at the paper's speed, then the agent.
LEARNED_POLICIES = ("planner-pid:hybrid", "planner-pid-sensed:hybrid", AGENT)
LEARNED_FAMILIES = ("random", "case1", "case2")
#: The training run whose policy is docs/eval/learned/model.zip (the best of the three by its
#: validation score, docs/learning.md), so its row shows that model's held-out evaluation.
SHIPPED_RUN = "seed2"


# --- the benchmark's splits ---------------------------------------------------------------


def rows() -> list[dict]:
    res = benchmark.read_results(RECORDS)
    out = benchmark.table(res)
    rank = {p: i for i, p in enumerate(ORDER)}
    names = benchmark.test_split_names()
    return sorted(out, key=lambda r: (names.index(r["split"]), rank.get(r["policy"], len(rank)), r["policy"]))


def benchmark_full() -> str:
    return benchmark.table_markdown(rows())


def train_v1_runs() -> str:
    """The runs of the recipe on ``train`` (docs/benchmark.md), from their records under
    docs/eval/train-v1/<run>/<split>/ (``drone-buildings benchmark ... --out runs/<run>/bench``,
    moved there without the version folder), its policy named by the run."""
    from drone_buildings.evaluate.records import read_records

    out, labels = [], []
    for run in sorted(p for p in TRAIN_V1.iterdir() if p.is_dir()):
        res = {n: read_records(run / n) for n in benchmark.test_split_names() if (run / n).is_dir()}
        # s<seed> kept each tile env on one tile; s<seed>-pool drew a training tile per reset
        seed, _, form = run.name.removeprefix("s").partition("-")
        labels.append(f"recipe v1, seed {seed}" + (", tiles pooled" if form == "pool" else ", one tile per env"))
        out += [{**r, "policy": labels[-1]} for r in benchmark.table(res)]
    text = benchmark.table_markdown(out)
    # table_markdown quotes a policy as code; a run's label is plain text
    for label in labels:
        text = text.replace(f"`{label}`", label)
    return text


def benchmark_comparison() -> str:
    return benchmark.comparison_markdown(rows(), agent=AGENT, baselines=BASELINES)


# --- the learned agent beside both baselines ----------------------------------------------


def _ci(m: tuple[float, float, int], fmt: str) -> str:
    """Mean ± 95% half-width, as the harness's summary.md writes it."""
    mean, half, n = m
    if n == 0:
        return "-"
    return fmt.format(mean) if n == 1 or math.isnan(half) else f"{fmt.format(mean)} ± {fmt.format(half)}"


def _rank(value: str, order: Sequence[str]) -> tuple[int, str]:
    # what the order does not name comes last rather than being left out of the table
    return (order.index(value) if value in order else len(order), value)


def learned_evaluation() -> str:
    """The summary of docs/eval/learned/results/ in fewer columns (the full one is that
    folder's summary.md): success, contacts, flown / optimal, time to target, energy."""
    rs = summarize(read_records(LEARNED_RESULTS))
    rs.sort(key=lambda r: (_rank(r["family"], LEARNED_FAMILIES), _rank(r["policy"], LEARNED_POLICIES)))
    head = [
        "family",
        "policy",
        "episodes",
        "success (95% CI)",
        "collisions",
        "flown / optimal",
        "time to target (s)",
        "energy (J)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rs:
        cells = [
            r["family"],
            "PPO (learned)" if r["policy"] == AGENT else f"`{r['policy']}`",
            str(r["episodes"]),
            f"{100 * r['success_rate']:.0f}% ({100 * r['success_lo']:.0f}-{100 * r['success_hi']:.0f}%)",
            ", ".join(f"{k} {v}" for k, v in sorted(r["collisions"].items())) or "0",
            _ci(r["length_ratio"], "{:.3f}"),
            _ci(r["time_to_target_s"], "{:.1f}"),
            _ci(r["energy_j"], "{:.0f}"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --- the recipe's training seeds ------------------------------------------------------------


def training_runs() -> dict[str, dict]:
    """The training records of docs/eval/learned/training/, by run name (``seed0``, ...)."""
    return {
        p.name.removesuffix(".train.json"): json.loads(p.read_text(encoding="utf-8"))
        for p in sorted(TRAINING.glob("*.train.json"))
    }


def _flags(argv: Sequence[str]) -> str:
    """The command's flags beyond the defaults, without ``--out`` (where the run was written on
    its machine, not part of the recipe)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--out":
            skip = True
        elif a.startswith("--out="):
            continue
        else:
            out.append(a)
    return f"`{' '.join(out)}`" if out else "none"


def _millions(steps: float) -> str:
    return f"{steps / 1e6:.1f} M"


def _validation(v: dict | None) -> str:
    """When the run validated, its best validation and its last, success on the validation
    cities / case1 / case2."""
    if not v or not v.get("history"):
        return "none"
    hist = v["history"]
    best = next(h for h in hist if h["steps"] == v["best_steps"])
    every = hist[1]["steps"] - hist[0]["steps"] if len(hist) > 1 else hist[0]["steps"]

    def score(h: dict) -> str:
        # the 200 validation cities give rates in half points: 92.5%, 95%
        return " / ".join(f"{round(100 * h[k], 1):g}%" for k in ("random_success", "case1_success", "case2_success"))

    return f"every {_millions(every)}; best at {_millions(best['steps'])}: {score(best)}; last: {score(hist[-1])}"


def _held_out(records: Sequence[dict]) -> str:
    """docs/learning.md's cell: success (crashes c / stalls s / time-outs t), then flown / optimal
    over the successes. The harness records a stall as an episode ended without success,
    contact or time-out."""
    n = len(records)
    if n == 0:
        return "-"
    ok = [r for r in records if r["success"]]
    crashes = sum(r["collision"] is not None for r in records)
    timeouts = sum(bool(r["truncated"]) and not r["success"] for r in records)
    stalls = n - len(ok) - crashes - timeouts
    tags = "/".join(f"{k}{s}" for k, s in ((crashes, "c"), (stalls, "s"), (timeouts, "t")) if k)
    cell = f"{100 * len(ok) / n:.0f}%" + (f" ({tags})" if tags else "")
    ratios = [r["length_ratio"] for r in ok if r.get("length_ratio") is not None]
    return cell + (f" {sum(ratios) / len(ratios):.3f}" if ratios else "")


def learning_recipe() -> str:
    """The recipe's seeds: steps, wall time and rate of the ``learn`` call and the validations,
    from each run's training record; the held-out evaluation (100 cities, case1 and case2 over 10
    seeds) for the shipped run only, from docs/eval/learned/results/ (the other runs' policies
    are not committed)."""
    agent = [r for r in read_records(LEARNED_RESULTS) if r["policy"] == AGENT]
    head = [
        "run",
        "flags, as recorded",
        "steps",
        "wall",
        "steps/s",
        "validation (cities / case1 / case2)",
        "100 unseen cities",
        "case1 (10 seeds)",
        "case2 (10 seeds)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for name, t in training_runs().items():
        # the text calls the runs s0, s1, s2; their records are seed0, seed1, seed2
        label = "s" + name.removeprefix("seed") if name.startswith("seed") else name
        cells = [
            label + (" (shipped)" if name == SHIPPED_RUN else ""),
            _flags(t["argv"]),
            f"{t['steps']:,}",
            f"{t['wall_s']:,.0f} s",
            f"{t['steps_per_s']:,}",
            _validation(t.get("validation")),
        ]
        if name == SHIPPED_RUN:
            cells += [_held_out([r for r in agent if r["family"] == fam]) for fam in LEARNED_FAMILIES]
        else:
            cells += ["not committed"] * 3
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --- the early runs and the shipped agent outside its training conditions --------------------


def learning_runs() -> str:
    """The early runs of docs/learning.md section 3, from their transcription
    docs/eval/history/runs.json (their models and logs were not kept; the file says so)."""
    doc = json.loads(HISTORY.read_text(encoding="utf-8"))
    head = [
        "run",
        "flags beyond the defaults",
        "steps",
        "wall",
        "steps/s",
        "100 unseen cities",
        "case1 (10 seeds)",
        "case2 (10 seeds)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]

    def n(v: int | str, unit: str = "") -> str:
        return f"{v:,}{unit}" if isinstance(v, int) else str(v)

    for r in doc["runs"]:
        cells = [r["run"], r["flags"], n(r["steps"]), n(r["wall_s"], " s"), n(r["steps_per_s"])]
        lines.append("| " + " | ".join(cells + [r["cities"], r["case1"], r["case2"]]) + " |")
    return "\n".join(lines) + "\n"


def _family_cell(s: dict) -> str:
    """A family of ``docs/learning_eval.py``'s result as docs/learning.md prints it: success
    (crashes c / stalls s / time-outs t), then flown / optimal over the successes."""
    tags = "/".join(f"{s[k]}{t}" for k, t in (("crashes", "c"), ("stalls", "s"), ("timeouts", "t")) if s[k])
    cell = f"{100 * s['success']:.0f}%" + (f" ({tags})" if tags else "")
    fo = s.get("flown_over_optimal")
    return cell + ("" if fo is None else f" {fo:.3f}")


def learning_conditions() -> str:
    """The shipped agent under the conditions it was not trained in: one row per line of
    docs/eval/learned/conditions.jsonl (``docs/learning_eval.py ... --out``)."""
    lines = ["| `--env-kwargs` | 100 cities | case1 | case2 | wall |", "|---|---|---|---|---|"]
    for line in CONDITIONS.read_text(encoding="utf-8").splitlines():
        c = json.loads(line)
        res = c["result"]
        kw = json.dumps(c["env_kwargs"])
        cells = [f"`{kw}`"] + [_family_cell(res[f]) for f in ("random", "case1", "case2")]
        lines.append("| " + " | ".join(cells + [f"{res['wall_s']:g} s"]) + " |")
    return "\n".join(lines) + "\n"


# --- the blocks, and the marker machinery ---------------------------------------------------


class Block(NamedTuple):
    """One generated table: the file and marker name it sits in, and what renders it from which
    committed files. (A named tuple rather than a dataclass, so that the file loads as a module
    from its path, as the test loads it, without being registered in ``sys.modules``.)"""

    path: Path
    name: str
    render: Callable[[], str]
    sources: tuple[Path, ...]

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.name}"


BLOCKS: tuple[Block, ...] = (
    Block(ROOT / "README.md", "benchmark-comparison", benchmark_comparison, (RECORDS,)),
    Block(HERE / "evaluation.md", "benchmark-comparison", benchmark_comparison, (RECORDS,)),
    Block(HERE / "benchmark.md", "benchmark-full", benchmark_full, (RECORDS,)),
    Block(HERE / "benchmark.md", "train-v1", train_v1_runs, (TRAIN_V1,)),
    Block(HERE / "evaluation.md", "learned-evaluation", learned_evaluation, (LEARNED_RESULTS / "results.jsonl",)),
    Block(HERE / "learning.md", "learning-recipe", learning_recipe, (TRAINING, LEARNED_RESULTS / "results.jsonl")),
    Block(HERE / "learning.md", "learning-runs", learning_runs, (HISTORY,)),
    Block(HERE / "learning.md", "learning-conditions", learning_conditions, (CONDITIONS,)),
)


def block_re(name: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- {re.escape(name)}:begin -->\n)(.*?)(<!-- {re.escape(name)}:end -->)", re.S)


def in_doc(block: Block) -> str | None:
    """What the doc holds between the block's markers, or ``None`` when it has no such block."""
    m = block_re(block.name).search(block.path.read_text(encoding="utf-8"))
    return None if m is None else m.group(2)


def update(block: Block) -> bool:
    """Rewrites the block in its file from its sources; ``False`` when the file has no (or more
    than one) such block."""
    text = block.path.read_text(encoding="utf-8")
    body = block.render()
    new, n = block_re(block.name).subn(lambda m: m.group(1) + body + m.group(3), text)
    if n != 1:
        return False
    if new != text:
        block.path.write_text(new, encoding="utf-8")
    return True


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--update", action="store_true", help="rewrite the blocks in the docs")
    g.add_argument("--check", action="store_true", help="exit 1 when a block differs from its files")
    args = p.parse_args(argv)
    if args.update:
        bad = [b.where for b in BLOCKS if not update(b)]
        for w in bad:
            print(f"{w}: no block (or more than one) between the markers", file=sys.stderr)
        return 1 if bad else 0
    if args.check:
        stale = [b.where for b in BLOCKS if in_doc(b) != b.render()]
        for w in stale:
            print(f"{w}: differs from its files; run python docs/tables.py --update", file=sys.stderr)
        return 1 if stale else 0
    done: set[str] = set()
    for b in BLOCKS:
        if b.name not in done:
            done.add(b.name)
            print(f"<!-- {b.name} -->\n{b.render()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
