"""Camera views of a recorded moment, re-rendered by the simulator's renderer. ROS-free.

A bag holds no images (they would make it hundreds of times larger), and the fast simulator
renders none unless asked. What a frame does hold is enough to draw the view again: the
scenario (terrain, occluders, target sizes and appearance: static, from its spec), each
head's recorded pose (pan, tilt, zoom and rates, from PtzState) and each target's recorded
ground-truth position and heading (SimTruth). ``Scene`` puts a ``World`` of the scenario in
exactly that state (``World.set_head_pose``, ``World.set_target_state``) and calls
``ptz_sim_node.render.render``, the same code sim_node publishes image_raw with: the picture is
the simulator's view of that moment, re-drawn, and the boxes drawn on it are the recorded ones.
sim_node publishes render()'s output as it is (no noise is added to image_raw), so for a
simulated episode the re-drawn view is the image the LEAs saw, up to the precision of the
recorded poses. A recording without simulator truth (real cameras) cannot be re-drawn.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from ptz_sim_node.render import render
from ptz_sim_node.world import World

from .frames import EpisodeFrame


class SceneError(ValueError):
    """A frame that does not belong to the scene's scenario."""


class Scene:
    def __init__(self, scenario, max_inset_height: int = 1080):
        """``scenario``: a ptz_sim_node Scenario. ``max_inset_height``: px, the largest
        rendering an inset is cropped from (at most the sensor's height, which is what a real
        crop of the camera's picture could give)."""
        self.scenario = scenario
        self.world = World(scenario, seed=0)
        self.max_inset_height = int(max_inset_height)
        self._posed = None

    def pose(self, frame: EpisodeFrame) -> World:
        """The world in the frame's state (heads and truth targets); cached per frame."""
        if self._posed is frame:
            return self.world
        w = self.world
        for cam in frame.cameras:
            if cam.camera_id not in w.camera_ids:
                raise SceneError(f'scene {self.scenario.name}: frame camera {cam.camera_id!r} is '
                                 f'not in the scenario (cameras {list(w.camera_ids)})')
            w.set_head_pose(cam.camera_id, cam.pan, cam.tilt, cam.zoom, cam.rates)
        for t in frame.targets:
            if t.id not in w.target_ids:
                raise SceneError(f'scene {self.scenario.name}: frame target {t.id} is not in the '
                                 f'scenario (targets {list(w.target_ids)})')
            # Speed 0: the frame is a still; the recorded speed would only add target blur to
            # detections, which are recorded anyway.
            w.set_target_state(t.id, position=(t.x, t.y), heading=t.heading, speed=0.0)
        self._posed = frame
        return w

    def view(self, frame: EpisodeFrame, camera_id: str, size: tuple[int, int]) -> np.ndarray:
        """(h, w, 3) uint8 RGB: the camera's view at the frame, ``size`` = (w, h)."""
        return render(self.pose(frame), camera_id, int(size[0]), int(size[1]))

    def truth_boxes(self, frame: EpisodeFrame, camera_id: str, size: tuple[int, int]) -> dict:
        """{target id: (x0, y0, x1, y1)} in px of an image of ``size``: each target's box as
        the world projects it (clipped at the border), for targets in view."""
        w = self.pose(frame)
        c = w.camera_index(camera_id)
        v = w.view()
        sx, sy = size[0] / w.cam.sensor_w[c], size[1] / w.cam.sensor_h[c]
        return {tid: (float(v.u0[c, i] * sx), float(v.v0[c, i] * sy), float(v.u1[c, i] * sx),
                      float(v.v1[c, i] * sy))
                for i, tid in enumerate(w.target_ids) if v.in_view[c, i]}

    def crop(self, frame: EpisodeFrame, camera_id: str, region, image_size: tuple[int, int],
             out_size: tuple[int, int]) -> np.ndarray:
        """``region`` (x0, y0, x1, y1, px of an image of ``image_size``) of the camera's view,
        as an image of ``out_size``: rendered at the resolution that gives the region about
        out_size's pixels (at most ``max_inset_height`` rows), cropped, resized. A far target
        is a few pixels in a tile but dozens on the sensor; this is that crop."""
        w = self.pose(frame)
        c = w.camera_index(camera_id)
        x0, y0, x1, y1 = region
        rh = max(y1 - y0, 1e-3)
        sensor_w, sensor_h = float(w.cam.sensor_w[c]), float(w.cam.sensor_h[c])
        want = out_size[1] * image_size[1] / rh
        h = int(min(max(want, image_size[1]), self.max_inset_height, sensor_h))
        wd = int(round(h * sensor_w / sensor_h))
        img = render(w, camera_id, wd, h)
        k = h / image_size[1]
        kx = wd / image_size[0]
        # Pad instead of clipping, so a box at the border stays centred in its inset.
        pad = int(math.ceil(max(x1 - x0, y1 - y0) * max(k, kx))) + 2
        padded = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=(40, 40, 40))
        ix0, ix1 = int(round(x0 * kx)) + pad, int(round(x1 * kx)) + pad
        iy0, iy1 = int(round(y0 * k)) + pad, int(round(y1 * k)) + pad
        ix0, iy0 = max(ix0, 0), max(iy0, 0)
        ix1, iy1 = min(max(ix1, ix0 + 1), padded.shape[1]), min(max(iy1, iy0 + 1), padded.shape[0])
        return cv2.resize(padded[iy0:iy1, ix0:ix1], tuple(int(v) for v in out_size),
                          interpolation=cv2.INTER_AREA if (iy1 - iy0) > out_size[1] else cv2.INTER_LINEAR)
