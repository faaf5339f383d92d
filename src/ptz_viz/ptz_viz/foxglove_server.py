"""Foxglove without ROS: an episode served over foxglove-sdk's WebSocket.

    foxglove_server --bag out/demo/base-0/bag [--scenario SPEC] [--rate 1.0] [--loop]
    foxglove_server --fast-sim suite:base:0:0 [--port 8765] [--host 127.0.0.1]

Open Foxglove (desktop or web), "Open connection" -> Foxglove WebSocket ->
``ws://127.0.0.1:8765``, and import ``share/ptz_viz/config/foxglove_layout.json``. The same
two channels as viz_node, in Foxglove's own schemas so that no ROS install is needed on
either side:

- ``/viz/markers`` (foxglove.SceneUpdate): FOV wedges, cameras, targets, fused targets,
  assignment lines: ``map_layers``, as viz_node's MarkerArray;
- ``/viz/mosaic`` (foxglove.CompressedImage, JPEG): the camera mosaic, re-rendered as
  ``animate`` renders it.

Frames are sent at the episode's own pace (``--rate`` scales it), or as fast as their mosaics
render (tens of ms per camera) where that is slower. The server binds to
127.0.0.1 unless ``--host`` says otherwise: an episode's pictures are not for the network.
"""
from __future__ import annotations

import argparse
import sys
import time

import cv2
import numpy as np

from .map_layers import MapLayers, layers
from .mosaic import MosaicStyle, scene_mosaic
from .scene import Scene

MARKERS = '/viz/markers'
MOSAIC = '/viz/mosaic'
CHANNELS = (MARKERS, MOSAIC)


def _colour(rgb, a=1.0):
    from foxglove.messages import Color
    return Color(r=rgb[0] / 255.0, g=rgb[1] / 255.0, b=rgb[2] / 255.0, a=a)


def scene_update(lay: MapLayers, frame_id: str = 'world', z: float = 0.05):
    """The map layers as one foxglove SceneUpdate (entities replace those of the same id)."""
    from foxglove.messages import (CubePrimitive, CylinderPrimitive, LinePrimitive, LinePrimitiveLineType,
                                   Point3, Pose, Quaternion, SceneEntity, SceneEntityDeletion,
                                   SceneEntityDeletionType, SceneUpdate, TextPrimitive,
                                   TriangleListPrimitive, Vector3)

    def pose(x, y, zz):
        return Pose(position=Vector3(x=x, y=y, z=zz), orientation=Quaternion(x=0, y=0, z=0, w=1))

    def text(x, y, zz, s):
        return TextPrimitive(pose=pose(x, y, zz), billboard=True, font_size=14.0, scale_invariant=True,
                             color=_colour((255, 255, 255)), text=s)
    ents = []
    for w in lay.wedges:
        a = w.points[0]
        tri = [Point3(x=p[0], y=p[1], z=z) for b, c in zip(w.points[1:-1], w.points[2:]) for p in (a, b, c)]
        edge = [Point3(x=p[0], y=p[1], z=z) for p in (*w.points, a)]
        ents.append(SceneEntity(frame_id=frame_id, id=f'fov/{w.camera_id}',
                                triangles=[TriangleListPrimitive(points=tri, color=_colour(w.colour, 0.25))],
                                lines=[LinePrimitive(type=LinePrimitiveLineType.LineStrip, points=edge,
                                                     thickness=2.0, scale_invariant=True, color=_colour(w.colour))]))
    for cid, (x, y) in lay.cameras:
        ents.append(SceneEntity(frame_id=frame_id, id=f'camera/{cid}', texts=[text(x, y, 9.0, cid)],
                                cubes=[CubePrimitive(pose=pose(x, y, 3.0), size=Vector3(x=3, y=3, z=6),
                                                     color=_colour((60, 140, 255)))]))
    for d in lay.dots:
        size = Vector3(x=3, y=3, z=2) if d.kind == 'truth' else Vector3(x=6, y=6, z=0.2)
        zz = 1.0 if d.kind == 'truth' else 0.1
        ents.append(SceneEntity(frame_id=frame_id, id=f'{d.kind}/{d.id}',
                                cylinders=[CylinderPrimitive(pose=pose(*d.position, zz), size=size,
                                                             bottom_scale=1.0, top_scale=1.0,
                                                             color=_colour(d.colour, 1.0 if d.kind == 'truth' else 0.5))],
                                texts=[text(*d.position, 5.0 if d.kind == 'truth' else 8.0, d.label)]))
    for ln in lay.lines:
        pts = [Point3(x=ln.start[0], y=ln.start[1], z=z + 0.5), Point3(x=ln.end[0], y=ln.end[1], z=z + 0.5)]
        ents.append(SceneEntity(frame_id=frame_id, id=f'assignment/{ln.camera_id}',
                                lines=[LinePrimitive(type=LinePrimitiveLineType.LineList, points=pts, thickness=3.0,
                                                     scale_invariant=True, color=_colour(ln.colour))]))
    # Everything of the last update goes first: a camera that lost its assignment loses its line.
    return SceneUpdate(deletions=[SceneEntityDeletion(type=SceneEntityDeletionType.All)], entities=ents)


class FoxgloveServer:
    """A foxglove-sdk WebSocket server with the two channels, in a context of its own (two
    servers in one process, as in tests, do not share channels)."""

    def __init__(self, host: str = '127.0.0.1', port: int = 8765, name: str = 'ptz_viz'):
        import foxglove
        from foxglove.channels import CompressedImageChannel, SceneUpdateChannel
        self.context = foxglove.Context()
        self.markers = SceneUpdateChannel(MARKERS, context=self.context)
        self.mosaic = CompressedImageChannel(MOSAIC, context=self.context)
        self.server = foxglove.start_server(name=name, host=host, port=port, context=self.context)
        self.host = host

    @property
    def port(self) -> int:
        """The bound port (the one the OS chose for port 0)."""
        return self.server.port

    def publish(self, lay: MapLayers, mosaic_rgb: np.ndarray | None, frame_id: str = 'world') -> None:
        from foxglove.messages import CompressedImage, Timestamp
        now = time.time_ns()
        self.markers.log(scene_update(lay, frame_id), log_time=now)
        if mosaic_rgb is not None:
            ok, jpg = cv2.imencode('.jpg', cv2.cvtColor(mosaic_rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
            if not ok:
                raise ValueError('foxglove server: cannot encode the mosaic as JPEG')
            ts = Timestamp(sec=now // 1_000_000_000, nsec=now % 1_000_000_000)
            self.mosaic.log(CompressedImage(timestamp=ts, frame_id=frame_id, data=jpg.tobytes(), format='jpeg'),
                            log_time=now)

    def close(self) -> None:
        self.server.stop()


def play(server: FoxgloveServer, episode, rate: float = 1.0, loop: bool = False,
         style: MosaicStyle = MosaicStyle(tile=(400, 225), inset_height=100), stop=lambda: False) -> int:
    """Sends the episode's frames at its pace x ``rate``; returns the frames sent."""
    if not rate > 0:
        raise ValueError(f'foxglove server: rate must be > 0 (got {rate})')
    scene = Scene(episode.scenario)
    sent = 0
    while True:
        t0, start = time.monotonic(), episode.frames[0].time
        for f in episode.frames:
            delay = t0 + (f.time - start) / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if stop():
                return sent
            server.publish(layers(f), scene_mosaic(f, scene, style, episode.source))
            sent += 1
        if not loop or stop():
            return sent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='foxglove_server', description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n'.join(__doc__.splitlines()[1:]))
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument('--bag', help='a bag recorded from the graph')
    src.add_argument('--fast-sim', metavar='SPEC', help='one fast-simulator episode of SPEC')
    ap.add_argument('--scenario', help="the bag's scenario spec, where its recorded name does not resolve")
    ap.add_argument('--host', default='127.0.0.1', help='address to bind (default: %(default)s)')
    ap.add_argument('--port', type=int, default=8765, help='0: any free port (default: %(default)s)')
    ap.add_argument('--rate', type=float, default=1.0, help='playback speed (default: %(default)s)')
    ap.add_argument('--loop', action='store_true', help='play the episode again and again')
    a = ap.parse_args(argv)
    from .topic_frames import EpisodeError, from_bag
    try:
        if a.bag:
            episode = from_bag(a.bag, a.scenario)
        else:
            from .sim_frames import from_fast_sim
            episode = from_fast_sim(a.fast_sim)
        server = FoxgloveServer(a.host, a.port)
    except (EpisodeError, ValueError, OSError, RuntimeError) as exc:
        print(f'foxglove_server: error: {exc}', file=sys.stderr)
        return 2
    print(f'foxglove_server: ws://{a.host}:{server.port} serving {", ".join(CHANNELS)} '
          f'({len(episode.frames)} frames of {episode.source})', flush=True)
    try:
        play(server, episode, a.rate, a.loop)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
