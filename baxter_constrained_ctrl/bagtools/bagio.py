"""
rosbag2 bags as Jazzy writes them: a directory with ``metadata.yaml`` and an MCAP file.

Writing and reading use `rosbags` (storage ``mcap``, serialization ``cdr``, rosbag2
metadata version 9 with topic types and offered QoS profiles). A live recorder hands
already serialised CDR bytes to `BagWriter.write`; the offline simulation serialises
the same message types with the ``ros2_jazzy`` typestore, so both bags hold the same
topics and are analysed by the same tool.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator, NamedTuple

from mcap.records import Channel, Footer, Message as McapMessage, Schema
from mcap.stream_reader import StreamReader
import numpy as np
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime)
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from ..errors import BagError, InvalidParameter
from ..interface import (BASE_FRAME, COMMAND_MESSAGES, COMMAND_TOPICS, JOINT_STATE_TOPIC,
                         ROBOT_DESCRIPTION_TOPIC, TOPIC_TYPES)
from ..params.schema import load_yaml, read_text

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
BAXTER_MESSAGES = {
    'baxter_core_msgs/msg/JointCommand':
        'int32 mode\nfloat64[] command\nstring[] names\nint32 POSITION_MODE=1\n'
        'int32 VELOCITY_MODE=2\nint32 TORQUE_MODE=3\nint32 RAW_POSITION_MODE=4\n',
    'baxter_core_msgs/msg/AssemblyState':
        'bool ready\nbool enabled\nbool stopped\nbool error\nuint8 estop_button\n'
        'uint8 ESTOP_BUTTON_UNPRESSED=0\nuint8 ESTOP_BUTTON_PRESSED=1\n'
        'uint8 ESTOP_BUTTON_UNKNOWN=2\nuint8 ESTOP_BUTTON_RELEASED=3\nuint8 estop_source\n'
        'uint8 ESTOP_SOURCE_NONE=0\nuint8 ESTOP_SOURCE_USER=1\nuint8 ESTOP_SOURCE_UNKNOWN=2\n'
        'uint8 ESTOP_SOURCE_FAULT=3\nuint8 ESTOP_SOURCE_BRAIN=4\n',
}
"""Rethink's two messages (interfaces/baxter_core_msgs), which the Jazzy typestore lacks."""
PACKAGE_MESSAGES = {
    'baxter_constrained_ctrl_msgs/msg/GoalRecord':
        'string goal_id\nint64 first_stamp_ns\nint64 last_stamp_ns\nint32 error_code\n'
        'string error_string\nfloat64 max_error\nfloat64 rms_error\n'
        'float64 max_constraint_error\nfloat64 w_m\nfloat64 w_c\nuint32 fallbacks\n',
}
"""This package's messages that bags hold (interfaces/baxter_constrained_ctrl_msgs)."""
for _name, _text in {**BAXTER_MESSAGES, **PACKAGE_MESSAGES}.items():
    TYPESTORE.register(get_types_from_msg(_text, _name))


def topics_for(config) -> dict[str, str]:
    """
    Return every topic a run with ``config`` records, with its type: the one owner.

    The joint-state and command topics are the run's own (remapped by its parameters),
    the command in the type its ``command_type`` publishes; the rest as in
    `interface.TOPIC_TYPES`.
    """
    defaults = (JOINT_STATE_TOPIC, *COMMAND_TOPICS.values())
    topics = {topic: kind for topic, kind in TOPIC_TYPES.items() if topic not in defaults}
    topics[config.joint_state_topic] = 'sensor_msgs/msg/JointState'
    topics[config.resolved_command_topic] = COMMAND_MESSAGES[config.command_type]
    return topics


BAG_FORMAT_VERSION = 2
"""What a bag of this package holds: 2 = parameters.yaml holds every parameter of the run.

A bag without ``bag_info.yaml`` (version 1) may lack the parameters added since; they are
read as the run had them then (`analysis.run_config`)."""
BAG_INFO = 'bag_info.yaml'


def write_bag_info(bag: str | Path) -> None:
    """Write ``bag_info.yaml`` (the format version) into the bag directory ``bag``."""
    (Path(bag) / BAG_INFO).write_text(f'format_version: {BAG_FORMAT_VERSION}\n')


def bag_format_version(bag: str | Path) -> int:
    """Return the format version of the bag directory ``bag`` (1 without ``bag_info.yaml``)."""
    path = Path(bag) / BAG_INFO
    if not path.is_file():
        return 1
    try:
        version = load_yaml(read_text(path, 'bag info'), str(path)).get('format_version')
    except (InvalidParameter, AttributeError):
        version = None
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise BagError(f'{path}: expected format_version: <a whole number>, got '
                       f'{path.read_text(errors="replace")[:80]!r}')
    return version


LATCHED_TOPICS = frozenset({ROBOT_DESCRIPTION_TOPIC, '/tf_static'})
"""Topics published once, transient local: a late subscriber (or a bag player) gets them."""

_INFINITE = QosTime(sec=9223372036, nsec=854775807)


def qos(reliable: bool = True, depth: int = 10, latched: bool = False) -> Qos:
    """Return a keep-last QoS profile as metadata.yaml has it: volatile, or transient local."""
    return Qos(history=QosHistory.KEEP_LAST, depth=depth,
               reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               deadline=_INFINITE, lifespan=_INFINITE,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=_INFINITE,
               avoid_ros_namespace_conventions=False)


LIVE_CHUNK_S = 0.5
"""Data span [s] of one MCAP chunk in a live recording: what a killed recorder can lose."""


class BagWriter:
    """
    Write CDR messages of `interface.TOPIC_TYPES` to a new rosbag2 MCAP directory.

    close() finalises.

    rosbags keeps a chunk in memory until it holds 1 MiB (about 10 s of a demo), so a
    recording that is killed leaves nothing readable. With ``chunk_s`` the chunk is
    closed and the file flushed once it spans ``chunk_s`` seconds of receive time: a
    killed recording keeps all but its last ``chunk_s``.
    """

    def __init__(self, path: str | Path, topics: dict[str, str] | None = None,
                 chunk_s: float | None = None) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'{self.path} exists already; rosbag2 writes into a new directory')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.open()
        except WriterError as exc:
            raise BagError(f'cannot create bag {self.path}: {exc}') from None
        self._connections = {
            topic: self._writer.add_connection(topic, msgtype, typestore=TYPESTORE,
                                               offered_qos_profiles=[qos(
                                                   latched=topic in LATCHED_TOPICS)])
            for topic, msgtype in (topics or TOPIC_TYPES).items()}
        self.count = 0
        self._closed = False
        self._chunk_ns = None if chunk_s is None else int(chunk_s * 1e9)
        self._chunk_start_ns = None
        self._storage = self._writer.storage
        if not all(hasattr(self._storage, a) for a in ('close_chunk', 'chunk', 'bio')):
            self._chunk_ns = None          # another rosbags: its own chunk size

    def write(self, topic: str, timestamp_ns: int, cdr: bytes) -> None:
        """Append one serialised message received at ``timestamp_ns`` [ns]."""
        timestamp_ns = int(timestamp_ns)
        self._writer.write(self._connections[topic], timestamp_ns, cdr)
        self.count += 1
        if self._chunk_ns is not None:
            if self._chunk_start_ns is None:
                self._chunk_start_ns = timestamp_ns
            elif timestamp_ns - self._chunk_start_ns >= self._chunk_ns:
                if self._storage.chunk.bio.tell():  # not closed by rosbags just now (1 MiB)
                    self._storage.close_chunk()    # the MCAP chunk record, then its index
                    self._storage.bio.flush()
                self._chunk_start_ns = None

    def write_message(self, topic: str, timestamp_ns: int, msg) -> None:
        """Serialise a `TYPESTORE` message and append it."""
        self.write(topic, timestamp_ns,
                   TYPESTORE.serialize_cdr(msg, self._connections[topic].msgtype))

    def close(self) -> None:
        """Write the MCAP summary and metadata.yaml (safe to call twice)."""
        if not self._closed:
            self._closed = True
            self._writer.close()

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class BagMessage(NamedTuple):
    """One message read back: topic, deserialised message, receive time [ns]."""

    topic: str
    msg: object
    timestamp_ns: int


def check_bag_directory(path: str | Path) -> Path:
    """Return ``path`` if it looks like a rosbag2 MCAP bag (a directory with .mcap files)."""
    path = Path(path)
    if not path.is_dir():
        raise BagError(f'{path} is not a directory (a rosbag2 bag is one)')
    if not any(path.glob('*.mcap')):
        raise BagError(f'{path}: no .mcap file in it (not a rosbag2 MCAP bag)')
    return path


class RawMessage(NamedTuple):
    """One message read back serialised: topic, type, CDR bytes, receive time [ns]."""

    topic: str
    msgtype: str
    data: bytes
    timestamp_ns: int


METADATA_MAX_BYTES = 16 << 20
"""A bag's metadata.yaml is at most 16 MiB (a day-long recording's is some kilobytes)."""


def read_bag(path: str | Path, topics: list[str] | None = None) -> Iterator[BagMessage]:
    """
    Yield the messages of a rosbag2 directory in time order; `BagError` if unreadable.

    A bag whose recording was cut off (no MCAP summary, or no metadata.yaml) is read
    record by record up to where it ends, then `BagError` says where it stopped; an MCAP
    file that ends with its footer was closed, and is read without error.
    """
    path = Path(path)
    for message in read_raw_bag(path, topics):
        yield BagMessage(message.topic, _decode(path, message.data, message.msgtype,
                                                message.topic), message.timestamp_ns)


def read_raw_bag(path: str | Path, topics: list[str] | None = None) -> Iterator[RawMessage]:
    """
    Yield the serialised messages of a rosbag2 directory, as `read_bag` reads them.

    Its metadata.yaml is read by the package's YAML rules first (`params.load_yaml`).
    """
    path = Path(path)
    if not path.is_dir():
        raise BagError(f'{path} is not a directory (a rosbag2 bag is one)')
    if not (path / 'metadata.yaml').is_file():
        yield from _read_mcap_stream(path, topics, 'no metadata.yaml')
        return
    try:
        load_yaml(read_text(path / 'metadata.yaml', 'bag metadata file', METADATA_MAX_BYTES),
                  str(path / 'metadata.yaml'))
    except InvalidParameter as exc:
        raise BagError(str(exc)) from None
    try:
        with Reader(path) as reader:
            connections = [c for c in reader.connections
                           if topics is None or c.topic in topics]
            messages = reader.messages(connections=connections)
            for connection, timestamp, raw in messages:
                yield RawMessage(connection.topic, connection.msgtype, raw, timestamp)
    except ReaderError as exc:
        yield from _read_mcap_stream(path, topics, str(exc))
    except BagError:
        raise
    except Exception as exc:  # noqa: B902 - whatever a damaged file makes the reader raise
        raise BagError(f'{path}: truncated or corrupt bag ({type(exc).__name__}: {exc})') \
            from None


def read_until_damaged(messages: Iterator) -> tuple[list, str | None]:
    """Return the messages as far as they read, and why reading stopped (None: it did not)."""
    records, error = [], None
    try:
        for message in messages:
            records.append(message)
    except BagError as exc:
        if not records:
            raise
        error = str(exc)
    return records, error


def _decode(path: Path, raw: bytes, msgtype: str, topic: str):
    try:
        return TYPESTORE.deserialize_cdr(raw, msgtype)
    except Exception as exc:  # noqa: B902 - any decoding failure is a bad bag
        raise BagError(f'{path}: cannot decode a {msgtype} message on {topic}: {exc}') \
            from None


def _read_mcap_stream(path: Path, topics: list[str] | None, why: str) -> Iterator[RawMessage]:
    """Read MCAP records in file order until the data ends; then raise `BagError`."""
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagError(f'{path}: unreadable bag ({why}) and no .mcap file in it')
    schemas, channels, count, closed = {}, {}, 0, 0
    for file in files:
        try:
            with open(file, 'rb') as stream:
                for record in StreamReader(stream, skip_magic=False).records:
                    closed += isinstance(record, Footer)
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel):
                        channels[record.id] = (record.topic, schemas.get(record.schema_id))
                    elif isinstance(record, McapMessage):
                        topic, msgtype = channels[record.channel_id]
                        if topics is None or topic in topics:
                            count += 1
                            yield RawMessage(topic, msgtype, record.data, record.log_time)
        except BagError:
            raise
        except Exception as exc:  # noqa: B902 - whatever a damaged file makes the reader raise
            raise BagError(f'{path}: the bag is cut off or corrupt ({why}); read {count} '
                           f'messages of {file.name} before: {type(exc).__name__} {exc}') \
                from None
    if closed < len(files):
        raise BagError(f'{path}: the bag was not closed ({why}); read its {count} messages')


def _stamp(t_ns: int):
    Time = TYPESTORE.types['builtin_interfaces/msg/Time']
    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def _header(t_ns: int, frame: str = ''):
    return TYPESTORE.types['std_msgs/msg/Header'](stamp=_stamp(t_ns), frame_id=frame)


def joint_state(t_ns: int, names, position=(), velocity=()):
    """Build a sensor_msgs/JointState of the typestore."""
    return TYPESTORE.types['sensor_msgs/msg/JointState'](
        header=_header(t_ns), name=list(names), position=np.asarray(position, float),
        velocity=np.asarray(velocity, float), effort=np.zeros(0))


def point_stamped(t_ns: int, p, frame: str = BASE_FRAME):
    """Build a geometry_msgs/PointStamped of the typestore."""
    Point = TYPESTORE.types['geometry_msgs/msg/Point']
    return TYPESTORE.types['geometry_msgs/msg/PointStamped'](
        header=_header(t_ns, frame), point=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))


def float64_array(values):
    """Build a std_msgs/Float64MultiArray of the typestore (empty layout, like ROS)."""
    Layout = TYPESTORE.types['std_msgs/msg/MultiArrayLayout']
    return TYPESTORE.types['std_msgs/msg/Float64MultiArray'](
        layout=Layout(dim=[], data_offset=0), data=np.asarray(values, float))
