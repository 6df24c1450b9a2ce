"""
visualization_msgs/MarkerArray of a `Scene`: the start plane, ``C``, the tool, both paths.

`marker_specs` says what is drawn (one marker per namespace, id 0, in ``right_arm_mount``);
`marker_array` builds the message from it, and `serialize_marker_array` writes the same
message's CDR bytes straight from the NumPy arrays, which is what the node publishes: with
2 x 2000 path points, rclpy's conversion of the Python message took 3-4 ms, longer than a
500 Hz period, and the writer below takes about 0.1 ms. test/test_markers.py checks that
rclpy reads these bytes back as the message `marker_array` builds (rclpy's own
``serialize_message`` gives the same bytes but for the padding, which it leaves unset).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..interface import BASE_FRAME
from ..runtime.scene import (CONSTRAINT_COLOR, DESIRED_COLOR, GREEN, RED, RGBA, Scene,
                             TOOL_COLOR)

LINE_WIDTH_M = 0.002
SPHERE_DIAMETER_M = 0.02
_IDENTITY = (0.0, 0.0, 0.0, 1.0)           # quaternion x, y, z, w


class MarkerSpec(NamedTuple):
    """One marker: namespace, `Marker` type, pose position [m], scale, colour, points."""

    ns: str
    marker_type: int
    position_m: tuple[float, float, float]
    scale: tuple[float, float, float]
    color: RGBA
    points_m: np.ndarray                  # (n, 3) float64
    colors: np.ndarray                    # (n, 4) float32, or (0, 4): one colour


_NO_POINTS = np.zeros((0, 3))
_NO_COLORS = np.zeros((0, 4), dtype=np.float32)


def _sphere(ns: str, center_m: np.ndarray, diameter_m: float, color: RGBA) -> MarkerSpec:
    return MarkerSpec(ns, Marker.SPHERE, tuple(float(x) for x in center_m),
                      (diameter_m,) * 3, color, _NO_POINTS, _NO_COLORS)


def marker_specs(scene: Scene) -> list[MarkerSpec]:
    """Return the markers of ``scene``: constraint, C, tool, desired and followed path."""
    shape = scene.constraint
    origin = (0.0, 0.0, 0.0)
    if shape.kind == 'plane':
        constraint = MarkerSpec('constraint', Marker.TRIANGLE_LIST, origin, (1.0, 1.0, 1.0),
                                CONSTRAINT_COLOR, shape.triangles_m(), _NO_COLORS)
    elif shape.kind == 'line':
        constraint = MarkerSpec('constraint', Marker.LINE_LIST, origin,
                                (2 * LINE_WIDTH_M, 0.0, 0.0), CONSTRAINT_COLOR,
                                shape.vertices_m, _NO_COLORS)
    else:
        constraint = _sphere('constraint', shape.center_m, 3 * SPHERE_DIAMETER_M,
                             CONSTRAINT_COLOR)
    flags = scene.followed_within_tolerance
    colors = np.where(flags[:, None], np.float32(GREEN), np.float32(RED)).astype(np.float32)
    return [
        constraint,
        _sphere('constraint_point', scene.constraint_point_m, SPHERE_DIAMETER_M,
                GREEN if scene.within_tolerance else RED),
        _sphere('tool', scene.tool_m, SPHERE_DIAMETER_M, TOOL_COLOR),
        MarkerSpec('desired_path', Marker.LINE_STRIP, origin, (LINE_WIDTH_M, 0.0, 0.0),
                   DESIRED_COLOR, scene.desired_path_m, _NO_COLORS),
        MarkerSpec('followed_path', Marker.LINE_STRIP, origin, (LINE_WIDTH_M, 0.0, 0.0),
                   GREEN, scene.followed_path_m, colors.reshape(-1, 4)),
    ]


def marker_array(specs: list[MarkerSpec], stamp: Time, frame: str = BASE_FRAME) -> MarkerArray:
    """Build the MarkerArray of ``specs`` (every marker ADD, id 0, never expiring)."""
    markers = []
    for spec in specs:
        marker = Marker(ns=spec.ns, id=0, type=spec.marker_type, action=Marker.ADD)
        marker.header.stamp = stamp
        marker.header.frame_id = frame
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = \
            spec.position_m
        marker.pose.orientation.w = 1.0
        marker.scale.x, marker.scale.y, marker.scale.z = spec.scale
        marker.color = ColorRGBA(r=spec.color[0], g=spec.color[1], b=spec.color[2],
                                 a=spec.color[3])
        marker.points = [Point(x=x, y=y, z=z) for x, y, z in spec.points_m.tolist()]
        marker.colors = [ColorRGBA(r=r, g=g, b=b, a=a) for r, g, b, a in spec.colors.tolist()]
        markers.append(marker)
    return MarkerArray(markers=markers)


class _CdrWriter:
    """Little-endian CDR (the encapsulation rmw uses); offsets align from after the header."""

    def __init__(self) -> None:
        self.buffer = bytearray(b'\x00\x01\x00\x00')

    def _align(self, size: int) -> None:
        self.buffer += bytes(-(len(self.buffer) - 4) % size)

    def pack(self, fmt: str, align: int, *values) -> None:
        self._align(align)
        self.buffer += struct.pack('<' + fmt, *values)

    def string(self, text: str) -> None:
        data = text.encode() + b'\x00'
        self.pack('I', 4, len(data))
        self.buffer += data

    def sequence(self, array: np.ndarray, align: int) -> None:
        self.pack('I', 4, len(array))
        if len(array):
            self._align(align)
            self.buffer += array.tobytes()


def serialize_marker_array(specs: list[MarkerSpec], sec: int, nanosec: int,
                           frame: str = BASE_FRAME) -> bytes:
    """Return the CDR bytes of ``marker_array(specs, Time(sec, nanosec), frame)``."""
    w = _CdrWriter()
    w.pack('I', 4, len(specs))
    for spec in specs:
        w.pack('iI', 4, sec, nanosec)                              # header
        w.string(frame)
        w.string(spec.ns)
        w.pack('iii', 4, 0, spec.marker_type, Marker.ADD)                  # id, type, action
        w.pack('7d', 8, *spec.position_m, *_IDENTITY)               # pose
        w.pack('3d', 8, *spec.scale)
        w.pack('4f', 4, *spec.color)
        w.pack('iI?', 4, 0, 0, False)                               # lifetime, frame_locked
        w.sequence(np.ascontiguousarray(spec.points_m, dtype='<f8'), 8)
        w.sequence(np.ascontiguousarray(spec.colors, dtype='<f4'), 4)
        w.string('')                                                # texture_resource
        w.pack('iI', 4, 0, 0)                                       # texture: header,
        w.string('')
        w.string('')                                                # format,
        w.pack('I', 4, 0)                                           # data
        w.pack('I', 4, 0)                                           # uv_coordinates
        w.string('')                                                # text
        w.string('')                                                # mesh_resource
        w.string('')                                                # mesh_file: filename,
        w.pack('I', 4, 0)                                           # data
        w.pack('?', 1, False)                                       # mesh_use_embedded...
    return bytes(w.buffer)
