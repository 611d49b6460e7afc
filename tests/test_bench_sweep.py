"""Parallel, resumable sweeps (`bench ipd|repair --workers/--ray/--results`): the same seeds give
the same rows serially, on loky workers and on Ray; an interrupted sweep resumes; a results file
of other settings is refused."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_capture import run_cli
from real_data import require_data

from arc_editor.bench import ipd, repair
from arc_editor.bench.sweep import Executor, Sweep, run_sweep
from arc_editor.errors import PlanningError, SweepResultsError
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.planning.cbirrt import plan_tree, uniform_sampler

TIMING = {"planning_time_s", "build_s"}
"""Columns that measure the clock: the only ones allowed to differ between runs."""

IPD_TINY = [
    *("bench", "ipd", "--domain", "2", "--trials", "2", "--segment-iterations", "30"),
    *("--condition", "biased OO", "--condition", "uniform CO"),
]
"""Domain II, 2 trials × 1 participant × 2 conditions; CO's segments exhaust their budget."""
REPAIR_TINY = ["bench", "repair", "--trials", "2", "--condition", "Baseline"]
REPAIR_TINY += ["--condition", "Constrained"]


def rows_of(path: Path) -> list[dict[str, Any]]:
    lines = path.read_text().splitlines()
    return [json.loads(line) for line in lines[1:]]


def same_rows(mine: list[dict[str, Any]], theirs: list[dict[str, Any]], key: Any) -> None:
    """Field by field, timing columns aside, whatever order the rows were written in."""
    ours = {key(r): {k: v for k, v in r.items() if k not in TIMING} for r in mine}
    other = {key(r): {k: v for k, v in r.items() if k not in TIMING} for r in theirs}
    assert len(ours) == len(mine) and ours.keys() == other.keys()
    for k, row in ours.items():
        assert row == other[k], k


def with_option(args: list[str], name: str, value: str) -> list[str]:
    """``args`` with option ``name`` given ``value`` instead."""
    at = args.index(name) + 1
    return [*args[:at], value, *args[at + 1 :]]


def ipd_key(row: dict[str, Any]) -> tuple:
    return (row["sampling"], row["method"], row["participant"], row["seed"])


def repair_key(row: dict[str, Any]) -> tuple:
    return (row["condition"], row["seed"])


def cli_rows(
    tmp_path: Path, name: str, args: list[str], *, progress: list[str] | None = None
) -> list[dict[str, Any]]:
    """The rows ``bench`` wrote to its results file; ``progress`` gets its progress lines
    (none with ``--json``, which it is given otherwise)."""
    results = tmp_path / f"{name}.jsonl"
    quiet = [] if progress is not None else ["--json"]
    code, _, err = run_cli([*args, "--results", str(results), *quiet])
    assert code == 0, err
    if progress is not None:
        progress.extend(line for line in err.splitlines() if line.startswith("domain"))
    return rows_of(results)


@pytest.fixture(scope="module")
def participant() -> Path:
    return require_data("cairo_2d_sim", "participant_1")


@pytest.fixture(scope="module")
def repair_data() -> Path:
    return require_data("cairo_lfd", "cup_pour_repair")


@pytest.fixture(scope="module")
def ipd_serial(participant: Path, tmp_path_factory) -> list[dict[str, Any]]:
    tmp = tmp_path_factory.mktemp("ipd")
    return cli_rows(tmp, "serial", [*IPD_TINY, "--demos", str(participant), "--workers", "1"])


def test_ipd_rows_are_the_same_serial_on_workers_and_in_process(
    ipd_serial, participant: Path, tmp_path: Path
) -> None:
    assert len(ipd_serial) == 4
    co = [r for r in ipd_serial if r["method"] == "co"]
    assert all(not r["success"] and r["samples"] == 30 for r in co)  # the budget, not a clock
    assert all("within 30 iterations" in r["reason"] for r in co)
    assert all(r["success"] for r in ipd_serial if r["method"] == "oo")
    lines: list[str] = []
    args = [*IPD_TINY, "--demos", str(participant), "--workers", "2"]
    workers = cli_rows(tmp_path, "w2", args, progress=lines)
    same_rows(ipd_serial, workers, ipd_key)
    assert lines == [f"domain 2: {done}/4 plans" for done in range(1, 5)]  # in any order
    # the same command with more trials resumes: only the new trials run
    results = tmp_path / "w2.jsonl"
    more = with_option(args, "--trials", "3")
    code, _, err = run_cli([*more, "--results", str(results), "--resume"])
    assert code == 0, err
    lines = [line for line in err.splitlines() if line.startswith("domain")]
    assert lines == [f"domain 2: {done}/6 plans" for done in (4, 5, 6)]  # 4 from the file
    assert len(rows_of(results)) == 6 and rows_of(results)[:4] == workers
    other = with_option(args, "--segment-iterations", "40")
    code, _, err = run_cli([*other, "--results", str(results), "--resume"])
    assert code != 0 and str(results) in err
    assert "segment_iterations: 30 there, 40 here" in err
    # the in-process API (benchmarks/ipd_tables.py) gives the very same trials
    cases = ipd.domain2_cases(participant)
    trials = ipd.run_trials(
        2, cases, trials=2, only=["biased OO", "uniform CO"], segment_iterations=30
    )
    same_rows(ipd_serial, [ipd.trial_json(t) for t in trials], ipd_key)


def test_repair_rows_are_the_same_serial_and_on_workers(repair_data: Path, tmp_path) -> None:
    base = [*REPAIR_TINY, "--data", str(repair_data)]
    serial = cli_rows(tmp_path, "serial", [*base, "--workers", "1"])
    # written as they finish: Constrained (4 demos, the costlier model) was started first
    assert [repair_key(r) for r in serial] == [
        ("Constrained", 0),
        ("Constrained", 1),
        ("Baseline", 0),
        ("Baseline", 1),
    ]
    same_rows(serial, cli_rows(tmp_path, "w2", [*base, "--workers", "2"]), repair_key)


def test_an_interrupted_sweep_resumes_where_it_stopped(tmp_path: Path) -> None:
    results = tmp_path / "sweep.jsonl"
    seen: list[tuple] = []
    interrupt = [True]
    settings = {"scale": 3}

    def worker(given: dict[str, Any], keys: list[tuple]) -> list[dict[str, Any]]:
        seen.extend(keys)
        if ("b", 1) in keys and interrupt:
            interrupt.clear()
            raise KeyboardInterrupt  # the sweep stops here the first time
        return [{"name": k[0], "seed": k[1], "value": given["scale"] * k[1]} for k in keys]

    keys = [(name, seed) for name in "ab" for seed in range(3)]
    sweep = Sweep("toy", settings, keys, worker, lambda row: (row["name"], row["seed"]))
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, results=results)
    assert len(rows_of(results)) == 4  # a0 a1 a2 b0 were written as they finished
    with results.open("a") as handle:
        handle.write('{"name": "b", "se')  # killed in the middle of a line
    seen.clear()
    counts: list[tuple[int, int]] = []
    rows = run_sweep(
        sweep, results=results, resume=True, progress=lambda d, t: counts.append((d, t))
    )
    assert seen == [("b", 1), ("b", 2)]  # only what the file did not hold
    assert counts == [(4, 6), (5, 6), (6, 6)]
    assert [(r["name"], r["seed"], r["value"]) for r in rows] == [
        (k[0], k[1], 3 * k[1]) for k in keys
    ]
    assert rows_of(results)[-1] == {"name": "b", "seed": 2, "value": 6}  # the torn line is gone
    seen.clear()
    assert run_sweep(sweep, results=results, resume=True) == rows and not seen


def test_a_results_file_of_other_settings_is_refused(tmp_path: Path) -> None:
    results = tmp_path / "sweep.jsonl"

    def toy(settings: dict[str, Any]) -> Sweep:
        def worker(given: dict[str, Any], keys: list[tuple]) -> list[dict[str, Any]]:
            return [{"seed": k[0], "budget": given["budget"]} for k in keys]

        return Sweep("toy", settings, [(0,), (1,)], worker, lambda row: (row["seed"],))

    run_sweep(toy({"budget": 30}), results=results)
    with pytest.raises(SweepResultsError, match="already holds a sweep's results") as stop:
        run_sweep(toy({"budget": 30}), results=results)
    assert stop.value.path == results
    with pytest.raises(SweepResultsError, match="budget: 30 there, 50 here") as stop:
        run_sweep(toy({"budget": 50}), results=results, resume=True)
    assert str(results) in str(stop.value)
    rows = run_sweep(toy({"budget": 50}), results=results, overwrite=True)
    assert [r["budget"] for r in rows] == [50, 50] and len(rows_of(results)) == 2


def test_keys_of_one_group_run_as_one_task() -> None:
    calls: list[list[tuple]] = []

    def worker(settings: dict[str, Any], keys: list[tuple]) -> list[dict[str, Any]]:
        calls.append(keys)
        return [{"condition": k[0], "seed": k[1]} for k in keys]

    keys = [(name, seed) for name in ("Baseline", "Constrained") for seed in range(2)]
    sweep = Sweep("toy", {}, keys, worker, lambda r: (r["condition"], r["seed"]), lambda k: k[0])
    rows = run_sweep(sweep, executor=Executor(workers=1))
    assert calls == [keys[:2], keys[2:]] and [(r["condition"], r["seed"]) for r in rows] == keys
    calls.clear()  # the costlier group starts first; the rows keep the keys' order
    demos = {"Baseline": 3, "Constrained": 4}
    rows = run_sweep(sweep._replace(cost_of=lambda k: demos[k[0]]))
    assert calls == [keys[2:], keys[:2]] and [(r["condition"], r["seed"]) for r in rows] == keys


def test_sweep_options_are_checked_before_any_work(monkeypatch, tmp_path: Path) -> None:
    cases = [
        (["--resume"], "--resume and --overwrite need --results FILE"),
        (["--workers", "2", "--ray"], "--workers (local processes) or --ray"),
        (["--results", str(tmp_path / "r"), "--resume", "--overwrite"], "not both"),
    ]
    for args, message in cases:
        code, _, err = run_cli(["bench", "repair", *args])
        assert code != 0 and message in err
    monkeypatch.setitem(sys.modules, "ray", None)  # Ray not installed: bench still imports
    code, _, err = run_cli(["bench", "ipd", "--domain", "2", "--ray", "auto"])
    assert code != 0 and "pip install 'arc-editor[cluster]'" in err


def test_a_tree_search_needs_a_budget() -> None:
    from arc_editor.domains.agent2d.space import AgentSpace

    space = AgentSpace()
    start, goal = np.array([10.0, 10.0, 0.0]), np.array([20.0, 20.0, 0.0])
    with pytest.raises(PlanningError, match="needs a time_limit, a max_iterations or both"):
        plan_tree(
            space,
            frozenset(),
            start,
            goal,
            sampler=uniform_sampler(space),
            rng=np.random.default_rng(0),
            time_limit=None,
            step=1.0,
            margin=0.0,
        )


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray", reason="Ray is the [cluster] extra")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_ray_gives_the_same_rows(
    ray_cluster, ipd_serial, participant: Path, repair_data: Path, tmp_path: Path
) -> None:
    on_ray = cli_rows(tmp_path, "ipd", [*IPD_TINY, "--demos", str(participant), "--ray"])
    same_rows(ipd_serial, on_ray, ipd_key)
    assert ray_cluster.is_initialized()  # the sweep used the cluster it found, and left it up
    # a fresh model per trial, learnt with the trial's seed, on Ray as in process
    args = [*REPAIR_TINY, "--data", str(repair_data), "--model-per-trial", "--ray"]
    on_ray = cli_rows(tmp_path, "repair", args)
    header = json.loads((tmp_path / "repair.jsonl").read_text().splitlines()[0])
    _, results = repair.run_benchmark(
        repair.load_repair_data(repair_data),
        trials=2,
        params=LearningParameters.from_json(header["settings"]["params"]),
        only=["Baseline", "Constrained"],
        model_per_trial=True,
    )
    in_process = [
        {"condition": r.name, "demos": r.demos, "build_s": r.build_s, **t}
        for r in results
        for t in r.trials
    ]
    same_rows(on_ray, in_process, repair_key)
