"""Episodes the viz tests share (module-independent, built once per session): the shipped
replay bag, and a short fast-simulator episode."""
from __future__ import annotations

from pathlib import Path

import pytest

BAG = Path(__file__).resolve().parents[1] / 'graph' / 'data' / 'replay' / 'bag'


@pytest.fixture(scope='session')
def bag_episode():
    from ptz_viz.topic_frames import from_bag
    return from_bag(BAG)


@pytest.fixture(scope='session')
def fast_episode():
    from ptz_viz.sim_frames import from_fast_sim
    # Short (two decisions, 6 s) and without appearance features: a few seconds here.
    return from_fast_sim('suite:base:0:0', max_steps=2, max_episode_time=6.0, features=False)
