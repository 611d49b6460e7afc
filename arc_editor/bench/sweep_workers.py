"""What a sweep's worker process does with the keys of ``bench ipd`` and ``bench repair``.

Workers get the sweep's JSON settings and a few keys (:mod:`arc_editor.bench.sweep`), never
objects: a learnt model does not pickle cheaply (``Sawyer`` holds a ``threading.local``, OMPL
objects do not pickle at all), and paths and settings are all a Ray node needs. Each worker
process builds what a key needs — a participant's planning problem, a repair data set, its
oracle and learnt models — once, in a module-level cache keyed by the settings that define it
(loky and Ray reuse their processes for many trials). Every trial's randomness comes from its
key's seed, so a row is the same whichever process ran it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.bench import ipd, repair
from arc_editor.bench.sweep import Key, Row, Sweep
from arc_editor.constraints import ConstraintSet
from arc_editor.demos.datasets import Task, find_task
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.robot import Sawyer

_CACHE: dict[str, Any] = {}
"""This process's built objects, keyed by the JSON of what defines them."""


def _cached(what: str, defined_by: Any, build: Any) -> Any:
    key = what + json.dumps(defined_by, sort_keys=True)
    if key not in _CACHE:
        _CACHE[key] = build()
    return _CACHE[key]


def _robot() -> Sawyer:
    return _cached("robot", None, Sawyer)


def clear_cache() -> None:
    """Forget this process's models (tests; a long-lived process switching data sets)."""
    _CACHE.clear()


# ------------------------------------------------------------------------------ bench ipd


def ipd_source(demos: str | Path | None, data: str | Path | None, task: str) -> dict[str, str]:
    """Where a worker finds the demonstrations: a ``--demos`` directory, or task ``task`` of a
    data directory (absolute paths: a Ray node must see the same ones)."""
    if demos is not None:
        return {"demos": str(Path(demos).resolve())}
    return {"data": str(Path(str(data)).resolve()), "task": task}


def open_ipd_source(source: dict[str, str]) -> Path | Task:
    if "demos" in source:
        return Path(source["demos"])
    return find_task(source["data"], source["task"])


def ipd_settings(
    domain: int,
    source: dict[str, str],
    *,
    gold: str | None,
    seed: int,
    segment_time: float | None,
    segment_iterations: int | None,
    keep_paths: bool = False,
) -> dict[str, Any]:
    """The settings that define a ``bench ipd`` row (the results file's header)."""
    return {
        "domain": domain,
        "source": source,
        "gold": None if gold is None else str(Path(gold).resolve()),
        "seed": seed,
        "segment_time": segment_time,
        "segment_iterations": ipd.segment_budget(domain, segment_time, segment_iterations),
        "keep_paths": keep_paths,
    }


def ipd_case(settings: dict[str, Any], participant: str, narrow_gap: bool | None) -> ipd.Case:
    """One participant's model under one scene variant, built once per process."""

    def build() -> ipd.Case:
        source = open_ipd_source(settings["source"])
        if settings["domain"] == 2:
            found = ipd.domain2_cases(source, gold=settings["gold"], participants=[participant])
        else:
            found = ipd.domain3_cases(
                source,
                robot=_robot(),
                gold=settings["gold"],
                seed=settings["seed"],
                participants=[participant],
                narrow_gaps=[bool(narrow_gap)],
            )
        return found[0]

    defined_by = [settings["domain"], settings["source"], settings["gold"], settings["seed"]]
    return _cached("ipd case", [*defined_by, participant, narrow_gap], build)


def ipd_worker(settings: dict[str, Any], keys: list[Key]) -> list[Row]:
    """The rows (:func:`arc_editor.bench.ipd.trial_json`) of ``keys`` (:func:`ipd_key`)."""
    rows = []
    for sampling, method, narrow_gap, participant, seed in keys:
        condition = ipd.IpdCondition(sampling, method, narrow_gap)
        plan_settings = ipd.domain_settings(
            settings["domain"], condition, settings["segment_time"], settings["segment_iterations"]
        )
        trial = ipd.run_trial(
            ipd_case(settings, participant, narrow_gap),
            condition,
            seed,
            plan_settings,
            keep_paths=settings["keep_paths"],
        )
        rows.append(ipd.trial_json(trial))
    return rows


def ipd_key(row: Row) -> Key:
    """A trial's identity: (sampling, method, narrow gap, participant, seed)."""
    return (row["sampling"], row["method"], row["narrow_gap"], row["participant"], row["seed"])


def ipd_keys(
    domain: int, participants: list[str], *, trials: int, seed: int, only: list[str] | None
) -> list[Key]:
    """The keys of :func:`arc_editor.bench.ipd.run_trials`'s trials, in its order (condition,
    participant, trial), with its seeds."""
    ordered = sorted(participants)
    return [
        (c.sampling, c.method, c.narrow_gap, name, ipd.trial_seed(seed, ordered.index(name), t))
        for c in ipd.select_conditions(domain, only)
        for name in participants
        for t in range(trials)
    ]


def ipd_sweep(
    settings: dict[str, Any],
    participants: list[str],
    *,
    trials: int,
    only: list[str] | None = None,
) -> Sweep:
    keys = ipd_keys(
        settings["domain"], participants, trials=trials, seed=settings["seed"], only=only
    )
    return Sweep("ipd", settings, keys, ipd_worker, ipd_key)


def trial_from_json(row: Row) -> ipd.Trial:
    """The :class:`~arc_editor.bench.ipd.Trial` of a row."""

    def array(name: str) -> Any:
        return None if row.get(name) is None else np.asarray(row[name], dtype=float)

    return ipd.Trial(
        row["participant"],
        ipd.IpdCondition(row["sampling"], row["method"], row["narrow_gap"]),
        row["seed"],
        row["success"],
        row["reason"],
        row["planning_time_s"],
        row["path_length"],
        row["path_length_q"],
        row["a2s"],
        row["a2f"],
        row["samples"],
        array("task_path"),
        array("nodes"),
    )


# --------------------------------------------------------------------------- bench repair


def repair_settings(
    data: str | Path,
    task: str,
    constraints: ConstraintSet,
    *,
    params: LearningParameters | None = None,
    scene: str | Path | None = None,
    model_per_trial: bool = False,
    keep_paths: bool = False,
) -> dict[str, Any]:
    """The settings that define a ``bench repair`` row: the data, the constraints as used (an
    edited or fitted set travels as its JSON), the learning parameters and the scene."""
    return {
        "data": str(Path(data).resolve()),
        "task": task,
        "constraints": constraints.to_json(),
        "params": (params or LearningParameters()).to_json(),
        "scene": None if scene is None else str(Path(scene).resolve()),
        "model_per_trial": model_per_trial,
        "keep_paths": keep_paths,
    }


def _repair_context(settings: dict[str, Any]) -> tuple[repair.RepairData, Any, Any]:
    def build() -> tuple[repair.RepairData, Any, Any]:
        from dataclasses import replace

        from arc_editor.scene import load_scene

        data = repair.load_repair_data(find_task(settings["data"], settings["task"]))
        data = replace(data, constraints=ConstraintSet.from_json(settings["constraints"]))
        scene = load_scene(settings["scene"]) if settings["scene"] else None
        return data, repair.oracle_from_good_demos(data.good), scene

    defined_by = [settings["data"], settings["task"], settings["constraints"], settings["scene"]]
    return _cached("repair data", defined_by, build)


def repair_worker(settings: dict[str, Any], keys: list[Key]) -> list[Row]:
    """The rows (a :func:`~arc_editor.bench.repair.judge_trial` trial with its condition, its
    number of demonstrations and its model's build time) of ``keys`` (condition, seed)."""
    data, oracle, scene = _repair_context(settings)
    demos = dict(repair.conditions(data))
    params = LearningParameters.from_json(settings["params"])
    rows = []
    for name, seed in keys:
        model_seed = seed if settings["model_per_trial"] else 0

        def build(name: str = name, model_seed: int = model_seed) -> tuple[Any, float]:
            return repair.build_condition(
                demos[name], data.constraints, robot=_robot(), params=params, seed=model_seed
            )

        if settings["model_per_trial"]:
            skill, build_s = build()  # used once: not worth keeping
        else:
            skill, build_s = _cached("repair model", [settings, name, model_seed], build)
        trial = repair.judge_trial(
            skill,
            oracle,
            robot=_robot(),
            seed=seed,
            scene=scene,
            keep_paths=settings["keep_paths"],
        )
        rows.append({"condition": name, "demos": len(demos[name]), "build_s": build_s, **trial})
    return rows


def repair_key(row: Row) -> Key:
    return (row["condition"], row["seed"])


def repair_sweep(
    settings: dict[str, Any], demos: dict[str, int], *, trials: int, only: list[str] | None = None
) -> Sweep:
    """The trials of the conditions ``demos`` (name → number of demonstrations; or those of
    ``only``); with one model per condition, a condition's trials run as one task (its model is
    learnt once). Learning takes longer the more demonstrations: those start first."""
    keys: list[Key] = [
        (name, seed) for name in demos if only is None or name in only for seed in range(trials)
    ]
    group = None if settings["model_per_trial"] else (lambda key: key[0])
    return Sweep("repair", settings, keys, repair_worker, repair_key, group, lambda k: demos[k[0]])
