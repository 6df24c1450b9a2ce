"""The per-period metrics, one named value each (`interface.Metric`), on ``~/metrics``."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..interface import Metric, theta_dot_metrics


def period_metrics(w_M: float, w_C: float, constraint_velocity_m_s: float, error_m: np.ndarray,
                   step_time_s: float, input_age_s: float, t_s: float, alpha: float,
                   fallbacks: int, joints: Sequence[str], theta_dot: np.ndarray, *,
                   constraint_error_m: float = 0.0, prediction_lag_s: float = 0.0,
                   start_state_age_s: float = 0.0, paused_s: float = 0.0) -> dict:
    """
    Return the metrics of one period (names carry their units).

    ``constraint_error_m`` is ``max |g|`` of the measured pose against the start plane
    (section 9), ``prediction_lag_s`` the ``Delta t`` the state was predicted over (11),
    ``start_state_age_s`` how much older the joint state tracking started from is (so a
    replay finds the start pose, and with it the anchor), ``paused_s`` how long the run's
    task clock has stood still (so a replay puts the periods on the loop's clock).
    """
    M = Metric
    return {
        M.START_STATE_AGE_MS: float(start_state_age_s) * 1e3,
        M.CONSTRAINT_ERROR_MM: float(constraint_error_m) * 1e3,
        M.PREDICTION_LAG_MS: float(prediction_lag_s) * 1e3,
        M.W_M: float(w_M), M.W_C: float(w_C),
        M.CONSTRAINT_VELOCITY_MM_S: float(constraint_velocity_m_s) * 1e3,
        M.ERROR_X_MM: float(error_m[0]) * 1e3, M.ERROR_Y_MM: float(error_m[1]) * 1e3,
        M.ERROR_Z_MM: float(error_m[2]) * 1e3,
        M.ERROR_NORM_MM: float(np.linalg.norm(error_m)) * 1e3,
        M.STEP_TIME_MS: step_time_s * 1e3, M.INPUT_AGE_MS: input_age_s * 1e3, M.T_S: t_s,
        M.ALPHA: float(alpha), M.FALLBACKS: float(fallbacks), M.PAUSED_S: float(paused_s),
        **{name: float(v) for name, v in zip(theta_dot_metrics(joints), theta_dot)},
    }
