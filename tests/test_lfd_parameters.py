"""Learning parameters are checked where they are made, so a skill file or a caller cannot ask
reconstruction for 10³⁰⁰ path steps or a KDE for 10¹² samples."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from arc_editor.errors import LfdError
from arc_editor.lfd import LearningParameters


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("interpolation_step", 1e-300, "from 0.0001 to 1 rad"),
        ("interpolation_step", 2.0, "from 0.0001 to 1 rad"),
        ("interpolation_step", math.nan, "from 0.0001 to 1 rad"),
        ("interpolation_step", "0.01", "from 0.0001 to 1 rad"),
        ("bandwidth", 0.0, "from 1e-06 to 10 rad"),
        ("bandwidth", -0.008, "from 1e-06 to 10 rad"),
        ("bandwidth", math.inf, "from 1e-06 to 10 rad"),
        ("bandwidth", 10**400, "from 1e-06 to 10 rad"),  # too large for a float
        ("bandwidth", True, "from 1e-06 to 10 rad"),
        ("culling_threshold", -math.inf, "finite"),
        ("culling_threshold", None, "finite"),
        ("window", 0, "integer from 1"),
        ("window", 2.5, "integer from 1"),
        ("window", True, "integer from 1"),  # a bool is not a count
        ("interval", -1, "integer from 1"),
        ("relearn_samples", 10**12, "to 100000"),
        ("culling_samples", 0, "integer from 1"),
        ("reconstruction_samples", "50", "integer from 1"),
        ("drop_repeats", 1, "true or false"),
        ("relearn_unconstrained", "yes", "true or false"),
        ("dtw_passes", 0, "integer from 1 to 100"),
        ("keyframe_count", 0, "integer from 1"),
        ("keyframe_count", 2.5, "integer from 1"),
        ("boundary_rule", "before", '"both" or "after"'),
        ("inherit", None, '"boundary" or "segment"'),
        ("reference", -1, "index ≥ 0"),
        ("reference", False, "demo index"),
        ("reference", "middle", "demo index"),
    ],
)
def test_bad_value_is_an_lfd_error_naming_the_field(field: str, value: Any, words: str) -> None:
    with pytest.raises(LfdError) as info:
        LearningParameters(**{field: value})
    message = str(info.value)
    assert message.startswith(f"learning parameter {field}: expected")
    assert words in message


def test_from_json_checks_like_the_constructor() -> None:
    payload = LearningParameters().to_json()
    assert LearningParameters.from_json(payload) == LearningParameters()
    with pytest.raises(LfdError, match="interpolation_step"):
        LearningParameters.from_json({**payload, "interpolation_step": 1e-300})
    with pytest.raises(LfdError, match="unknown learning parameters"):
        LearningParameters.from_json({**payload, "step": 0.01})
    with pytest.raises(LfdError, match="a JSON object"):
        LearningParameters.from_json([0.01])  # type: ignore[arg-type]


def test_edge_values_are_kept_and_numpy_numbers_made_plain() -> None:
    params = LearningParameters(
        interpolation_step=1e-4,
        bandwidth=np.float64(10.0),
        window=np.int64(1),
        reconstruction_samples=100_000,
        reference=np.int64(0),
        culling_threshold=5,
    )
    assert params.interpolation_step == 1e-4 and params.reconstruction_samples == 100_000
    assert type(params.bandwidth) is float and type(params.window) is int
    assert type(params.reference) is int and type(params.culling_threshold) is float
    assert LearningParameters(interpolation_step=1.0).interpolation_step == 1.0


def test_long_values_are_cut_in_the_message() -> None:
    with pytest.raises(LfdError) as info:
        LearningParameters(reference="x" * 10_000)
    assert len(str(info.value)) < 200


def test_keyframe_count_sets_the_interval_from_the_aligned_length() -> None:
    assert LearningParameters(interval=20).interval_for(2000) == 20
    counted = LearningParameters(keyframe_count=20)
    assert counted.interval_for(2000) == 100
    assert counted.interval_for(7) == 1  # never below one step
    assert LearningParameters.from_json(counted.to_json()) == counted
