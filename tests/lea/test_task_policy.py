"""The task state machine (slew first, then search, then enhance; done / lost / failed), the rule
and no-op controllers, and the executor's commands on synthetic frames."""
from dataclasses import replace

import pytest

from lea.synthetic import frame, make_head
from ptz_common.command import MODE_ABSOLUTE, MODE_VELOCITY, HeadCommand

from ptz_lea_node.action import ActionConfig, ActionSpace, ActionType
from ptz_lea_node.comparator import ComparatorConfig
from ptz_lea_node.executor import ExecutorConfig, LocalExecutor
from ptz_lea_node.policy import NoopPolicy, RulePolicy
from ptz_lea_node.state import Observation, StateBuilder
from ptz_lea_node.task import TaskConfig, TaskMachine, TaskSpec, TaskState
from ptz_lea_node.tracker import SMOOTHING


def test_in_view_goes_straight_to_enhancing_then_done():
    m = TaskMachine(TaskConfig(max_steps=8))
    m.start(TaskSpec(target_id=1), seen=True, confidence=0.5)
    assert m.state == TaskState.ENHANCING
    assert m.observe(True, 0.5) == TaskState.ENHANCING   # the start frame, counted once
    m.acted()
    assert m.observe(True, 0.7) == TaskState.ENHANCING
    for k in range(3):   # the success rule: 3 consecutive frames at >= 0.9
        m.acted()
        assert m.observe(True, 0.91 + 0.01 * k) == (TaskState.DONE if k == 2 else TaskState.ENHANCING)
    t = m.task
    assert (t.start_confidence, t.best_confidence, t.steps, t.streak) == (0.5, 0.93, 4, 3)
    assert 'on 3 consecutive frames' in t.message
    m.acted()  # terminal: nothing counts any more
    assert m.observe(True, 0.5) == TaskState.DONE and m.task.steps == 4


def test_success_rule_needs_consecutive_frames_and_a_miss_resets_it():
    m = TaskMachine(TaskConfig(confirm_frames=3, max_steps=20))
    m.start(TaskSpec(target_id=1), seen=True, confidence=0.95)
    # An already confident target is not done at once: one lucky frame is not enough.
    assert m.state == TaskState.ENHANCING
    assert m.observe(True, 0.95) == TaskState.ENHANCING and m.task.streak == 1
    assert m.observe(True, 0.93) == TaskState.ENHANCING and m.task.streak == 2
    assert m.observe(False) == TaskState.ENHANCING and m.task.streak == 0    # a miss resets
    assert m.observe(True, 0.95) == TaskState.ENHANCING and m.task.streak == 1
    assert m.observe(True, 0.89) == TaskState.ENHANCING and m.task.streak == 0  # below resets
    for _ in range(2):
        assert m.observe(True, 0.9) == TaskState.ENHANCING
    assert m.observe(True, 0.9) == TaskState.DONE    # >= threshold, 3 in a row
    # One frame is enough only when configured so.
    one = TaskMachine(TaskConfig(confirm_frames=1))
    one.start(TaskSpec(target_id=1), seen=True, confidence=0.95)
    assert one.observe(True, 0.95) == TaskState.DONE and one.task.steps == 0
    with pytest.raises(ValueError, match='confirm_frames'):
        TaskMachine(TaskConfig(confirm_frames=0))


def test_out_of_view_slews_first_then_searches_then_enhances():
    m = TaskMachine()
    m.start(TaskSpec(target_id=1, bearing=1.0, elevation=-0.05), seen=False, confidence=0)
    assert m.state == TaskState.SLEWING
    m.acted()
    assert m.observe(False, slew_reached=False) == TaskState.SLEWING
    m.acted()
    assert m.observe(False, slew_reached=True) == TaskState.SEARCHING
    m.acted()
    assert m.observe(True, 0.4) == TaskState.ENHANCING
    states = [s for _, s in m.task.history]
    assert states == [TaskState.SEARCHING, TaskState.ENHANCING]


def test_no_bearing_searches_here_and_gets_lost():
    m = TaskMachine(TaskConfig(search_steps=3))
    m.start(TaskSpec(target_id=1), seen=False, confidence=0)
    assert m.state == TaskState.SEARCHING
    for _ in range(3):
        assert m.observe(False) == TaskState.SEARCHING
        m.acted()
    assert m.observe(False) == TaskState.LOST


def test_losing_sight_re_searches_and_budget_fails():
    m = TaskMachine(TaskConfig(lost_after=2, max_steps=4, search_steps=10))
    m.start(TaskSpec(target_id=1), seen=True, confidence=0.5)
    m.acted()
    assert m.observe(False) == TaskState.ENHANCING      # one miss is forgiven
    m.acted()
    assert m.observe(False) == TaskState.SEARCHING
    m.acted()
    assert m.observe(True, 0.6) == TaskState.ENHANCING
    m.acted()
    assert m.observe(True, 0.7) == TaskState.FAILED
    assert 'step budget' in m.task.message
    with pytest.raises(ValueError, match='max_steps'):
        TaskMachine(TaskConfig(max_steps=0))


SPACE = ActionSpace(ActionConfig())


def state(x=0.0, y=0.0, area=1e-4, c=0.5, visible=True, truncated=False, zf=0.0):
    return StateBuilder().build(Observation(visible, x, y, area, c, truncated, zf))


def test_rule_centres_then_zooms():
    rule = RulePolicy(SPACE)
    assert rule.act(state(x=0.3)).type == ActionType.RIGHT
    assert rule.act(state(x=-0.3)).type == ActionType.LEFT
    assert rule.act(state(y=0.3)).type == ActionType.DOWN
    assert rule.act(state(y=-0.3, x=0.1)).type == ActionType.UP
    a = rule.act(state(area=1e-4))
    assert a.type == ActionType.ZOOM_IN and a.duration >= 1.0   # tiny box: a long zoom
    assert rule.act(state(area=0.012)).duration == SPACE.durations[0]   # near size: a tap
    assert rule.act(state(area=0.2)).type == ActionType.STAY
    assert rule.act(state(c=0.95)).type == ActionType.STAY
    assert rule.act(state(visible=False)).type == ActionType.ZOOM_OUT
    assert rule.act(state(area=0.05, truncated=True, zf=0.5)).type == ActionType.ZOOM_OUT
    # A larger offset at the wide end takes a longer pan than a small one.
    assert rule.act(state(x=0.3)).duration > rule.act(state(x=0.1)).duration
    assert NoopPolicy().act(state()).type == ActionType.STAY


def test_rule_reads_its_head_model_from_the_state():
    rule = RulePolicy(ActionSpace(ActionConfig(durations=(0.2, 0.5, 1.0, 2.0, 4.0))), zoom_time=3.5)
    paper = make_head()
    # The paper's camera told explicitly is the default model.
    assert rule.act(state(x=0.3), paper) == rule.act(state(x=0.3))
    # A head panning at half the speed needs about twice as long to cancel the same offset.
    slow = replace(paper, max_pan_rate=paper.max_pan_rate / 2)
    assert rule.act(state(x=0.3), slow).duration > rule.act(state(x=0.3), paper).duration
    # The same 3.5 s traverse over a 10x lens gains less magnification per second: zoom longer.
    short = replace(paper, zoom_max=10.0)
    tiny = state(area=9e-4)   # 1.4 s of the 30x traverse, 2.1 s of the 10x one
    assert rule.act(tiny, short).duration > rule.act(tiny, paper).duration


def test_executor_slews_searches_and_enhances():
    # A GPA bearing that is 0.18 rad off needs a wider acquisition gate than the default.
    cfg = ExecutorConfig(comparator=ComparatorConfig(position_gate=0.3))
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, cfg)
    h = make_head(pan=0.0)
    spec = TaskSpec(target_id=3, bearing=1.2, elevation=-0.05)
    assert ex.assign(spec, [], h).state == TaskState.SLEWING
    cmd, st = ex.step([], h)
    assert isinstance(cmd, HeadCommand)
    assert cmd.mode == MODE_ABSOLUTE and cmd.pan == pytest.approx(1.2) and cmd.zoom == 1.0
    assert st.state == TaskState.SLEWING and st.steps == 1
    # Arrived at the bearing (the target sits 0.18 rad left of it): found and enhanced at once.
    h = make_head(pan=1.2)
    cmd, st = ex.step(frame(h, 1.38, -0.05, 0.4), h)
    assert st.state == TaskState.ENHANCING and st.truth_id == 5
    assert cmd.mode == MODE_VELOCITY and cmd.pan_rate > 0   # target left of centre: pan left
    assert st.confidence == pytest.approx(0.4)
    for k in range(2):     # the success rule: DONE on the third consecutive frame >= 0.9
        cmd, st = ex.step(frame(h, 1.38, -0.05, 0.93), h)
        assert st.state == TaskState.ENHANCING and st.streak == k + 1 and cmd is not None
        assert f'{k + 1}/3 frames' in st.message
    cmd, st = ex.step(frame(h, 1.38, -0.05, 0.93), h)
    assert st.state == TaskState.DONE and cmd is None and st.best_confidence == pytest.approx(0.93)


def test_executor_searches_when_the_bearing_view_is_empty():
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig())
    h = make_head(pan=0.5)
    ex.assign(TaskSpec(target_id=3, bearing=0.5, elevation=0.0), [], h)
    cmd, st = ex.step([], h)          # already pointing there: straight to searching
    assert st.state == TaskState.SEARCHING and cmd.mode == MODE_ABSOLUTE
    cmd, st = ex.step([], h)
    assert cmd.pan != pytest.approx(0.5)   # the pattern moves away from the bearing
    for _ in range(20):
        cmd, st = ex.step([], h)
    assert st.state in (TaskState.LOST, TaskState.FAILED)
    assert ex.step([], h)[0] is None


def test_executor_idle_without_task():
    ex = LocalExecutor(NoopPolicy(), SPACE)
    st = ex.assign(None, [], make_head())
    assert st.state == TaskState.IDLE
    assert ex.step([], make_head()) == (None, ex.status())


def test_rule_compound_zooms_while_it_centres_a_small_box_and_is_the_rule_otherwise():
    from ptz_lea_node.action import TYPE_DIRECTIONS, type_name
    from ptz_lea_node.policy import CompoundRulePolicy
    rc, rule = CompoundRulePolicy(ActionSpace(ActionConfig(types='compound'))), RulePolicy(SPACE)
    a, r = rc.act(state(x=0.3)), rule.act(state(x=0.3))
    assert TYPE_DIRECTIONS[a.type] == (-1, 0, 1) and type_name(a.type) == 'RIGHT+ZOOM_IN'
    assert a.duration == r.duration                       # the centring move's duration
    assert TYPE_DIRECTIONS[rc.act(state(y=-0.3, x=0.1)).type] == (0, 1, 1)
    # A box large enough, a sure one, one cut by the border or at the tele end: the rule's move.
    for s in (state(x=0.3, area=0.05), state(x=0.3, c=0.95), state(x=0.3, truncated=True),
              state(x=0.3, zf=1.0), state(area=1e-4), state(visible=False)):
        assert rc.act(s) == rule.act(s)
    with pytest.raises(ValueError, match='compound'):
        CompoundRulePolicy(SPACE)


def test_zoom_only_never_pans_or_tilts():
    from ptz_lea_node.policy import ZoomOnlyPolicy
    z = ZoomOnlyPolicy(SPACE)
    allowed = {ActionType.STAY, ActionType.ZOOM_IN, ActionType.ZOOM_OUT}
    import itertools
    for x, y, area, c, vis, trunc, zf in itertools.product(
            (-0.45, -0.2, 0.0, 0.3), (-0.4, 0.0, 0.2), (1e-5, 1e-3, 0.02, 0.2), (0.3, 0.6, 0.95),
            (True, False), (True, False), (0.0, 0.5, 1.0)):
        assert z.act(state(x, y, area, c, vis, trunc, zf)).type in allowed
    # Far off-centre, where the rule controller would pan, it zooms like the rule would centred.
    assert RulePolicy(SPACE).act(state(x=0.3)).type == ActionType.RIGHT
    assert z.act(state(x=0.3)) == RulePolicy(SPACE).act(state(x=0.0))
    assert z.act(state(x=0.3, area=0.02, truncated=True, zf=0.4)).type == ActionType.ZOOM_OUT
    assert z.act(state(c=0.95)).type == ActionType.STAY         # sure: hold for the success rule
    assert z.act(state(visible=False)).type == ActionType.ZOOM_OUT
    # Through the executor: every command it sends while enhancing leaves pan and tilt alone.
    ex = LocalExecutor(z, SPACE, ExecutorConfig())
    h = make_head(pan=0.0, zoom=2.0)
    ex.assign(TaskSpec(target_id=3, bearing=0.15, elevation=-0.05), frame(h, 0.15, -0.05, 0.5), h)
    for conf in (0.5, 0.6, 0.7):
        cmd, st = ex.step(frame(h, 0.15, -0.05, conf), h)
        assert st.state == TaskState.ENHANCING and cmd.mode == MODE_VELOCITY
        assert cmd.pan_rate == 0.0 and cmd.tilt_rate == 0.0


def test_search_uses_the_stale_bearing_only_after_the_target_is_lost():
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig(task=TaskConfig(lost_after=3)))
    h = make_head(pan=0.0, tilt=0.0, zoom=8.0)
    seen_at = (0.05, -0.02)          # off-centre in the 8x view (hfov ~8 deg)
    ex.assign(TaskSpec(target_id=3, bearing=0.05, elevation=-0.02), frame(h, *seen_at, 0.5), h)
    cmd, st = ex.step(frame(h, *seen_at, 0.5), h)
    assert st.state == TaskState.ENHANCING
    # The target leaves the picture. The first lost_after - 1 misses are waited out in place ...
    for _ in range(2):
        cmd, st = ex.step([], h)
        assert st.state == TaskState.ENHANCING and cmd.mode == MODE_VELOCITY
        assert (cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate) == (0.0, 0.0, 0.0)
    # ... then the LEA widens where it points, without turning to where it last saw it ...
    cmd, st = ex.step([], h)
    assert st.state == TaskState.SEARCHING and cmd.mode == MODE_ABSOLUTE
    assert (cmd.pan, cmd.tilt) == (pytest.approx(h.pan), pytest.approx(h.tilt))
    assert cmd.zoom < h.zoom
    # ... and only a frame that still does not show it starts the search at the stale bearing.
    wide = make_head(pan=0.0, tilt=0.0, zoom=cmd.zoom)
    cmd, st = ex.step([], wide)
    assert st.state == TaskState.SEARCHING and cmd.mode == MODE_ABSOLUTE
    pan, tilt = wide.aim(*seen_at)
    assert (cmd.pan, cmd.tilt) == (pytest.approx(pan), pytest.approx(tilt))
    # Found again after widening: the policy, not the search, has to centre it.
    ex2 = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig(task=TaskConfig(lost_after=1)))
    ex2.assign(TaskSpec(target_id=3, bearing=0.05, elevation=-0.02), frame(h, *seen_at, 0.5), h)
    ex2.step(frame(h, *seen_at, 0.5), h)
    cmd, st = ex2.step([], h)
    assert st.state == TaskState.SEARCHING and (cmd.pan, cmd.tilt) == (h.pan, h.tilt)
    wide = make_head(pan=0.0, tilt=0.0, zoom=cmd.zoom)
    cmd, st = ex2.step(frame(wide, *seen_at, 0.5), wide)
    assert st.state == TaskState.ENHANCING and cmd.mode == MODE_VELOCITY
    # A target lost in a wide view cannot be widened for: the search starts at once.
    ex3 = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig(task=TaskConfig(lost_after=1)))
    w1 = make_head(pan=0.0, zoom=1.0)
    ex3.assign(TaskSpec(target_id=3, bearing=0.3, elevation=-0.02), frame(w1, 0.3, -0.02, 0.5), w1)
    ex3.step(frame(w1, 0.3, -0.02, 0.5), w1)
    cmd, st = ex3.step([], w1)
    assert st.state == TaskState.SEARCHING and cmd.pan == pytest.approx(w1.aim(0.3, -0.02)[0])


def _done_on(ex, spec, bearing, h):
    """Run ``spec`` to DONE on a target held at ``bearing`` (three frames >= 0.9)."""
    ex.assign(spec, frame(h, bearing, 0.0, 0.95, truth=spec.target_id), h)
    st = None
    for _ in range(3):
        _, st = ex.step(frame(h, bearing, 0.0, 0.95, truth=spec.target_id), h)
    assert st.state == TaskState.DONE
    return st


def test_a_new_target_next_to_the_one_just_confirmed_is_not_taken_for_it():
    # Target 2 was just confirmed at bearing 0.80; target 0 is 0.035 rad (2 deg) further on,
    # inside the acquisition gate (0.06 rad) but outside the zoomed view. The detection in view
    # is target 2's: the new task must not find "target 0" in it and be DONE at once.
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig())
    h = make_head(pan=0.80, zoom=20.0)
    _done_on(ex, TaskSpec(target_id=2, bearing=0.80, elevation=0.0), 0.80, h)
    seen_2 = frame(h, 0.80, 0.0, 0.95, truth=2)
    st = ex.assign(TaskSpec(target_id=0, bearing=0.835, elevation=0.0), seen_2, h)
    assert st.state == TaskState.SLEWING
    for _ in range(3):
        _, st = ex.step(seen_2, h)
        assert st.state != TaskState.DONE and st.truth_id != 2
    # Target 0 itself, once in view beside target 2, is found and enhanced.
    h0 = make_head(pan=0.82, zoom=20.0)
    both = frame(h0, 0.80, 0.0, 0.95, truth=2) + frame(h0, 0.835, 0.0, 0.95, truth=0)
    assert len(both) == 2
    for _ in range(3):
        _, st = ex.step(both, h0)
    assert st.state == TaskState.DONE and st.truth_id == 0


def test_the_same_detection_is_a_candidate_again_for_a_restart_or_without_a_confirmation():
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig())
    h = make_head(pan=0.80, zoom=20.0)
    _done_on(ex, TaskSpec(target_id=2, bearing=0.80, elevation=0.0), 0.80, h)
    seen = frame(h, 0.80, 0.0, 0.95, truth=2)
    # The same target sent again with a new decision: its own detection, found at once.
    assert ex.assign(TaskSpec(target_id=2, bearing=0.80, elevation=0.0), seen, h).state \
        == TaskState.ENHANCING
    # A task that did not end DONE confirms nothing: the next target may be that detection.
    ex = LocalExecutor(RulePolicy(SPACE), SPACE, ExecutorConfig())
    ex.assign(TaskSpec(target_id=2, bearing=0.80, elevation=0.0), seen, h)
    assert ex.assign(TaskSpec(target_id=0, bearing=0.81, elevation=0.0), seen, h).state \
        == TaskState.ENHANCING


def test_search_dwell_watches_each_point_keeping_pace_and_follow_carries_a_lost_mover():
    """search_dwell: a point the head is at is watched (a velocity STAY at the prediction's
    rate) before the pattern moves on; search_follow: the pattern of a target lost while it
    moved is centred where its apparent motion takes it, not where it was lost."""
    cfg = ExecutorConfig(task=TaskConfig(lost_after=1, search_steps=20), search_dwell=1.5,
                         search_follow=10.0, search_pattern=((0.0, 0.0), (0.5, 0.0)))
    rate = SMOOTHING * 0.02          # the tracker's smoothed estimate of 0.02 rad/s (leftwards)

    def lost_mover(cfg):
        ex = LocalExecutor(RulePolicy(SPACE), SPACE, cfg)
        h0, h1 = make_head(stamp=0.0), make_head(stamp=1.0)
        ex.assign(TaskSpec(target_id=3, bearing=0.0, elevation=-0.02), frame(h0, 0.0, -0.02, 0.5), h0)
        ex.step(frame(h0, 0.0, -0.02, 0.5), h0)
        ex.step(frame(h1, 0.02, -0.02, 0.5), h1)
        return ex

    ex = lost_mover(cfg)
    # Lost at t = 2 s, in a wide view that still points at it: watched at once, panning with it.
    cmd, st = ex.step([], make_head(stamp=2.0))
    assert st.state == TaskState.SEARCHING and cmd.mode == MODE_VELOCITY
    assert cmd.duration == pytest.approx(1.5) and cmd.pan_rate == pytest.approx(rate)
    assert (cmd.tilt_rate, cmd.zoom_rate) == (pytest.approx(0.0), 0.0)
    # Then the next point, half a view left of where the motion has taken it by t = 6 s.
    h3 = make_head(stamp=6.0)
    cmd, st = ex.step([], h3)
    assert cmd.mode == MODE_ABSOLUTE
    ahead = 0.02 + rate * 5.0
    assert cmd.pan - 0.5 * h3.hfov == pytest.approx(ahead, abs=0.01)
    # Arrived: watched before moving on.
    h4 = make_head(pan=cmd.pan, tilt=cmd.tilt, zoom=cmd.zoom, stamp=6.0)
    cmd, _ = ex.step([], h4)
    assert cmd.mode == MODE_VELOCITY and cmd.pan_rate == pytest.approx(rate)
    cmd, _ = ex.step([], h4)
    assert cmd.mode == MODE_ABSOLUTE and cmd.pan < h4.pan      # back to the first point
    # Without search_follow the pattern stays around where the target was lost.
    ex = lost_mover(replace(cfg, search_follow=0.0))
    ex.step([], make_head(stamp=2.0))
    cmd, _ = ex.step([], h3)
    assert cmd.pan - 0.5 * h3.hfov == pytest.approx(0.02 + rate * 1.0, abs=1e-3)


def test_search_settings_are_checked():
    with pytest.raises(ValueError, match='search_dwell'):
        ExecutorConfig(search_dwell=-1.0).validate()
    with pytest.raises(ValueError, match='search_follow'):
        ExecutorConfig(search_follow=float('nan')).validate()


def test_budget_policy_counts_only_the_policys_actions():
    """budget 'all' (the default) charges a STAY that waits out a missing target to max_steps;
    'policy' charges only the policy's actions (the wait is still bounded by lost_after)."""
    steps = {}
    for budget in ('all', 'policy'):
        cfg = ExecutorConfig(task=TaskConfig(lost_after=3, max_steps=40), budget=budget)
        ex = LocalExecutor(RulePolicy(SPACE), SPACE, cfg)
        h = make_head(pan=0.0, zoom=8.0)
        ex.assign(TaskSpec(target_id=3, bearing=0.0, elevation=-0.02), frame(h, 0.0, -0.02, 0.5), h)
        ex.step(frame(h, 0.0, -0.02, 0.5), h)            # a policy action
        for _ in range(2):                               # two waits while it is missing
            cmd, st = ex.step([], h)
            assert st.state == TaskState.ENHANCING and cmd.mode == MODE_VELOCITY
        cmd, st = ex.step(frame(h, 0.0, -0.02, 0.5), h)  # back: a policy action
        steps[budget] = st.steps
    assert steps == {'all': 4, 'policy': 2}
    with pytest.raises(ValueError, match='budget'):
        ExecutorConfig(budget='time').validate()
