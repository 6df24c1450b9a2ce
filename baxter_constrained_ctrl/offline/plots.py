"""
The paper's figures from a recorded run, as PNG files.

The tool path (Fig. 6), both indices (Fig. 8), the constraint velocity (Fig. 9) and the
tracking error per axis (Fig. 10).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..bagtools.analysis import analyze_run, collect, run_config
from ..bagtools.bagio import read_bag
from ..interface import BASE_FRAME


def plot_run(bag: str | Path, directory: str | Path, config_file: str | None = None) -> list:
    """Write the four figures of ``bag`` into ``directory``; return their paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    config = run_config(bag, config_file)
    _, series = analyze_run(collect(read_bag(bag), list(config.joints),
                                    config.joint_state_topic, config.resolved_command_topic),
                            config)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    t = series['times_s'] - series['times_s'][0]
    files = []

    def save(fig, name):
        path = out / name
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(str(path))

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection='3d')
    d, a = series['desired_m'] * 1e3, series['actual_m'] * 1e3
    ax.plot(d[:, 0], d[:, 1], d[:, 2], '--', color='tab:blue', label='desired')
    ax.plot(a[:, 0], a[:, 1], a[:, 2], color='tab:red', lw=0.8, label='actual')
    ax.set_xlabel('x [mm]')
    ax.set_ylabel('y [mm]')
    ax.set_zlabel('z [mm]')
    ax.set_title(f'Tool path in {BASE_FRAME} (Fig. 6)')
    ax.legend()
    save(fig, 'fig6_path.png')

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    top.plot(t, series['w_M'], color='tab:green')
    top.set_ylabel('w_M [m³]')
    bottom.plot(t, series['w_C'], color='tab:purple')
    bottom.set_ylabel('w_C')
    bottom.set_xlabel('t [s]')
    top.set_title('Manipulability indices (Fig. 8)')
    save(fig, 'fig8_manipulability.png')

    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, series['constraint_velocity_mm_s'], color='tab:orange')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('n · v_C [mm/s]')
    ax.set_title('Constraint velocity from the recorded joint velocities (Fig. 9)')
    save(fig, 'fig9_constraint_velocity.png')

    fig, ax = plt.subplots(figsize=(7, 3.5))
    te = series['error_times_s'] - series['times_s'][0]
    errors = np.asarray(series['errors_mm'])
    for k, axis in enumerate('xyz'):
        ax.plot(te, errors[:, k], lw=0.8, label=f'e_{axis}')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('error [mm]')
    ax.set_title('Tracking error per axis (Fig. 10)')
    ax.legend()
    save(fig, 'fig10_error.png')
    return files
