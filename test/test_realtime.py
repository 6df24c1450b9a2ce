"""Real-time options: applied where permitted, one warning and no failure where not; the floor."""

import json
import os
from pathlib import Path
import subprocess
import sys
import threading

from baxter_constrained_ctrl.nodes.executors import configure_realtime
from baxter_constrained_ctrl.runtime import floor, realtime
from baxter_constrained_ctrl.runtime.floor import deadline_floor, FixedWork
from baxter_constrained_ctrl.runtime.realtime import apply_realtime, parse_cpus
import pytest


def refuse(*_):
    raise PermissionError(1, 'Operation not permitted')


class Logger:
    def __init__(self):
        self.warnings, self.infos = [], []

    def warning(self, text):
        self.warnings.append(text)

    def info(self, text):
        self.infos.append(text)


class FakeNode:
    def __init__(self):
        self.logger = Logger()

    def get_logger(self):
        return self.logger


def test_nothing_asked_nothing_done():
    assert apply_realtime(0, False, '') == []


def test_cpu_lists_read_as_linux_writes_them():
    assert parse_cpus('') == []
    assert parse_cpus('1') == [1]
    assert parse_cpus('0,2-3, 2') == [0, 2, 3]
    with pytest.raises(ValueError):
        parse_cpus('3-1')
    with pytest.raises(ValueError):
        parse_cpus('one')


def test_without_permission_one_warning_says_what_and_how_and_the_node_runs_on(monkeypatch):
    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    monkeypatch.setattr(realtime, 'lock_memory', lambda: 'mlockall refused (Cannot '
                        'allocate memory)')
    node = FakeNode()
    refused = configure_realtime(node, {'thread_priority': 40, 'lock_memory': True,
                                        'cpu_affinity': 'x'})
    assert refused == ['mlockall refused (Cannot allocate memory)',
                       "CPU affinity 'x' refused (invalid literal for int() with base 10: "
                       "'x')",
                       'SCHED_FIFO priority 40 refused (Operation not permitted)']
    assert len(node.logger.warnings) == 1
    warning = node.logger.warnings[0]
    assert warning.startswith('real-time scheduling not fully available, running on without '
                              'it: mlockall refused')
    for hint in ('rtprio 99', 'memlock unlimited', '--cap-add=sys_nice', '--ulimit rtprio=99',
                 '--ulimit memlock=-1', 'thread_priority: 0'):
        assert hint in warning


def test_where_permitted_the_thread_runs_under_sched_fifo():
    seen = {}

    def control_thread():
        seen['refused'] = apply_realtime(10, False, '')
        seen['policy'] = os.sched_getscheduler(0)
        seen['priority'] = os.sched_getparam(0).sched_priority
    thread = threading.Thread(target=control_thread)
    thread.start()
    thread.join()
    if seen['refused']:
        pytest.skip(f'not permitted here: {seen["refused"]}')
    assert (seen['policy'], seen['priority']) == (os.SCHED_FIFO, 10)
    assert os.sched_getscheduler(0) == os.SCHED_OTHER      # only that thread


class Clock:
    def __init__(self, wake_late_s):
        self.now, self.late = 50.0, list(wake_late_s)

    def __call__(self):
        return self.now

    def sleep(self, duration_s):
        self.now += duration_s + (self.late.pop(0) if self.late else 0.0)


def test_the_floor_measures_lateness_and_skips_on_the_controllers_grid():
    # at 100 Hz: on time, 1 ms late, 25 ms late (two periods skipped), on time ...
    clock = Clock([0.0, 1e-3, 25e-3])
    result = deadline_floor(100.0, 0.1, clock, clock.sleep)
    assert result['skipped'] == 2
    assert result['lateness_ms'][:4] == pytest.approx([0.0, 1.0, 5.0, 0.0], abs=1e-6)
    assert len(result['lateness_ms']) + result['skipped'] == 10


def test_the_floor_times_its_fixed_work_after_each_wake_up():
    clock = Clock([0.0, 25e-3, 0.0])          # the second wake-up skips two periods

    def work():                                # 0.4 ms, then 3 ms (a stretched one)
        clock.now += 3e-3 if len(calls) == 1 else 0.4e-3
        calls.append(clock.now)
    calls = []
    result = deadline_floor(100.0, 0.05, clock, clock.sleep, work=work)
    assert len(result['work_ms']) == len(result['lateness_ms']) == len(calls) == 3
    assert result['work_ms'] == pytest.approx([0.4, 3.0, 0.4], abs=1e-6)
    assert 'work_ms' not in deadline_floor(100.0, 0.02, clock, clock.sleep)


class PassClock:
    """Readings in pairs around a pass: 5 us each, but every fourth pass 1 ms (stretched)."""

    def __init__(self):
        self.now, self.calls = 0.0, 0

    def __call__(self):
        if self.calls % 2:                             # the end of a pass
            self.now += 1e-3 if (self.calls // 2) % 4 == 3 else 5e-6
        self.calls += 1
        return self.now


def test_the_fixed_work_is_calibrated_from_the_median_pass():
    # the median leaves out the stretched quarter (their mean would give 4 passes)
    assert FixedWork.calibrated(1e-3, PassClock()).repeats == 200
    assert FixedWork.calibrated(0.0, PassClock()).repeats == 1    # never no work at all
    assert FixedWork(3)._pass() == pytest.approx(sum(i % 97 for i in range(256)) * 1.0001)


def test_the_floor_runs_as_a_bare_script_of_the_standard_library():
    out = subprocess.run([sys.executable, str(Path(floor.__file__)), '--rate', '1000',
                          '--duration', '0.05', '--work-ms', '0.1'], capture_output=True,
                         text=True, check=True, timeout=30)
    result = json.loads(out.stdout)
    assert len(result['lateness_ms']) + result['skipped'] == 50
    assert len(result['work_ms']) == len(result['lateness_ms'])
    assert all(ms > 0.0 for ms in result['work_ms']) and result['work_target_ms'] == 0.1
    assert result['refused'] == []


def test_poll_idle_holds_a_zero_latency_request_open_or_says_why_not(tmp_path, monkeypatch):
    from baxter_constrained_ctrl.runtime import realtime
    request = tmp_path / 'cpu_dma_latency'
    request.write_bytes(b'')
    monkeypatch.setattr(realtime, 'CPU_DMA_LATENCY', str(request))
    monkeypatch.setattr(realtime, '_held_latency', [])
    assert realtime.poll_idle_cpus() == ''
    assert request.read_bytes() == b'\x00\x00\x00\x00'      # 0 us, held while open
    assert len(realtime._held_latency) == 1 and not realtime._held_latency[0].closed
    realtime._held_latency[0].close()
    monkeypatch.setattr(realtime, '_held_latency', [])
    monkeypatch.setattr(realtime, 'CPU_DMA_LATENCY', str(tmp_path / 'no' / 'such'))
    assert realtime.poll_idle_cpus().startswith(f"{tmp_path / 'no' / 'such'} refused (")
