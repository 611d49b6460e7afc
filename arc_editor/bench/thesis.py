"""The thesis's published figures, in one place, each named by the table or figure it is from.

The benchmarks print them beside ours; nothing is computed from them. Keys of the Chapter 4
tables are ``(sampling, method)`` (Domain II) and ``(sampling, narrow-gap object, method)``
(Domain III); every value is the thesis's mean over its trials.
"""

from __future__ import annotations

from typing import Any


def _row(success: float, pl: float, a2s: float, a2f: float, pt: float) -> dict[str, float]:
    """One row of a Chapter 4 table, by column."""
    return {"success": success, "pl": pl, "a2s": a2s, "a2f": a2f, "pt": pt}


# Table 2.2 (skill repair, pouring): success % per condition.
TABLE_2_2_REPAIR_SUCCESS: dict[str, int] = {
    "Baseline": 0,
    "+7 good": 40,
    "+14 good": 60,
    "+21 good": 70,
    "+28 good": 60,
    "Constrained": 100,
}

# Table 4.2 (Domain II, 2D agent; 50 trials × 5 subjects): success %, PL px, A2S, A2F %, PT s.
TABLE_4_2_DOMAIN2: dict[tuple[str, str], dict[str, Any]] = {
    ("biased", "kf"): _row(100, 13758.11, 21957.74, 91.0, 0.58),
    ("biased", "co"): _row(18.4, 16223.32, 50390.76, 95.0, 2.05),
    ("biased", "oo"): _row(100, 13400.16, 18242.04, 93.3, 0.68),
    ("uniform", "kf"): _row(100, 14387.65, 21938.00, 94.2, 0.59),
    ("uniform", "co"): _row(30, 16682.55, 82589.71, 96.0, 5.67),
    ("uniform", "oo"): _row(100, 13693.93, 19794.15, 96.2, 0.92),
}

# Table 4.3 (Domain III, Sawyer pouring; 25 trials × 5 participants): success %, PL m, A2S,
# A2F %, PT s.
TABLE_4_3_DOMAIN3: dict[tuple[str, bool, str], dict[str, Any]] = {
    ("biased", True, "kf"): _row(2.4, 12.51, 1488.36, 69.65, 43.49),
    ("biased", True, "co"): _row(20.8, 26.38, 8961.26, 99.76, 49.93),
    ("biased", True, "oo"): _row(96.0, 10.06, 1218.68, 99.99, 44.18),
    ("biased", False, "kf"): _row(11.2, 11.57, 1285.38, 75.09, 41.46),
    ("biased", False, "co"): _row(27.2, 24.22, 7434.85, 99.89, 48.51),
    ("biased", False, "oo"): _row(100, 9.99, 1188.09, 99.94, 42.79),
    ("uniform", True, "kf"): _row(0.8, 21.15, 2686.66, 82.28, 94.57),
    ("uniform", True, "co"): _row(4.0, 63.10, 21921.38, 99.77, 86.69),
    ("uniform", True, "oo"): _row(88.0, 12.23, 1474.80, 99.98, 50.50),
    ("uniform", False, "kf"): _row(0.8, 18.01, 2798.93, 63.27, 75.75),
    ("uniform", False, "co"): _row(4.8, 58.84, 18547.05, 99.77, 92.30),
    ("uniform", False, "oo"): _row(99.2, 10.50, 1247.61, 99.98, 45.40),
}

# Tables 4.2 / 4.3: how the thesis ran them, for the header printed above ours.
TABLES_4_2_4_3_SETUP = "thesis: 50×5 / 25×5 trials, 16-core desktop"

# Fig. 4.12 (Domain I): "sampling 1000 constraint-compliant points" per run.
FIG_4_12_COUNT = 1000

# Fig. 4.12a/b (Domain I): what the thesis's curves show, per condition.
FIG_4_12_TRENDS: dict[str, str] = {
    "upright": "thesis Fig. 4.12a: even 20 % biased seeds nearly halve the time; more bias, less",
    "glue": "thesis Fig. 4.12b: same trend, much longer times (capped at 1000 s)",
}
