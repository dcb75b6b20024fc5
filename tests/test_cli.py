"""The command line as a first-time user meets it.

- Every subcommand's ``--help`` (and the soak and bench modules') has a description that ends
  its sentence and a help text for every option.
- ``-q`` / ``--verbose`` work before and after the subcommand.
- Each ``drone-buildings`` command the README shows runs with small arguments, as
  ``python -m drone_buildings ...`` in a subprocess, exits 0 and ends with a line saying what it
  wrote and where (on stderr; stdout keeps only the results).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from drone_buildings.cli import build_parser

#: about 20 s on 2 cores, most of it in the subprocesses
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def run(*args: str, cwd: Path, module: str = "drone_buildings", timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ, COLUMNS="200")
    proc = subprocess.run(
        [sys.executable, "-m", module, *args], capture_output=True, text=True, cwd=cwd, timeout=timeout, env=env
    )
    assert proc.returncode == 0, f"{args}: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


def last_line(text: str) -> str:
    lines = [line for line in text.replace("\r", "\n").splitlines() if line.strip()]
    return lines[-1] if lines else ""


def words(text: str) -> str:
    return " ".join(text.split())


def squeezed(text: str) -> str:
    """Without whitespace: argparse wraps lines, also after a hyphen."""
    return "".join(text.split())


# --- --help ------------------------------------------------------------------------------------


def _subparsers(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _check_help(parser: argparse.ArgumentParser, text: str, where: str) -> None:
    desc = words(parser.description or "")
    assert len(desc) > 40, f"{where}: no description"
    assert desc.endswith("."), f"{where}: the description stops mid-sentence: {desc!r}"
    assert squeezed(desc) in squeezed(text), f"{where}: the description is not in --help"
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            continue
        name = a.option_strings[-1] if a.option_strings else a.dest
        assert a.help and a.help != argparse.SUPPRESS and len(a.help) > 5, f"{where}: {name} has no help"
        assert squeezed(a.help % {"default": a.default, "prog": parser.prog})[:30] in squeezed(text), f"{where}: {name}"


def test_every_subcommand_has_a_description_and_help_for_every_option(capsys):
    top = build_parser()
    subs = _subparsers(top)
    assert set(subs) == {
        "fly",
        "plan",
        "bench",
        "paper",
        "evaluate",
        "benchmark",
        "report",
        "scenario",
        "import",
        "fleet-eval",
    }
    for name, parser in [("drone-buildings", top), *subs.items()]:
        argv = ["--help"] if name == "drone-buildings" else [name, "--help"]
        with pytest.raises(SystemExit) as e:
            build_parser().parse_args(argv)
        assert e.value.code == 0
        _check_help(parser, capsys.readouterr().out, name)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["evaluate", "--help"])
    assert "planner-pid-sensed:<algorithm>" in squeezed(capsys.readouterr().out)


@pytest.mark.parametrize("module", ["drone_buildings.soak", "drone_buildings.bench"])
def test_module_help_is_whole(module, tmp_path):
    out = run("--help", cwd=tmp_path, module=module).stdout
    # the description: the paragraph after the usage lines
    desc = words(out.split("\n\n")[1])
    assert len(desc) > 40 and desc.endswith("."), f"{module} --help: {desc!r}"
    for opt in ("--steps", "--seed", "--quiet", "--verbose"):
        line = next(line for line in out.splitlines() if line.strip().startswith(opt) or f" {opt}" in line)
        assert len(line.split(opt, 1)[1].strip()) > 5 or opt in out.split(line, 1)[1][:200], f"{module}: {opt}"


def test_quiet_and_verbose_before_or_after_the_subcommand():
    p = build_parser()
    for argv, quiet, verbose in (
        (["-q", "plan"], True, False),
        (["plan", "-q"], True, False),
        (["--verbose", "plan"], False, True),
        (["plan", "-v"], False, True),
        (["plan"], False, False),
    ):
        a = p.parse_args(argv)
        assert (a.quiet, a.verbose) == (quiet, verbose), argv
    with pytest.raises(SystemExit):
        p.parse_args(["plan", "-q", "-v"])


# --- the README's commands ---------------------------------------------------------------------


def test_the_readme_commands_are_the_ones_tested_here():
    shown = set(re.findall(r"drone-buildings ([\w-]+)", README))
    # import: tests/test_polygons.py; benchmark: tests/test_benchmark.py; fleet-eval: tests/test_fleet.py
    assert shown <= {"paper", "plan", "fly", "bench", "evaluate", "report", "import", "benchmark", "fleet-eval"}, shown


def test_plan(tmp_path):
    p = run("plan", "case1", "--algorithm", "hybrid", "--seed", "0", "--json", "--plot", "plan.png", cwd=tmp_path)
    r = json.loads(p.stdout)
    assert r["collision_free"] and abs(r["length"] - 309.80) < 0.5
    assert (tmp_path / "plan.png").stat().st_size > 1000
    assert last_line(p.stderr) == "wrote the map with the path and the cost per iteration to plan.png"


def test_fly(tmp_path):
    p = run("fly", "case1", "--speed", "3", "--plots", "plots", cwd=tmp_path)
    for label in ("energy", "steps", "cpu_s"):
        assert len(re.findall(rf"^\s*{label}: ", p.stdout, re.M)) == 1, label
    assert len(list((tmp_path / "plots").glob("*.png"))) == 6
    assert last_line(p.stderr) == "wrote 6 plots to plots/"
    q = run("fly", "case1", "--policy", "hover", "--out", "map.png", "-q", cwd=tmp_path)
    assert q.stderr.strip() == "wrote the episode's picture to map.png"


def test_fly_random_is_the_harness_random(tmp_path):
    """fly --policy random flies the episode the harness's random policy flies for the same seed:
    one loop, one random policy, its actions drawn from the env's np_random seeded by the reset."""
    from drone_buildings.evaluate import evaluate

    r = json.loads(run("fly", "case1", "--policy", "random", "--seed", "3", "--json", "-q", cwd=tmp_path).stdout)
    (rec,) = evaluate(["random"], "case1", seed=3, workers=1, out=tmp_path / "results", progress=False)
    assert (r["steps"], r["return"], r["energy"], r["collision"]) == (
        rec["steps"],
        rec["episode_return"],
        rec["energy_j"],
        rec["collision"],
    )


def test_fly_video(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio_ffmpeg

    p = run(
        "fly",
        "case1",
        "--speed",
        "3",
        "--video",
        "out/flight.mp4",
        "--view",
        "orbit",
        "--video-speed",
        "20",
        "--json",
        "-q",
        cwd=tmp_path,
    )
    result = json.loads(p.stdout)
    assert result["is_success"] and result["video"] == "out/flight.mp4"
    assert p.stderr.strip() == f"wrote the orbit view's video ({result['video_frames']} frames) to out/flight.mp4"
    # playable: ffmpeg reads back every frame, 640 x 480, at 25 frames/s, the flight 20 times faster
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "out" / "flight.mp4"))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (640, 480) and meta["fps"] == pytest.approx(25, abs=0.01)
    frames = sum(1 for _ in reader)
    assert frames == result["video_frames"]
    assert frames / 25 == pytest.approx(result["time"] / 20, abs=0.2)
    with pytest.raises(AssertionError, match="invalid choice"):
        run("fly", "case1", "--view", "side", "--video", "x.mp4", cwd=tmp_path)


def test_bench_one_env(tmp_path):
    p = run("bench", "--steps", "3000", "--rays", "8", "--json", cwd=tmp_path)
    rows = json.loads(p.stdout)["results"]
    assert [(r["path"], r["lidar_rays"], r["steps"]) for r in rows] == [
        ("raw Rust step", 8, 3000),
        ("gymnasium.make", 8, 3000),
    ]


def test_bench_vector_takes_steps_and_rays_and_shows_progress(tmp_path):
    from drone_buildings.bench import vector_steps

    p = run("bench", "--vector", "--steps", "2000", "--rays", "8", "--sizes", "1,16", "--json", "-v", cwd=tmp_path)
    rows = json.loads(p.stdout)
    assert [(r["num_envs"], r["lidar_rays"], r["env_steps"]) for r in rows] == [
        (1, 8, 2000),
        (16, 8, vector_steps(16, 2000)),
    ]
    assert "bench --vector" in p.stderr and "%|" in p.stderr  # the bar, at once with --verbose
    q = run("bench", "--vector", "--steps", "2000", "--sizes", "16", "-q", cwd=tmp_path)
    assert "16 lidar rays" in q.stdout and q.stderr == ""


def test_bench_planners_says_why_mealpy_is_missing(tmp_path):
    from drone_buildings.planning_bench import mealpy_available

    p = run("bench", "--planners", "--plan-seeds", "1", "--cities", "1", cwd=tmp_path)
    assert p.stdout.count("hybrid") >= 3 and "1 city " in p.stdout
    if mealpy_available():
        assert "mealpy-pso" in p.stdout
    else:
        assert "mealpy not installed" in p.stdout and "pip install 'drone-buildings[bench]'" in p.stdout


def test_evaluate_and_report(tmp_path):
    one = run(
        "evaluate",
        "--policy",
        "hover",
        "--scenarios",
        "case1",
        "--episodes",
        "1",
        "--workers",
        "1",
        "--out",
        "results/",
        cwd=tmp_path,
    )
    assert "1 episode." in one.stdout and "1 episodes" not in one.stdout
    assert re.fullmatch(
        r"wrote 1 record to results/results\.jsonl \(and results\.csv, summary\.md beside it\) "
        r"in [\d.]+ s",
        last_line(one.stderr),
    ), one.stderr
    two = run(
        "evaluate",
        "--policy",
        "hover",
        "--scenarios",
        "case1",
        "--episodes",
        "2",
        "--workers",
        "1",
        "--out",
        "results",
        "-q",
        cwd=tmp_path,
    )
    assert "2 episodes." in two.stdout
    assert re.fullmatch(r"wrote 1 new record \(2 in all\) to results/results\.jsonl .* in [\d.]+ s", two.stderr.strip())
    assert "//" not in one.stderr + two.stderr

    rep = run("report", "results/", "--out", "report", cwd=tmp_path)
    n = len([f for f in (tmp_path / "report").iterdir() if f.is_file()])
    assert last_line(rep.stderr) == f"wrote {n} files to report/ (open report/index.html)"


def test_scenario_and_soak(tmp_path):
    p = run("scenario", "case2", cwd=tmp_path)
    assert "exact optimum with 2 m clearance: 336.47 m" in p.stdout
    s = run("--steps", "4096", "--envs", "16", "-q", cwd=tmp_path, module="drone_buildings.soak")
    r = json.loads(s.stdout)
    assert r["env_steps"] == 4096 and r["bad_steps"] == 0 and s.stderr == ""


def test_what_the_commands_write_is_ignored_by_git():
    """The default output folders of the documented commands (drone-buildings paper --out paper,
    evaluate --out results/, report --out report/, fly --plots plots, examples/train_sb3.py's runs/)
    stay out of git status."""
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    for path in (
        "paper/report/index.html",
        "paper/results/results.jsonl",
        "results/results.jsonl",
        "report/index.html",
        "plots/fig13_speed.png",
        "runs/sb3/model.zip",
        "plan.png",
    ):
        proc = subprocess.run(["git", "check-ignore", "-q", "--no-index", path], cwd=ROOT)
        assert proc.returncode == 0, f"{path} is not in .gitignore"


def test_a_bar_shows_only_after_its_delay_and_never_with_quiet(capsys):
    from drone_buildings._console import progress, status, wrote

    for args in (None, argparse.Namespace(quiet=True, verbose=False)):
        bar = progress(args, desc="work")
        bar.total = 10  # as the benches set it, without drawing
        status(bar, "stage 1")
        bar.update(10)
        bar.close()
        wrote(args, "nothing to nowhere")
        assert capsys.readouterr().err == "wrote nothing to nowhere\n"
    bar = progress(argparse.Namespace(quiet=False, verbose=True), total=2, desc="work")
    status(bar, "stage 1")
    bar.update(2)
    bar.close()
    assert "work" in capsys.readouterr().err
