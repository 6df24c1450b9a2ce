"""
bagtools/bagio.py: rosbag2 MCAP bags written and read back, as Jazzy's tools read them.

The writer's bags are read with rosbags and mcap as well as our reader; a recording
killed mid-way keeps what its closed chunks hold.
"""

import signal
import subprocess
import sys

from baxter_constrained_ctrl.bagtools.bagio import BagWriter, joint_state, read_bag, topics_for
from baxter_constrained_ctrl.bagtools.recording import write_simulation_bag
from baxter_constrained_ctrl.errors import BagError
from baxter_constrained_ctrl.offline.simulation import simulate
from helpers import default_config
from mcap.reader import make_reader
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
import yaml


def test_written_bag_reads_back_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / 'bag'
    names = ['right_s0', 'right_s1']
    with BagWriter(bag) as writer:
        for i in range(50):
            t = 1_700_000_000_000_000_000 + i * 10_000_000
            writer.write_message('/robot/joint_states', t, joint_state(t, names, [0.1 * i, 2.0]))
    with Reader(bag) as reader:
        assert reader.message_count == 50
        assert [c.msgtype for c in reader.connections
                if c.topic == '/robot/joint_states'] == ['sensor_msgs/msg/JointState']
    positions = [m.msg.position[0] for m in read_bag(bag)]
    np.testing.assert_allclose(positions, 0.1 * np.arange(50))
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == 50
        assert reader.get_header().profile == 'ros2'


def test_metadata_is_what_rosbag2_jazzy_writes(tmp_path):
    config = default_config(duration=0.5)
    bag = tmp_path / 'sim'
    write_simulation_bag(bag, config, simulate(config, 'closed_form', keep_records=True))
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    expected = topics_for(config)            # the run's own topics, command as Float64
    assert set(topics) == set(expected)
    for name, entry in topics.items():
        meta = entry['topic_metadata']
        assert meta['type'] == expected[name] and meta['serialization_format'] == 'cdr'
        assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
        assert meta['type_description_hash'].startswith('RIHS01_')
    assert info['message_count'] == sum(t['message_count'] for t in topics.values())
    assert topics['/robot/joint_states']['message_count'] == 50
    assert info['duration']['nanoseconds'] == 490_000_000          # 50 samples, T = 10 ms
    assert info['relative_file_paths'] == ['sim.mcap']


KILLED_WRITER = """
import os, signal, sys
from baxter_constrained_ctrl.bagtools.bagio import BagWriter, joint_state
chunk_s = None if sys.argv[2] == 'none' else float(sys.argv[2])
writer = BagWriter(sys.argv[1], chunk_s=chunk_s)
for i in range(800):                               # 8 s of joint states at 100 Hz
    t = 1_700_000_000_000_000_000 + i * 10_000_000
    writer.write_message('/robot/joint_states', t, joint_state(t, ['right_s0'], [0.01 * i]))
os.kill(os.getpid(), signal.SIGKILL)               # as a killed demo: no close, no flush
"""


@pytest.mark.parametrize('chunk_s', [None, 0.5])
def test_a_killed_recording_keeps_all_but_its_last_chunk(tmp_path, chunk_s):
    bag = tmp_path / 'bag'
    run = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(bag), str(chunk_s).lower()])
    assert run.returncode == -signal.SIGKILL
    read = []
    with pytest.raises(BagError, match='not closed|cut off'):
        for m in read_bag(bag):
            read.append(m.msg.position[0])
    if chunk_s is None:
        assert read == []             # rosbags' 1 MiB chunk: 8 s of a recording lost whole
    else:
        assert len(read) >= 800 - 100 * chunk_s - 1
        np.testing.assert_allclose(read, 0.01 * np.arange(len(read)))


def test_a_bag_of_small_chunks_reads_back_whole_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / 'bag'
    with BagWriter(bag, chunk_s=0.05) as writer:
        for i in range(50):
            t = 1_700_000_000_000_000_000 + i * 10_000_000
            writer.write_message('/robot/joint_states', t, joint_state(t, ['right_s0'], [i]))
    with Reader(bag) as reader:
        assert reader.message_count == 50
        assert [raw for _, _, raw in reader.messages()] and len(list(reader.messages())) == 50
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == 50 and summary.statistics.chunk_count == 9
    np.testing.assert_allclose([m.msg.position[0] for m in read_bag(bag)], np.arange(50))


def test_a_metadata_file_is_read_by_the_packages_yaml_rules(tmp_path):
    # rosbag2 never writes aliases: a metadata.yaml with one is refused before any reader
    bag = tmp_path / 'bag'
    with BagWriter(bag) as writer:
        writer.write_message('/robot/joint_states', 1, joint_state(1, ['right_s0'], [0.1]))
    metadata = bag / 'metadata.yaml'
    metadata.write_text('x: &x [a, a, a]\ny: [*x, *x, *x]\n' + metadata.read_text())
    with pytest.raises(BagError, match=r'metadata.yaml: line 2, column 5: an alias \(\*x\) is '
                       'not accepted'):
        list(read_bag(bag))
