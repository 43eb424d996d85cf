"""Analysis: barrier statistics, topology statistics, and the migration models.

The trap, SGR and random-walk models need no tissue; barrier statistics work on plain
arrays (for example the columns of a survey table). Plotting helpers live in
:mod:`intercalate.render.figures` (imports matplotlib).
"""

from __future__ import annotations

from .barriers import (
    ZERO_TOL,
    analyze_barriers,
    as_columns,
    barrier_density,
    bootstrap_tail,
    clean_barriers,
    compare_tail_models,
    fit_exponential_tail,
    fit_power_law_cutoff,
    prepare_barriers,
    survey_arrays,
    tail_goodness_of_fit,
    threshold_scan,
)
from .kmc import RegionsKMC
from .sgr import SGRModel, sgr_caging_time
from .topology import (
    aboav_weaire,
    barrier_vs_length,
    edge_length_statistics,
    merge_tissues,
    q_s_from_sides,
    qs_barrier_histogram,
    qs_statistics,
)
from .trap import (
    AccuracyWarning,
    CallableBarriers,
    EmpiricalBarriers,
    ExponentialBarriers,
    NoSteadyStateError,
    TrapModel,
    trap_caging_time,
    trap_caging_time_asymptotic,
    trap_correlation,
)
from .walks import CagedWalk, displacement_moments, non_gaussian_parameter

__all__ = [
    "ZERO_TOL",
    "analyze_barriers",
    "as_columns",
    "barrier_density",
    "bootstrap_tail",
    "clean_barriers",
    "compare_tail_models",
    "fit_exponential_tail",
    "fit_power_law_cutoff",
    "prepare_barriers",
    "survey_arrays",
    "tail_goodness_of_fit",
    "threshold_scan",
    "RegionsKMC",
    "SGRModel",
    "sgr_caging_time",
    "aboav_weaire",
    "barrier_vs_length",
    "edge_length_statistics",
    "merge_tissues",
    "q_s_from_sides",
    "qs_barrier_histogram",
    "qs_statistics",
    "AccuracyWarning",
    "CallableBarriers",
    "EmpiricalBarriers",
    "ExponentialBarriers",
    "NoSteadyStateError",
    "TrapModel",
    "trap_caging_time",
    "trap_caging_time_asymptotic",
    "trap_correlation",
    "CagedWalk",
    "displacement_moments",
    "non_gaussian_parameter",
]
