"""Ship-motion prediction (paper Section IV.A, eqs. (16)-(21); docs/paper-corrections.md §5).

AR order selection on one common row set, least-squares refit, forecast (20) and the
landing-window search of Remark 3.
"""

from shipland.prediction.ar import (
    ARModel,
    PredictionError,
    fit_ar,
    forecast_ar,
    information_criterion,
    lag_matrix,
    rss_by_order,
)
from shipland.prediction.window import (
    PredictionCycle,
    WindowResult,
    find_landing_window,
    prediction_times,
)

__all__ = [
    "ARModel",
    "PredictionCycle",
    "PredictionError",
    "WindowResult",
    "find_landing_window",
    "fit_ar",
    "forecast_ar",
    "information_criterion",
    "lag_matrix",
    "prediction_times",
    "rss_by_order",
]
