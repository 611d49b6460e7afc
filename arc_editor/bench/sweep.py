"""Benchmark sweeps that scale out and resume: keyed trials, a JSON-lines results file, executors.

A sweep is a list of trial *keys* (``bench ipd``: condition, participant, seed; ``bench repair``:
condition, seed) and a worker, a module-level function ``worker(settings, keys) -> rows``. Workers
receive keys and the sweep's JSON settings, never objects: each worker process builds what a key
needs (a learnt model, a planning problem) from the paths in the settings, once, and keeps it
(:mod:`arc_editor.bench.sweep_workers`). Every trial draws its randomness from its own key, so
the rows do not depend on where or in which order the trials ran: serially in this process,
on ``workers`` local processes (joblib's loky backend) or on a Ray cluster.

The results file (``--results``) holds a header line recording the settings and then one JSON line
per trial, appended (one ``write`` on an ``O_APPEND`` descriptor, then fsync) as each trial
finishes. An interrupted sweep resumes where it stopped: ``resume`` skips the keys already in the
file (a torn last line, from a kill mid-write, is dropped); a file from other settings is refused,
naming the file and the settings that differ, unless ``overwrite`` starts it again.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from arc_editor.errors import ArcEditorError, SweepResultsError
from arc_editor.fileio import atomic_write_bytes, read_bytes

Key = tuple[Any, ...]
"""A trial's identity: JSON scalars (strings, numbers, booleans, ``None``)."""
Row = dict[str, Any]
Worker = Callable[[dict[str, Any], list[Key]], list[Row]]
"""``worker(settings, keys)``: one row per key, in order; must be importable (module level)."""

HEADER = "arc_editor_sweep"
FORMAT = 1
CLUSTER_HINT = "pip install 'arc-editor[cluster]'"


class Sweep(NamedTuple):
    """What to run: the keys (in report order), how to run one, and what defines the rows."""

    kind: str
    settings: dict[str, Any]
    """JSON values that define the rows (paths, seeds, budgets); the results file's header."""
    keys: list[Key]
    worker: Worker
    key_of: Callable[[Row], Key]
    """The key of a row (to resume and to order the rows)."""
    group_of: Callable[[Key], Any] | None = None
    """Keys with the same group run as one task (they share an expensive model); ``None``: each
    key is its own task."""
    cost_of: Callable[[Key], float] | None = None
    """A key's rough cost: the costliest tasks start first, so the last to finish is a cheap
    one (``None``: in key order)."""


class Executor(NamedTuple):
    """Where the trials run: ``workers`` local processes (1: serially in this process), or on
    Ray when ``ray`` is not ``None`` (``""``: ``ray.init()``'s default, a local Ray or
    ``$RAY_ADDRESS``; else the cluster address)."""

    workers: int = 1
    ray: str | None = None


def default_workers() -> int:
    """All cores (``os.cpu_count()``; 1 if unknown)."""
    return os.cpu_count() or 1


def _canonical(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists), to compare with a file's."""
    return json.loads(json.dumps(value, allow_nan=False))


def _line(payload: Any) -> bytes:
    return (json.dumps(payload, allow_nan=False, separators=(",", ":")) + "\n").encode()


def _header(kind: str, settings: dict[str, Any]) -> dict[str, Any]:
    return {HEADER: kind, "format": FORMAT, "settings": settings}


def _differences(mine: dict[str, Any], theirs: Any) -> str:
    if not isinstance(theirs, dict):
        return "no settings recorded"
    names = sorted(set(mine) | set(theirs), key=str)
    return "; ".join(
        f"{name}: {json.dumps(theirs.get(name))} there, {json.dumps(mine.get(name))} here"
        for name in names
        if mine.get(name) != theirs.get(name)
    )


def read_results(path: str | Path, kind: str, settings: dict[str, Any]) -> list[Row]:
    """The rows of a results file written with these ``settings``; drops a torn last line.

    Raises:
        SweepResultsError: not a results file of ``kind``, other settings, or a bad line.
    """
    path = Path(path)
    data = read_bytes(path, error=SweepResultsError)
    complete = data[: data.rfind(b"\n") + 1]
    if len(complete) < len(data):  # killed mid-write: the torn line never counted
        with open(path, "r+b") as handle:
            handle.truncate(len(complete))
    lines = complete.decode("utf-8", errors="replace").splitlines()
    try:
        header = json.loads(lines[0]) if lines else None
    except json.JSONDecodeError:
        header = None
    if not isinstance(header, dict) or header.get(HEADER) != kind:
        raise SweepResultsError(
            path,
            "line 1",
            f"a `bench {kind}` results file header (give another --results file, "
            "or --overwrite to replace this one)",
        )
    wanted = _canonical(settings)
    if header.get("format") != FORMAT or header.get("settings") != wanted:
        differences = _differences(wanted, header.get("settings"))
        raise SweepResultsError(
            path,
            "",
            f"was written by a sweep with other settings ({differences}); resume it with "
            "those, give another --results file, or --overwrite to discard it",
        )
    rows = []
    for number, text in enumerate(lines[1:], start=2):
        try:
            row = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SweepResultsError(
                path, f"line {number}", f"a JSON trial row ({exc.msg})"
            ) from exc
        if not isinstance(row, dict):
            raise SweepResultsError(path, f"line {number}", "a JSON object (one trial)")
        rows.append(row)
    return rows


def open_results(
    path: str | Path, kind: str, settings: dict[str, Any], *, resume: bool, overwrite: bool
) -> list[Row]:
    """Make ``path`` ready to take rows; the rows it already holds when resuming.

    Raises:
        SweepResultsError: the file exists and neither ``resume`` nor ``overwrite`` is given, or
            it cannot be resumed (:func:`read_results`).
    """
    path = Path(path)
    if resume and overwrite:
        raise ArcEditorError("--resume continues a results file, --overwrite discards it: not both")
    if path.exists() and not overwrite:
        if not resume:
            raise SweepResultsError(
                path,
                "",
                "already holds a sweep's results: give --resume to continue it, or --overwrite "
                "to start again",
            )
        return read_results(path, kind, settings)
    atomic_write_bytes(path, _line(_header(kind, _canonical(settings))))
    return []


def append_row(fd: int, row: Row) -> None:
    """One row as one line, in one ``write`` on an ``O_APPEND`` descriptor, then fsync."""
    data = memoryview(_line(row))
    while data:
        data = data[os.write(fd, data) :]
    os.fsync(fd)


def _tasks(sweep: Sweep, keys: Sequence[Key]) -> list[list[Key]]:
    if sweep.group_of is None:
        tasks = [[key] for key in keys]
    else:
        groups: dict[Any, list[Key]] = {}
        for key in keys:
            groups.setdefault(sweep.group_of(key), []).append(key)
        tasks = list(groups.values())
    if sweep.cost_of is not None:
        cost_of = sweep.cost_of
        tasks.sort(key=lambda task: -sum(cost_of(key) for key in task))  # stable: ties in order
    return tasks


def _loky(worker: Worker, settings: dict[str, Any], tasks: list[list[Key]], n: int) -> Iterator:
    from joblib import Parallel, delayed

    parallel = Parallel(
        n_jobs=min(n, len(tasks)), backend="loky", batch_size=1, return_as="generator_unordered"
    )
    yield from parallel(delayed(worker)(settings, task) for task in tasks)


def _ray(
    worker: Worker, settings: dict[str, Any], tasks: list[list[Key]], address: str
) -> Iterator:
    try:
        import ray
    except ImportError:
        raise ArcEditorError(f"--ray needs Ray, which is not installed: {CLUSTER_HINT}") from None
    started = not ray.is_initialized()
    if started:  # workers' own output stays on their nodes: stdout is the --json document's
        ray.init(address=address or None, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(worker)
    shared = ray.put(settings)
    pending = [remote.remote(shared, task) for task in tasks]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def _completed(sweep: Sweep, tasks: list[list[Key]], executor: Executor) -> Iterable[list[Row]]:
    if not tasks:
        return []
    if executor.ray is not None:
        return _ray(sweep.worker, sweep.settings, tasks, executor.ray)
    if executor.workers < 1:
        raise ArcEditorError(f"workers must be at least 1, got {executor.workers}")
    if executor.workers == 1 or len(tasks) == 1:
        return (sweep.worker(sweep.settings, task) for task in tasks)
    return _loky(sweep.worker, sweep.settings, tasks, executor.workers)


def run_sweep(
    sweep: Sweep,
    *,
    executor: Executor | None = None,
    results: str | Path | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[Row]:
    """Every key's row, in the order of ``sweep.keys``, whatever order the trials finished in.

    ``progress(done, total)`` counts finished trials (those resumed from the file first).

    Raises:
        SweepResultsError: ``results`` cannot be started or resumed (see :func:`open_results`).
        ArcEditorError: ``--ray`` without Ray installed, or a bad executor.
    """
    executor = executor or Executor()
    order = {key: index for index, key in enumerate(sweep.keys)}
    if len(order) != len(sweep.keys):
        raise ArcEditorError(f"the {sweep.kind} sweep repeats a trial key")
    found: dict[Key, Row] = {}
    if results is not None:
        for row in open_results(
            results, sweep.kind, sweep.settings, resume=resume, overwrite=overwrite
        ):
            key = tuple(sweep.key_of(row))
            if key in order:  # rows of keys not asked for now stay in the file, unreported
                found[key] = row
    elif resume or overwrite:
        raise ArcEditorError("--resume and --overwrite need a --results FILE")
    total = len(sweep.keys)
    if progress:
        progress(len(found), total)
    pending = [key for key in sweep.keys if key not in found]
    fd = None if results is None else os.open(results, os.O_WRONLY | os.O_APPEND)
    try:
        for rows in _completed(sweep, _tasks(sweep, pending), executor):
            for row in rows:
                key = tuple(sweep.key_of(row))
                found[key] = row
                if fd is not None:
                    append_row(fd, row)
            if progress:
                progress(len(found), total)
    finally:
        if fd is not None:
            os.close(fd)
    return sorted(found.values(), key=lambda row: order[tuple(sweep.key_of(row))])
