"""Replay of the shipped episode bag (tests/graph/data/replay/, made by
scripts/make_replay_bag.py, which explains how it was recorded).

- The planner's recorded inputs (/<cam>/detections, /<cam>/lea/status, /<cam>/ptz/state) and
  /clock, played into a fresh gpa_node with the recording's parameters, give the recorded
  decisions: every AssignmentArray field equal, float bits included, decision by decision.
- The recorded episode scored from the bag, read directly or played back over ROS, gives the
  metrics the recording script computed live from the same topics.
"""
import json
from pathlib import Path

import pytest
from ptz_interfaces.msg import AssignmentArray, DetectionArray, SimTruth
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import harness
import msgfill
from ptz_bag.bag_io import read_messages
from ptz_lab.metrics import summarise
from ptz_lab.stream_record import StreamEpisode, episode_from_bag

DATA = Path(__file__).parent / 'data' / 'replay'
BAG = DATA / 'bag'
LIVE = json.loads((DATA / 'live.json').read_text())
CAMS = ('cam0', 'cam1', 'cam2')
INPUTS = ['/clock'] + [f'/{c}/{t}' for c in CAMS for t in ('detections', 'lea/status', 'ptz/state')]
DEEP = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_DEEP = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)

pytestmark = pytest.mark.slow   # a recorded episode into a fresh gpa_node


def decisions(messages) -> list[dict]:
    """The first sending of every decision step (re-sends repeat it), as plain fields."""
    out, seen = [], set()
    for msg in messages:
        if msg.decision_step not in seen:
            seen.add(msg.decision_step)
            out.append(msgfill.as_plain(msg))
    return out


def diff(want, have, path='') -> list[str]:
    """Where two plain messages differ (the first few leaves), for the failure message."""
    if isinstance(want, dict):
        return [d for k in want for d in diff(want[k], have.get(k), f'{path}.{k}')][:6]
    if isinstance(want, list) and isinstance(have, list) and len(want) == len(have):
        return [d for i, (a, b) in enumerate(zip(want, have)) for d in diff(a, b, f'{path}[{i}]')][:6]
    return [] if want == have else [f'{path}: recorded {want!r}, replayed {have!r}']


def gpa_parameters() -> dict:
    text = (DATA / 'gpa.yaml').read_text().splitlines()
    params = {}
    for line in text[2:]:
        key, value = line.strip().split(': ', 1)
        params[key] = json.loads(value)
    params['camera_ids'] = list(CAMS)
    return params


def play(launch, *args):
    return launch.cmd([harness.executable('ptz_bag', 'play'), str(BAG), *args], name='play')


def test_the_shipped_bag_is_small_and_holds_an_episode():
    size = sum(p.stat().st_size for p in BAG.iterdir())
    assert size < 1_500_000, f'{size} bytes: regenerate with fewer frames'
    recorded = decisions(m.data for m in read_messages(BAG, ['/gpa/assignments'], deserialize=True))
    assert len(recorded) == LIVE['decisions'] >= 3
    assert LIVE['end'] in ('all_enhanced', 'max_steps', 'max_episode_time')


def test_recorded_inputs_into_a_fresh_gpa_node_give_the_recorded_decisions(ros, launch):
    recorded = decisions(m.data for m in read_messages(BAG, ['/gpa/assignments'], deserialize=True))
    got = ros.collect(AssignmentArray, '/gpa/assignments', LATCHED_DEEP)
    gpa = launch('ptz_gpa_node', 'gpa_node', params=gpa_parameters(), name='gpa_replay')
    # Slower than recorded: the planner must finish each frame's inputs before the next /clock
    # (rclpy keeps one /clock sample, best effort), also on a loaded machine.
    # --delay: the player matching gpa_node's subscriptions does not mean gpa_node has matched
    # the player yet; on a loaded machine it missed a first-frame message and decided a frame
    # later than recorded.
    player = play(launch, '--rate', '0.6', '--topics', *INPUTS, '--wait-subscribers',
                  '--wait-timeout', '60', '--delay', '1.5')
    assert ros.spin_until(lambda: player.popen.poll() is not None, 240.0), 'play did not finish'
    assert player.popen.returncode == 0, player.log()
    ros.spin_until(lambda: len(decisions(got)) >= len(recorded), 15.0)
    replayed = decisions(got)
    assert len(replayed) == len(recorded), gpa.log()[-3000:]
    for want, have in zip(recorded, replayed):
        assert have == want, f'decision {want["decision_step"]} differs: {diff(want, have)}'


def test_recorded_episode_scores_as_it_did_live():
    assert summarise([episode_from_bag(BAG).record()]) == LIVE['metrics']


def test_recorded_episode_played_back_scores_as_it_did_live(ros, launch):
    ep = StreamEpisode()
    ros.node.create_subscription(SimTruth, '/sim/truth', ep.add_truth, DEEP)
    ros.node.create_subscription(AssignmentArray, '/gpa/assignments', ep.add_assignments, LATCHED_DEEP)
    for c in CAMS:
        ros.node.create_subscription(DetectionArray, f'/{c}/sim/detections', ep.add_sim_detections, DEEP)
    topics = ['/sim/truth', '/gpa/assignments'] + [f'/{c}/sim/detections' for c in CAMS]
    player = play(launch, '--fast', '--topics', *topics, '--wait-subscribers')
    assert ros.spin_until(lambda: player.popen.poll() is not None, 120.0), 'play did not finish'
    assert player.popen.returncode == 0, player.log()
    counts = {m.topic for m in read_messages(BAG, topics)}
    assert counts == set(topics)
    ros.spin_for(1.0)
    assert summarise([ep.record()]) == LIVE['metrics']
