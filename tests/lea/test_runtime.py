"""The runtime rules lea_node runs (and evaluation with it), with a fake clock and synthetic
frames: when a planner decision replaces the running task, standalone mode (timeout, hold,
home view), readiness after velocity and absolute commands, and the keep-alive re-sends."""
import math
from dataclasses import replace

import pytest

from lea.synthetic import frame, make_head
from ptz_common.assignment import NO_TARGET, Assignment, AssignmentSet
from ptz_common.command import MODE_ABSOLUTE, MODE_STOP, MODE_VELOCITY

from ptz_lea_node.action import ActionConfig, ActionSpace, ActionType, LeaAction
from ptz_lea_node.executor import ExecutorConfig, LocalExecutor
from ptz_lea_node.policy import Policy
from ptz_lea_node.runtime import LeaRuntime, RuntimeConfig
from ptz_lea_node.standalone import StandaloneConfig, StandalonePicker
from ptz_lea_node.task import TaskState

SPACE = ActionSpace(ActionConfig())
BEARING, ELEVATION = 0.05, -0.03      # a person just left of the optical axis at pan 0


class Fixed(Policy):
    """Always the same action, so the commands' timing is known."""
    name = 'fixed'

    def __init__(self, kind=ActionType.LEFT, duration=1.0):
        self.action = LeaAction(kind, duration)

    def act(self, state, head=None):
        return self.action


def runtime(policy=None, now=0.0, **cfg):
    cfg.setdefault('standalone', False)
    cfg.setdefault('patrol', 'off')      # the patrol tests turn it on
    rc = RuntimeConfig(**cfg)
    picker = StandalonePicker(StandaloneConfig(timeout=rc.standalone_timeout)) if rc.standalone else None
    ex = LocalExecutor(policy or Fixed(), SPACE, ExecutorConfig())
    return LeaRuntime(ex, 'cam0', rc, picker, now)


def decision(target=3, step=1, locked=False, camera='cam0', bearing=BEARING):
    rows = () if target is None else (Assignment(camera_id=camera, target_id=target,
                                                 bearing=bearing, elevation=ELEVATION,
                                                 locked=locked),)
    return AssignmentSet(decision_step=step, assignments=rows)


def see(rt, stamp, conf=0.5, moving=False, now=None):
    """Head state and frame at ``stamp``: the person in view at confidence ``conf``."""
    h = make_head(stamp=stamp, moving=moving)
    rt.on_state(h)
    return rt.on_frame(stamp, frame(h, BEARING, ELEVATION, conf), stamp if now is None else now)


# ---- readiness ----------------------------------------------------------------------------

def test_velocity_command_waits_for_its_end_plus_settle():
    rt = runtime(settle_time=0.2)
    rt.on_state(make_head())
    rt.on_assignments(decision(), now=0.0)
    res = see(rt, 0.0)
    assert res.report and [c.mode for c in res.commands] == [MODE_VELOCITY]
    assert res.commands[0].duration == 1.0 and rt.lea.state == TaskState.ENHANCING
    assert rt.wait_until() == pytest.approx(1.2)
    assert see(rt, 1.1).commands == () and not see(rt, 1.1).report   # not yet settled
    assert see(rt, 1.2, moving=True).commands == ()                   # head still moving
    # A frame after the end but a head state from before it: not ready either.
    rt.on_state(make_head(stamp=1.0))
    assert not rt.ready(1.3)
    res = see(rt, 1.2 + 1e-9)       # stamps within a microsecond of the end count
    assert [c.mode for c in res.commands] == [MODE_VELOCITY] and rt.lea.machine.task.steps == 2


def test_absolute_move_waits_for_a_still_head_after_settle():
    rt = runtime(settle_time=0.2, slew_timeout=10.0)
    rt.on_state(make_head())
    rt.on_assignments(decision(bearing=1.0), now=0.0)   # out of view: slew there
    res = see(rt, 0.0)
    assert [c.mode for c in res.commands] == [MODE_ABSOLUTE] and rt.lea.state == TaskState.SLEWING
    assert rt.wait_until() == pytest.approx(0.2)
    # Still but too soon (the move may not have started yet), then moving.
    assert see(rt, 0.1).commands == ()
    assert see(rt, 0.5, moving=True).commands == ()
    # Still, in a state 0.2 s or more after the command, and a frame no older than it.
    rt.on_state(make_head(stamp=3.0))
    assert not rt.ready(2.9) and rt.ready(3.0)
    assert see(rt, 3.0).report
    # slew_timeout ends the wait even while the head still reports moving.
    rt2 = runtime(slew_timeout=10.0)
    rt2.on_state(make_head())
    rt2.on_assignments(decision(bearing=1.0), now=0.0)
    see(rt2, 0.0)
    rt2.on_state(make_head(stamp=9.0, moving=True))
    assert not rt2.ready(9.9) and rt2.ready(10.0)


def test_no_head_state_no_decision():
    rt = runtime()
    rt.on_assignments(decision(), now=0.0)
    assert rt.on_frame(0.0, [], 0.0).commands == () and rt.pending is not None
    with pytest.raises(ValueError, match='fov'):
        rt.on_state(replace(make_head(), hfov=0.0))
    with pytest.raises(ValueError, match='zoom_min'):
        rt.on_state(replace(make_head(), zoom_min=0.0))
    assert rt.head is None     # bad states are not kept


def test_a_driver_without_a_pose_yet_is_waited_for_not_an_error():
    from ptz_common.head import STATUS_FAULT, STATUS_OK, STATUS_STALE
    rt = runtime()
    # Before its first reading a driver publishes STALE with the pose unknown: no error.
    assert rt.on_state(replace(make_head(), pan=math.nan, status=STATUS_STALE,
                               status_message='no pan reply')) is False
    assert rt.head is None and rt.head_waiting == 'no pan reply'
    assert rt.on_state(make_head(stamp=1.0)) is True and rt.head_waiting == ''
    # Later it may lose the head: the last good state stays, the reason is kept.
    assert rt.on_state(replace(make_head(stamp=2.0), zoom=math.nan, status=STATUS_FAULT,
                               status_message='port gone')) is False
    assert rt.head.stamp == 1.0 and rt.head_waiting == 'port gone'
    # A state that claims OK without a pose is bad input, as before.
    with pytest.raises(ValueError, match='pan'):
        rt.on_state(replace(make_head(), pan=math.nan, status=STATUS_OK))


# ---- keep-alive ---------------------------------------------------------------------------

def test_keep_alive_resends_the_remaining_duration():
    rt = runtime(keepalive_period=0.15, keepalive_min=0.05, policy=Fixed(duration=0.5))
    rt.on_state(make_head())
    rt.on_assignments(decision(), now=100.0)
    (cmd,) = see(rt, 0.0, now=100.0).commands
    assert rt.tick(100.1) == []                    # not due yet
    (again,) = rt.tick(100.15)
    assert (again.mode, again.pan_rate) == (MODE_VELOCITY, cmd.pan_rate)
    assert again.duration == pytest.approx(0.35)
    assert rt.tick(100.25) == []                   # 0.1 s after the last re-send
    (again,) = rt.tick(100.31)
    assert again.duration == pytest.approx(0.19)
    assert rt.tick(100.47) == [] and rt.keepalive is None   # 0.03 s left: let it run out
    assert rt.tick(101.0) == []


def test_no_keep_alive_for_a_stay_or_when_off():
    rt = runtime(policy=Fixed(ActionType.STAY, 2.0))
    rt.on_state(make_head())
    rt.on_assignments(decision(), now=0.0)
    (cmd,) = see(rt, 0.0).commands
    assert not cmd.moves and rt.tick(0.5) == []
    rt = runtime(keepalive_period=0.0, policy=Fixed(duration=2.0))
    rt.on_state(make_head())
    rt.on_assignments(decision(), now=0.0)
    see(rt, 0.0)
    assert rt.tick(0.5) == []


# ---- assignment rules ---------------------------------------------------------------------

def started(rt, step=1, target=3, stamp=0.0):
    rt.on_assignments(decision(target, step), now=stamp)
    see(rt, stamp)
    return rt.lea.machine.task


def test_a_repeated_decision_keeps_the_running_task():
    rt = runtime(settle_time=0.0)
    rt.on_state(make_head())
    task = started(rt)
    rt.on_assignments(decision(3, step=2), now=1.0)   # same target, still enhancing
    see(rt, 1.0)
    assert rt.lea.machine.task is task and task.steps == 2 and rt.current_step == 1


def test_a_new_target_replaces_the_task_and_its_wait():
    rt = runtime(settle_time=0.2)
    rt.on_state(make_head())
    task = started(rt)
    assert rt.wait is not None
    rt.on_assignments(decision(4, step=2), now=0.5)
    res = see(rt, 0.5)     # mid-move: the new task decides at once
    assert rt.lea.machine.task is not task and rt.lea.spec.target_id == 4
    assert rt.current_step == 2 and res.commands and rt.lea.machine.task.steps == 1
    assert any('assignment step 2: target 4' in t for _, t in rt.take_events())


def finish(rt, t0, now=None, last=None):
    """Frames at 0.95 on the success rule's confirm_frames decisions (the Fixed policy's 1 s
    moves, no settle) from ``t0``: the task is DONE on the last (whose FrameResult goes to
    ``last``); returns its stamp."""
    n = rt.lea.cfg.task.confirm_frames
    for k in range(n):
        res = see(rt, t0 + k, conf=0.95, now=None if now is None else now + k)
        assert rt.lea.state == (TaskState.DONE if k == n - 1 else TaskState.ENHANCING)
    if last is not None:
        last(res)
    return t0 + n - 1


def test_a_done_task_sent_again_is_held_and_another_target_replaces_it():
    """Re-sent (locked, same step, or a new step) the target it confirmed, the LEA holds the
    DONE task: restarting would confirm it again a few frames later, and each confirmation
    would call for a new decision."""
    rt = runtime(settle_time=0.0)
    rt.on_state(make_head())
    started(rt)
    t = finish(rt, 1.0)
    done = rt.lea.machine.task
    assert done.state == TaskState.DONE
    rt.take_events()
    for k, d in enumerate((replace(decision(3, step=2, locked=True)), decision(3, step=1),
                           decision(3, step=3), decision(3, step=3))):
        rt.on_assignments(d, now=t + 1 + k)
        res = see(rt, t + 1 + k, conf=0.5)
        assert rt.lea.machine.task is done and rt.lea.state == TaskState.DONE and not res.commands
        assert rt.status().decision_step == 1
    assert [e for _, e in rt.take_events()] == ['assignment step 3: target 3 is DONE already; holding it']
    rt.on_assignments(decision(4, step=4), now=t + 6)
    see(rt, t + 6, conf=0.5)
    assert rt.lea.machine.task is not done and rt.lea.spec.target_id == 4


def test_a_lost_or_failed_task_restarts_on_a_new_step_unless_locked_or_same_step():
    rt = runtime(settle_time=0.0)
    rt.on_state(make_head())
    task = started(rt)
    task.state = TaskState.FAILED     # as a spent step budget leaves it
    for d in (replace(decision(3, step=2, locked=True)), decision(3, step=1)):
        rt.on_assignments(d, now=2.0)
        see(rt, 2.0, conf=0.5)
        assert rt.lea.machine.task is task
    rt.on_assignments(decision(3, step=3), now=3.0)
    see(rt, 3.0, conf=0.5)
    assert rt.lea.machine.task is not task and rt.lea.state == TaskState.ENHANCING


def test_no_target_goes_idle_and_stops_the_head():
    rt = runtime()
    rt.on_state(make_head())
    started(rt)
    rt.on_assignments(decision(NO_TARGET, step=2), now=0.5)
    res = see(rt, 0.5)
    assert [c.mode for c in res.commands] == [MODE_STOP]
    assert rt.lea.state == TaskState.IDLE and rt.wait is None and rt.keepalive is None
    # Idle already: nothing to stop. No row for this camera means no task either.
    rt.on_assignments(decision(NO_TARGET, step=3), now=0.6)
    assert see(rt, 0.6).commands == ()
    started(rt, step=4)
    rt.on_assignments(decision(3, step=5, camera='cam1'), now=1.0)
    assert [c.mode for c in see(rt, 1.0).commands] == [MODE_STOP]


def test_a_finished_task_gives_the_view_back_at_the_start_pose():
    """Patrol 'start': after DONE the head goes back to the pose of the first head state; a new
    task on the way cancels the return; NO_TARGET goes back too; 'off' holds the view."""
    last = []
    rt = runtime(settle_time=0.0, patrol='start')
    rt.on_state(make_head(pan=0.1, tilt=-0.05, zoom=1.0))
    started(rt)
    t = finish(rt, 1.0, last=lambda res: last.append(res))
    assert [(c.mode, c.pan, c.tilt, c.zoom) for c in last[0].commands] == [(MODE_ABSOLUTE, 0.1, -0.05, 1.0)]
    assert see(rt, t + 0.2).commands == ()          # sent once, on the DONE frame
    rt.take_events()
    rt.on_assignments(decision(4, step=2), now=t + 0.3)
    see(rt, t + 0.3)
    assert rt.lea.spec.target_id == 4
    assert not any('patrol' in e for _, e in rt.take_events())   # the new task drives the head
    rt.on_assignments(decision(NO_TARGET, step=3), now=t + 0.4)
    res = see(rt, t + 0.4)
    assert [c.mode for c in res.commands] == [MODE_STOP, MODE_ABSOLUTE]
    off = runtime(settle_time=0.0, patrol='off')
    off.on_state(make_head())
    started(off)
    last.clear()
    t = finish(off, 1.0, last=lambda res: last.append(res))
    assert last[0].commands == () and see(off, t + 0.1).commands == ()


def test_a_fixed_patrol_pose_is_clamped_to_the_head_and_bad_ones_are_refused():
    rt = runtime(settle_time=0.0, patrol='fixed', patrol_pan=4.0, patrol_tilt=0.2, patrol_zoom=50.0)
    rt.on_state(make_head())
    started(rt)
    last = []
    finish(rt, 1.0, last=lambda res: last.append(res))
    (c,) = last[0].commands
    assert c.mode == MODE_ABSOLUTE and c.pan == pytest.approx(math.radians(175)) and c.zoom == 30.0
    for bad in (dict(patrol='home'), dict(patrol_zoom=0.0), dict(patrol_pan=math.nan)):
        with pytest.raises(ValueError, match='patrol'):
            RuntimeConfig(**bad).validate()


def test_two_rows_for_one_camera_use_the_first_and_say_so():
    rt = runtime()
    rt.on_state(make_head())
    a = decision(3)
    rt.on_assignments(replace(a, assignments=a.assignments + decision(4).assignments), now=0.0)
    see(rt, 0.0)
    assert rt.lea.spec.target_id == 3
    assert any(level == 'error' and '2 rows for cam0' in t for level, t in rt.take_events())


def test_distance_comes_from_the_fused_position_and_the_mount():
    rt = runtime()
    rt.on_state(make_head())
    a = Assignment(camera_id='cam0', target_id=3, bearing=BEARING, elevation=ELEVATION,
                   world_position=(60.0, 80.0, 0.0))
    rt.on_assignments(AssignmentSet(decision_step=1, assignments=(a,)), now=0.0)
    see(rt, 0.0)
    assert rt.lea.spec.distance == pytest.approx(100.0)


# ---- standalone ---------------------------------------------------------------------------

def standalone_runtime():
    return runtime(standalone=True, standalone_timeout=5.0, standalone_hold=2.0, settle_time=0.0,
                   now=10.0)


def test_standalone_starts_after_the_timeout_and_enhances_the_weakest():
    rt = standalone_runtime()
    h = make_head()
    rt.on_state(h)
    dets = frame(h, BEARING, ELEVATION, 0.6) + frame(h, -0.1, ELEVATION, 0.4, truth=6)
    assert rt.on_frame(0.0, dets, now=14.9).commands == () and rt.mode == 'gpa'
    res = rt.on_frame(0.0, dets, now=15.0)
    assert rt.mode == 'standalone' and rt.lea.state == TaskState.ENHANCING
    assert rt.lea.spec.target_id == -1 and rt.lea.spec.bearing == pytest.approx(dets[1].bearing)
    assert res.commands and rt.status().message.startswith('[standalone]')
    assert (rt.home.mode, rt.home.pan, rt.home.zoom) == (MODE_ABSOLUTE, 0.0, 1.0)
    # Any planner message ends standalone mode; its decision applies on the next frame.
    rt.on_assignments(decision(7), now=16.0)
    assert rt.mode == 'gpa' and not rt.status().message.startswith('[standalone]')


def test_standalone_holds_the_enhanced_view_then_goes_home_and_skips_the_handled():
    rt = standalone_runtime()
    rt.on_state(make_head(zoom=4.0))
    see(rt, 0.0, now=15.0)                           # standalone: enhance the person
    t = finish(rt, 1.0, now=16.0)                    # DONE at stamp t, now 18
    assert rt.lea.state == TaskState.DONE
    # The enhanced view is held for standalone_hold from the first frame that shows it done ...
    assert see(rt, t + 0.1, conf=0.95, now=18.1).commands == ()
    assert see(rt, t + 1.0, conf=0.95, now=20.0).commands == ()
    # ... then the head goes back to the home view (the wide view at the start) and idles.
    (home,) = see(rt, t + 2.0, conf=0.95, now=20.1).commands
    assert home.mode == MODE_ABSOLUTE and home.zoom == 1.0 and rt.lea.state == TaskState.IDLE
    # Back home, the same person is remembered as handled: nothing else to do.
    rt.on_state(make_head(stamp=t + 3.0))
    assert rt.ready(t + 3.0)
    see(rt, t + 3.0, conf=0.5, now=21.0)
    assert rt.lea.state == TaskState.IDLE and len(rt.picker.handled) == 1


def test_standalone_off_or_planner_heard_stays_in_gpa_mode():
    rt = runtime(standalone=False)
    rt.on_state(make_head())
    assert see(rt, 0.0, now=1e6).commands == () and rt.mode == 'gpa'
    rt = standalone_runtime()
    rt.on_state(make_head())
    rt.heard_planner(14.0)            # e.g. a message that could not be converted
    see(rt, 0.0, now=18.9)
    assert rt.mode == 'gpa'
    see(rt, 0.0, now=19.0)
    assert rt.mode == 'standalone'


def test_config_is_checked():
    with pytest.raises(ValueError, match='settle_time must be >= 0'):
        RuntimeConfig(settle_time=-1.0).validate()
    with pytest.raises(ValueError, match='slew_timeout must be > 0'):
        LeaRuntime(LocalExecutor(Fixed(), SPACE), 'cam0', RuntimeConfig(slew_timeout=0.0,
                                                                         standalone=False))
    with pytest.raises(ValueError, match='StandalonePicker'):
        LeaRuntime(LocalExecutor(Fixed(), SPACE), 'cam0', RuntimeConfig(standalone=True))
    assert math.isinf(runtime().head_stamp)
