"""An LEA sent to a moving target it cannot see: the assignment's velocity takes it there.

The planner knows a car from another camera's detections (its fused position and velocity). The
camera has to slew 60 deg and more, six seconds at 10 deg/s, in which the car drives 50 m: at the
assignment's bearing alone it finds nothing, with the velocity it aims where the car will be and
enhances it. Both runs are the same LEA on the same World; only the assignment's velocity
differs."""
import math

from ptz_common.angles import bearing_to_point
from ptz_common.assignment import Assignment, AssignmentSet
from ptz_lab.lea_on_world import run_task
from ptz_lea_node.config import LeaNodeConfig, make_runtime
from ptz_lea_node.policies import make_policy
from ptz_lea_node.task import TaskState
from ptz_sim_node.scenario import CameraSpec, Scenario, TargetSpec
from ptz_sim_node.world import World

DEG = math.pi / 180
SPEED = 8.0                                        # m/s
START = (40.0, 69.3)                               # m: 80 m away at 60 deg
HEADING = 150 * DEG                                # across the line of sight, away from pan 0


def scene() -> Scenario:
    cam = CameraSpec(id='cam0', position=(0.0, 0.0), height=6.0, mount_yaw=0.0, pan=0.0)
    car = TargetSpec(id=1, class_name='vehicle', position=START, heading=HEADING, speed=SPEED)
    return Scenario(name='crossing-car', cameras=(cam,), targets=(car,))


VELOCITY = (SPEED * math.cos(HEADING), SPEED * math.sin(HEADING))


def run(velocity, age: float = 0.0) -> tuple[TaskState, bool]:
    """The LEA's final state and whether the World's success rule confirmed the car, for an
    assignment made with the car at START and stamped ``age`` s before the LEA gets it."""
    world = World(scene(), seed=3)
    world.advance(age)
    cfg = LeaNodeConfig(standalone=False, policy='rule')
    space = cfg.action_space()
    rt = make_runtime(cfg, 'cam0', make_policy('rule', space, None, cfg.rule_zoom_time), space,
                      now=world.time)
    head = world.head_state(0)
    rt.on_state(head)
    b, e = bearing_to_point(head.mount_position, (*START, 0.75))
    a = Assignment('cam0', 1, bearing=b, elevation=e, world_position=(*START, 0.0),
                   distance=math.hypot(*START), class_name='vehicle', velocity=velocity)
    rt.on_assignments(AssignmentSet(decision_step=1, target_ids=(1,), assignments=(a,),
                                    stamp=world.time - age), now=world.time)
    run_task(world, 0, rt, None, max_time=60.0)
    return rt.lea.state, bool(world.enhanced()[0])


def test_the_velocity_takes_the_lea_to_a_car_it_cannot_see():
    assert not World(scene(), seed=3).visible_matrix().any()
    assert run(VELOCITY) == (TaskState.DONE, True)
    assert run((0.0, 0.0)) == (TaskState.LOST, False)


def test_a_late_assignment_is_predicted_from_its_stamp():
    """A decision stamped 3 s before the LEA gets it (detections aged on the way): the
    prediction starts at its stamp, so the LEA still finds the car, 24 m further on."""
    assert run(VELOCITY, age=3.0) == (TaskState.DONE, True)
