"""The LEA runtime on the simulator's World, without ROS, in simulated time: ``LeaScheduler``,
the one loop that runs LEAs on a World, and ``run_task`` for one camera's task.

``run_task`` feeds a ``LeaRuntime`` what lea_node would hear from sim_node: the head state
(``World.head_state``) and every frame of the camera's clock (``World.frame_rate``) with its
detections and rays. The runtime's own readiness rule says which frames it decides on (after a
velocity command, the first frame at its end plus ``settle_time``; during an absolute move, the
first still frame, or the one at ``slew_timeout``); the others feed the success rule only.

Only frames the runtime decides on are rendered for appearance features (the others it matches
by position), so evaluation pays for features only where a decision needs them. The simulated
time is the world's clock: moves, settling and waiting all count. The World has no deadman, so the
runtime's keep-alive re-sends (``tick``) would restate the running move; they are not issued.
Training and evaluation use this; lea_node never imports it (it talks to sim_node over topics).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
from ptz_common.detection import Detection
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.perception import annotate
from ptz_lea_node.runtime import STAMP_TOLERANCE, FrameResult, LeaRuntime
from ptz_lea_node.task import ACTIVE
from ptz_sim_node.world import World


def frame_detections(world: World, cam: int, features: FeatureExtractor | None = None
                     ) -> list[Detection]:
    """This frame's modelled detections with world rays from the head state, and with
    appearance features from the rendered frame when ``features`` is given (as lea_node
    computes them from image_raw). No track ids: the ground-truth id is kept for scoring only,
    the LEA has to follow its target by appearance and position."""
    head = world.head_state(cam)
    dets = [d.to_detection() for d in world.detections(cam)]
    image = None
    if features is not None and dets:
        from ptz_sim_node.render import render
        w, h = world.image_sizes[cam]
        # RGB -> BGR as lea_node receives it; cvtColor, because numpy's reversed-stride copy
        # costs 3 ms a frame, as much as drawing it.
        image = cv2.cvtColor(render(world, cam, w, h), cv2.COLOR_RGB2BGR)
    return annotate(head, dets, image, features)


def busy(runtime: LeaRuntime) -> bool:
    """Whether the runtime still has something to do: a task running or an assignment pending."""
    return runtime.pending is not None or runtime.lea.state in ACTIVE


@dataclass(frozen=True)
class Look:
    """One frame presented to one camera's runtime."""
    time: float                 # s, the frame's instant
    camera: int
    commands: tuple             # HeadCommands the runtime sent on it
    deciding: bool              # the runtime decided on it (its readiness rule allowed it)
    result: FrameResult


class LeaScheduler:
    """Every camera's LEA on one World, in simulated time, frame by frame: the one loop that
    runs LEAs on the simulator (single-camera evaluation, the planner's option env, the
    ``lea_only`` method). Each frame a camera takes (the World's frame clock) is presented to
    its runtime, as lea_node hears every frame from sim_node; the runtime decides on the frames
    its readiness rule allows and watches the others (the success rule counts every frame).
    Only frames someone decides on (or asks ``detections(c, features=True)`` for) are rendered
    for appearance features. ``runtimes[c]`` None: camera c has no LEA."""

    def __init__(self, world: World, runtimes, features: FeatureExtractor | None = None):
        self.world, self.runtimes, self.features = world, list(runtimes), features
        self._cache: dict[int, tuple[int, bool, list[Detection]]] = {}

    def detections(self, cam: int, features: bool = True) -> list[Detection]:
        """Camera ``cam``'s latest frame as lea_node annotates it (cached per frame); with
        appearance features when ``features`` and the scheduler has an extractor."""
        w = self.world
        k = w.frame_index(cam)
        want = features and self.features is not None
        hit = self._cache.get(cam)
        if hit is not None and hit[0] == k and (hit[1] or not want):
            return hit[2]
        dets = frame_detections(w, cam, self.features if want else None)
        self._cache[cam] = (k, want, dets)
        return dets

    def present(self, cam: int) -> Look:
        """The camera's latest frame and head state to its runtime; its commands to the head."""
        w, rt = self.world, self.runtimes[cam]
        rt.on_state(w.head_state(cam))
        stamp = w.frame_time(cam)
        deciding = rt.ready(stamp) or rt.pending is not None
        result = rt.on_frame(stamp, self.detections(cam, features=deciding), stamp)
        for cmd in result.commands:
            w.command(cam, cmd)
        return Look(stamp, cam, result.commands, deciding, result)

    def next_frame(self, until: float) -> list[int] | None:
        """Advance the World to its next frame instant, if it is at or before ``until``; the
        cameras that took a frame then (None: no frame before ``until``)."""
        w = self.world
        t = w.next_frame_time()
        if t > until + STAMP_TOLERANCE:
            return None
        w.advance(max(t - w.time, 0.0))
        return [c for c in range(w.num_cameras) if abs(w.frame_time(c) - w.time) <= STAMP_TOLERANCE]


def run_task(world: World, cam: int, runtime: LeaRuntime, features: FeatureExtractor | None,
             max_time: float) -> float:
    """Run the runtime on camera ``cam`` until its task ends (DONE, LOST, FAILED or idle);
    returns the simulated seconds it took, up to the frame that ended it. The caller has given
    it its assignment (``on_assignments``). Every frame of the camera is presented
    (``LeaScheduler``). Raises RuntimeError after ``max_time``."""
    runtimes = [None] * world.num_cameras
    runtimes[cam] = runtime
    sched = LeaScheduler(world, runtimes, features)
    start = world.time
    while True:
        sched.present(cam)
        if not busy(runtime):
            return world.time - start
        if world.time - start > max_time:
            raise RuntimeError(f'LEA task still {runtime.lea.state.name} after {max_time:g} s '
                               f'of simulated time')
        world.advance(world.next_frame_time(cam) - world.time)
