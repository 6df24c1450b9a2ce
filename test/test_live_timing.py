"""The statistics of bench --node: command gaps on the controller's clock, late shares, floor."""

from baxter_constrained_ctrl.offline.live_timing import (command_gaps, floor_summary,
                                                         format_node_bench, late_share,
                                                         METRIC_KEYS, summarize)
import numpy as np
import pytest

T = 0.002


def columns(slots, lateness_ms=0.1, latency_ms=0.5, skipped=None):
    """Metrics of the periods that started in grid ``slots`` (0, 1, 2, ...)."""
    slots = np.asarray(slots, dtype=float)
    lateness = np.full(slots.size, lateness_ms)
    data = {k: np.zeros(slots.size) for k in METRIC_KEYS}
    data.update(period_lateness_ms=lateness, publish_latency_ms=np.full(slots.size, latency_ms),
                t_s=slots * T + lateness * 1e-3,
                skipped_periods=np.zeros(slots.size) if skipped is None else
                np.asarray(skipped, dtype=float))
    return data


def test_regular_periods_are_one_period_apart():
    gaps = command_gaps(columns(range(100)), T)
    assert gaps['max'] == pytest.approx(2.0)
    assert gaps['max_periods'] == pytest.approx(1.0)
    assert gaps['pairs_left_out'] == 0


def test_skipped_periods_make_a_gap_and_a_lost_metrics_message_is_left_out():
    # slots 0-4 ran; 5 and 6 skipped (the counter says so); 7-9 ran; 11's message is
    # there but 10's is not and nothing was skipped: lost on the way, not a gap
    slots = [0, 1, 2, 3, 4, 7, 8, 9, 11, 12]
    skipped = [0, 0, 0, 0, 0, 2, 2, 2, 2, 2]
    gaps = command_gaps(columns(slots, skipped=skipped), T)
    assert gaps['max_periods'] == pytest.approx(3.0)
    assert gaps['pairs_left_out'] == 1


def test_a_late_publication_widens_the_gap_after_the_one_before():
    data = columns(range(10))
    data['publish_latency_ms'][5] = 1.5               # 1 ms later than the others
    gaps = command_gaps(data, T)
    assert gaps['max'] == pytest.approx(3.0)
    assert gaps['max_periods'] == pytest.approx(1.5)


def test_a_skipped_period_counts_as_late():
    assert late_share(np.array([0.0, 0.3, 0.1]), 1, 2.0) == pytest.approx(2 / 4)


def test_the_floor_and_the_controller_are_judged_alike():
    floor = floor_summary({'rate_hz': 500.0, 'lateness_ms': [0.0, 0.3, 0.1], 'skipped': 1})
    assert floor['late_share'] == pytest.approx(0.5)
    assert floor['lateness']['max'] == pytest.approx(0.3)
    result = summarize(columns(range(10)), 500.0, 0.02)
    assert result['periods_measured'] == 10 and result['periods_expected'] == 10
    assert result['late_share'] == 0.0
    result['floor'] = floor
    text = format_node_bench(result)
    assert 'machine floor (bare deadline sleeper, run alone): late 50.00 % (1 skipped)' in text
    assert 'largest command gap: 1.00 periods' in text
    assert 'floor: as much fixed work' not in text
    floor = floor_summary({'rate_hz': 500.0, 'lateness_ms': [0.0, 0.1], 'skipped': 0,
                           'work_ms': [0.4, 2.5], 'work_target_ms': 0.4})
    assert floor['work']['max'] == pytest.approx(2.5) and floor['work_target_ms'] == 0.4
    result['floor'] = floor
    assert 'floor: as much fixed work  median   1.450 ms' in format_node_bench(result)
    # the same work paced, against its calibration back-to-back
    assert floor['work_paced_over_calibrated'] == pytest.approx(1.45 / 0.4)
    assert "floor's fixed work paced / back-to-back (calibrated to 0.400 ms): 3.62x" in (
        format_node_bench(result))
    result['controller_rss_mb'] = {'start': 300.0, 'middle': 301.5, 'end': 301.75, 'max': 302.0}
    assert ('controller memory (RSS): 300.0 MiB at the start, 301.5 halfway, 301.8 at the end '
            '(growth +1.75 MiB, over the second half +0.25 MiB), at most 302.0 MiB'
            ) in format_node_bench(result)


def test_fallbacks_are_counted_over_the_window_and_named_for_the_qp_only():
    data = columns(range(5))
    data['fallbacks'] = np.array([2.0, 2.0, 3.0, 3.0, 5.0])      # a running count
    data['error_norm_mm'] = np.array([0.5, 1.7, 0.9, 0.2, 0.1])
    result = summarize(data, 1.0 / T, 5 * T)
    assert result['fallbacks'] == 3 and result['max_error_mm'] == pytest.approx(1.7)
    # the count of the period before the window: a fallback in its first period counts
    assert summarize(data, 1.0 / T, 5 * T, fallbacks_before=1.0)['fallbacks'] == 4
    qp = format_node_bench({**result, 'controller': 'qp'})
    closed_form = format_node_bench({**result, 'controller': 'closed_form'})
    assert 'fallbacks' in qp and '3 of 5 periods' in qp
    assert 'fallbacks' not in closed_form and 'largest tracking error 1.700 mm' in closed_form


def test_the_offline_step_and_the_goal_are_reported_beside_the_live_one():
    result = summarize(columns(range(10)), 500.0, 0.02)
    step = {'median': 0.3, 'p99': 0.6, 'max': 0.7}
    result.update(offline={'step': step, 'step_paced': {**step, 'median': 0.5}},
                  live_over_offline_step=2.0, live_over_paced_step=1.2,
                  goal={'path_step': step, 'goal_step': step, 'path_periods': 4,
                        'goal_periods': 5, 'goal_over_path_step': 1.0,
                        'result': {'code': 'SUCCESSFUL'}, 'error': ''})
    text = format_node_bench(result)
    assert 'step offline, back-to-back median   0.300 ms' in text
    assert 'step offline, paced        median   0.500 ms' in text
    assert 'step median live / offline: 2.00x back-to-back, 1.20x paced to the rate' in text
    assert 'step, built-in path (4)' in text and 'step, goal active (5)' in text
    assert 'step median goal / path: 1.00x' in text and 'goal: SUCCESSFUL' in text
