"""The LEA runtime on the simulator's World, without ROS, in simulated time.

``run_task`` feeds a ``LeaRuntime`` what lea_node would hear from sim_node: the head state
(``World.head_state``) and frames of detections with rays and appearance features, at the
moments the node would decide on them. The runtime's own readiness rule says when that is:

- after a velocity command, the world advances to the command's end plus ``settle_time`` and
  that frame is presented;
- during an absolute move, the world advances to ``settle_time`` after the command and then
  frame by frame (the scenario's ``dt``, sim_node's tick) until the head reports still; that
  first still frame is presented (or the one at ``slew_timeout``).

Frames the runtime would not decide on are not rendered (it would only publish them), so
evaluation pays for features only where a decision needs them. The simulated time is the
world's clock: moves, settling and waiting all count. The World has no deadman, so the
runtime's keep-alive re-sends (``tick``) would restate the running move; they are not issued.
Training and evaluation use this; lea_node never imports it (it talks to sim_node over topics).
"""
from __future__ import annotations

from typing import Callable

import cv2
import numpy as np
from ptz_common.detection import Detection
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.perception import annotate
from ptz_lea_node.runtime import LeaRuntime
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


def run_task(world: World, cam: int, runtime: LeaRuntime, features: FeatureExtractor | None,
             max_time: float, on_decision: Callable[[World], None] | None = None) -> float:
    """Run the runtime on camera ``cam`` until its task ends (DONE, LOST, FAILED or idle);
    returns the simulated seconds it took, up to the frame of the last decision. The caller has
    given it its assignment (``on_assignments``). ``on_decision(world)`` is called on every
    frame the executor decides on, before it does (evaluation scores the noise-free success
    rule on the same frames). Raises RuntimeError after ``max_time``."""
    start = world.time
    frame_period = world.scenario.dt
    while True:
        runtime.on_state(world.head_state(cam))
        stamp = world.time
        if runtime.ready(stamp) or runtime.pending is not None:
            if on_decision is not None:
                on_decision(world)
            result = runtime.on_frame(stamp, frame_detections(world, cam, features), stamp)
            for cmd in result.commands:
                world.command(cam, cmd)
            if not busy(runtime):
                return world.time - start
        if world.time - start > max_time:
            raise RuntimeError(f'LEA task still {runtime.lea.state.name} after {max_time:g} s '
                               f'of simulated time')
        due = runtime.wait_until()
        world.advance(due - world.time if due is not None and due > world.time else frame_period)
