"""
``baxter_ctrl view BAG``: a recorded run in the browser, served on 127.0.0.1 only, no ROS.

The page shows the arm (the URDF's visuals, posed by `ArmModel` at the recorded joint
angles), the constraint plane (line, point) as placed at the start of tracking, the
desired tool path, the followed one up to the time shown (green where the constraint
error was within `scene.TOLERANCE_MM`, red elsewhere), ``C`` and the tool, and a time
slider with a play button.

Library: viser (PyPI), a Python server with a prebuilt three.js client made for robot
and 3-D data: scene nodes in a tree (the URDF's links), meshes, line segments, GUI
sliders, served by the process that holds the data. Its wheel is 3.5 MB; with the
dependencies this venv lacked (websockets, msgspec, trimesh, imageio, rich, requests,
tqdm, ...) 6.1 MB to download and 29 MB installed, against a 1.7 GB venv. Weighed
against it: plotly (9.8 MB download, 75 MB installed) writes an offline HTML page, but
its 3-D frames are a chart's, with no scene tree to pose links in; a static three.js page
(the npm package vendored, served by http.server with the run as JSON) adds no Python
dependency but is a hand-written viewer in JavaScript to maintain. viser is maintained,
made for this, and keeps all of it in Python.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import time

import numpy as np
import pinocchio as pin

from .analysis import collect, read_records, run_config
from .bagio import check_bag_directory
from ..errors import BagError
from ..factory import build_constrained_arm, constraint_plane
from ..model.constrained_jacobian import CONSTRAINT_POINT, TOOL
from ..model.urdf_tree import rpy_matrix, urdf_visuals, UrdfVisual
from ..runtime.scene import (CONSTRAINT_COLOR, constraint_shape, ConstraintShape,
                             DESIRED_COLOR, GREEN, RED, TOLERANCE_MM, TOOL_COLOR)

HOST = '127.0.0.1'
MAX_FRAMES = 400
"""At most this many poses of the arm on the slider (evenly spaced joint states)."""
PLAY_STEP_S = 0.05


@dataclass(frozen=True)
class RunScene:
    """What the page shows of a run (base frame ``B``; F frames, L links with visuals)."""

    name: str
    times_s: np.ndarray                  # (F,) since the first tracked joint state [s]
    links: tuple[str, ...]               # (L,)
    link_positions_m: np.ndarray         # (F, L, 3)
    link_wxyz: np.ndarray                # (F, L, 4) unit quaternions, w first
    tool_m: np.ndarray                   # (F, 3)
    constraint_point_m: np.ndarray       # (F, 3)
    within_tolerance: np.ndarray         # (F,) bool: constraint error <= TOLERANCE_MM
    desired_path_m: np.ndarray           # (n, 3) as the controller published it
    constraint: ConstraintShape
    visuals: tuple[UrdfVisual, ...]
    max_constraint_error_mm: float


def load_run_scene(bag: str | Path, config_file: str | None = None,
                   max_frames: int = MAX_FRAMES) -> RunScene:
    """Read a run's joint states and desired path; pose the arm at up to ``max_frames``."""
    path = check_bag_directory(bag)
    config = run_config(path, config_file)
    records, _ = read_records(path)
    data = collect(records, list(config.joints), config.joint_state_topic,
                   config.command_topic)
    if not data.states:
        raise BagError(f'{path}: no joint states of the arm on {config.joint_state_topic}')
    stamps = np.array(sorted(data.states), dtype=np.int64)
    if data.actual:                      # the tracked part of the run
        first, last = data.actual[0][0], data.actual[-1][0]
        stamps = stamps[(stamps >= first) & (stamps <= last)]
    system = build_constrained_arm(config)
    arm = system.arm
    anchor = constraint_plane(config, system,
                              system.evaluate(data.states[int(stamps[0])][0], False))
    visuals = tuple(urdf_visuals())
    links = tuple(dict.fromkeys(v.link for v in visuals))
    chosen = stamps[np.unique(np.linspace(0, stamps.size - 1, min(max_frames, stamps.size))
                              .round().astype(int))]
    positions, wxyz, tool, point = [], [], [], []
    for stamp in chosen:
        state = arm.compute(data.states[int(stamp)][0])
        placements = [state.placement(link) for link in links]
        positions.append([p.translation for p in placements])
        wxyz.append([np.roll(pin.Quaternion(p.rotation).coeffs(), 1) for p in placements])
        tool.append(state.position(TOOL))
        point.append(state.position(CONSTRAINT_POINT))
    point = np.array(point)
    error_mm = np.abs((point - anchor.p_C0) @ anchor.H_B.T).max(axis=1) * 1e3
    desired = np.array([p for _, p in data.desired]) if data.desired else np.zeros((0, 3))
    return RunScene(path.name, (chosen - chosen[0]) * 1e-9, links, np.array(positions),
                    np.array(wxyz), np.array(tool), point, error_mm <= TOLERANCE_MM, desired,
                    constraint_shape(anchor), visuals, float(error_mm.max()))


def visual_mesh(visual: UrdfVisual, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Return (vertices (V, 3) in the link frame [m], faces (F, 3)) of a URDF visual."""
    if visual.shape == 'sphere':
        vertices, faces = _sphere(visual.size[0], segments)
    elif visual.shape == 'cylinder':
        vertices, faces = _cylinder(visual.size[0], visual.size[1], segments)
    else:
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        vertices = corners * np.asarray(visual.size) / 2
        faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                          [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return vertices @ rpy_matrix(visual.rpy).T + np.asarray(visual.xyz), faces


def _cylinder(radius: float, length: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Along z, centred on the origin (URDF's cylinder)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a), np.zeros(n)], axis=1)
    vertices = np.vstack([ring - [0, 0, length / 2], ring + [0, 0, length / 2],
                          [[0, 0, -length / 2], [0, 0, length / 2]]])
    i, j = np.arange(n), (np.arange(n) + 1) % n
    faces = np.vstack([np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1),
                       np.stack([np.full(n, 2 * n), j, i], 1),
                       np.stack([np.full(n, 2 * n + 1), n + i, n + j], 1)])
    return vertices, faces


def _sphere(radius: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    rows = n // 2
    theta = np.linspace(0, np.pi, rows + 1)[:, None]
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)[None, :]
    vertices = radius * np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                                  np.cos(theta) * np.ones_like(phi)], axis=-1).reshape(-1, 3)
    faces = []
    for r in range(rows):
        for c in range(n):
            a, b = r * n + c, r * n + (c + 1) % n
            faces += [[a, a + n, b + n], [a, b + n, b]]
    return vertices, np.array(faces)


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgba[:3])


def _segments(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1], points[1:]], axis=1) if len(points) > 1 else \
        np.zeros((0, 2, 3))


def serve(run: RunScene, port: int = 8080, log=print, stop=None) -> None:
    """Serve ``run`` on http://127.0.0.1:``port`` until Ctrl-C (or ``stop()`` is true)."""
    import viser
    server = viser.ViserServer(host=HOST, port=port, label=f'baxter_ctrl view {run.name}',
                               verbose=False)
    scene = server.scene
    scene.set_up_direction('+z')
    scene.add_grid('/grid', width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
    frames = {link: scene.add_frame(f'/arm/{link}', show_axes=False) for link in run.links}
    for i, visual in enumerate(run.visuals):
        vertices, faces = visual_mesh(visual)
        scene.add_mesh_simple(f'/arm/{visual.link}/visual_{i}', vertices, faces,
                              color=_rgb(visual.rgba))
    shape = run.constraint
    if shape.kind == 'plane':
        scene.add_mesh_simple('/constraint', shape.vertices_m, np.array([[0, 1, 2], [0, 2, 3]]),
                              color=_rgb(CONSTRAINT_COLOR), opacity=CONSTRAINT_COLOR[3],
                              side='double')
    elif shape.kind == 'line':
        scene.add_line_segments('/constraint', shape.vertices_m[None], _rgb(CONSTRAINT_COLOR),
                                thickness=4.0, thickness_units='screen')
    else:
        scene.add_icosphere('/constraint', radius=0.03, color=_rgb(CONSTRAINT_COLOR),
                            opacity=CONSTRAINT_COLOR[3], position=shape.center_m)
    if len(run.desired_path_m) > 1:
        scene.add_line_segments('/desired_path', _segments(run.desired_path_m),
                                _rgb(DESIRED_COLOR), thickness=2.0, thickness_units='screen')
    point = scene.add_icosphere('/constraint_point', radius=0.012, color=_rgb(GREEN))
    tool = scene.add_icosphere('/tool', radius=0.012, color=_rgb(TOOL_COLOR))
    flag_colors = np.where(run.within_tolerance[:, None], _rgb(GREEN), _rgb(RED)).astype(np.uint8)
    followed = scene.add_line_segments('/followed_path', np.zeros((1, 2, 3)), _rgb(GREEN),
                                       thickness=3.0, thickness_units='screen')
    gui = server.gui
    gui.add_markdown(f'**{run.name}**: {run.times_s[-1]:.1f} s, max constraint error '
                     f'{run.max_constraint_error_mm:.4f} mm (green: within {TOLERANCE_MM:g} '
                     'mm). Blue: desired path.')
    step = float(np.median(np.diff(run.times_s))) if run.times_s.size > 1 else 0.1
    slider = gui.add_slider('time [s]', min=0.0, max=float(run.times_s[-1]), step=step,
                            initial_value=float(run.times_s[-1]))
    playing = gui.add_checkbox('play', initial_value=False)

    def show(t_s: float) -> None:
        k = int(np.clip(np.searchsorted(run.times_s, t_s, side='right') - 1, 0,
                        run.times_s.size - 1))
        with server.atomic():
            for j, link in enumerate(run.links):
                frames[link].position = run.link_positions_m[k, j]
                frames[link].wxyz = run.link_wxyz[k, j]
            point.position = run.constraint_point_m[k]
            point.color = _rgb(GREEN if run.within_tolerance[k] else RED)
            tool.position = run.tool_m[k]
            if k > 0:
                followed.points = _segments(run.tool_m[:k + 1])
                followed.colors = np.repeat(flag_colors[1:k + 1, None], 2, axis=1)
    slider.on_update(lambda _: show(slider.value))
    show(slider.value)
    center = 0.5 * (run.link_positions_m.reshape(-1, 3).mean(axis=0) + run.tool_m.mean(axis=0))
    server.initial_camera.look_at = center
    server.initial_camera.position = center + np.array([0.45, -0.75, 0.45])
    server.initial_camera.up = (0.0, 0.0, 1.0)
    log(f'view: {run.name} on http://{HOST}:{server.get_port()} (Ctrl-C to stop)')
    try:
        while stop is None or not stop():
            time.sleep(PLAY_STEP_S)
            if playing.value:                  # real time, from the start again at the end
                t_s = slider.value + PLAY_STEP_S
                slider.value = t_s if t_s <= run.times_s[-1] else 0.0
    finally:
        server.stop()
