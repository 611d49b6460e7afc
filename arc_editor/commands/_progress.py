"""One tqdm bar per stage of a long job (``progress(stage, done, total)`` callbacks), on stderr."""

from __future__ import annotations

from collections.abc import Callable

from tqdm import tqdm


def stage_progress(
    enabled: bool, unit: str = "it"
) -> tuple[Callable[[str, int, int], None], Callable[[], None]]:
    """``(update, close)``: ``update(stage, done, total)`` moves that stage's bar (made on first
    use), ``close()`` ends them all. Disabled, both do nothing."""
    bars: dict[str, tqdm] = {}

    def update(stage: str, done: int, total: int) -> None:
        if not enabled:
            return
        bar = bars.get(stage)
        if bar is None:
            bar = bars[stage] = tqdm(total=total, desc=stage, unit=unit, leave=False)
        bar.update(done - bar.n)

    def close() -> None:
        for bar in bars.values():
            bar.close()

    return update, close
