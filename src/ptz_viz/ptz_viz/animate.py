"""An episode's pictures on disk: mosaic frames (PNG), an animated GIF and the top-down map.

    episode_pictures --bag out/demo/base-0/bag --out out/demo/base-0 [--scenario SPEC]
    episode_pictures --fast-sim suite:base:0:0 --out out/pictures/base-0 [--world-seed N]
                     [--frames 24] [--fps 4] [--png-frames] [--tile 480x270]

Each picture is a mosaic of every camera (``mosaic``) beside the top-down map (``topdown``),
re-rendered from the recorded state (``scene`` says what is re-drawn and what is recorded).
``--frames`` frames evenly spread over the episode's time (from the planner's first decision
on) go into ``mosaic.gif``
(``--png-frames``: also ``frames/NNN.png``); ``mosaic.png`` is the last frame and
``topdown.png`` the last frame's map at a larger size. Rendering costs about 10-50 ms per camera
and frame here, so the number of frames is what keeps this quick.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .frames import Episode, EpisodeFrame
from .map_layers import extent
from .mosaic import MosaicStyle, scene_mosaic
from .scene import Scene
from .topdown import topdown


@dataclass(frozen=True)
class PictureConfig:
    frames: int = 24                     # frames of the GIF at most (evenly spread in time)
    fps: float = 4.0                     # GIF frames per second
    style: MosaicStyle = MosaicStyle(tile=(400, 225), inset_height=100)
    map_size: int = 0                    # px, side of the map beside the mosaic (0: the mosaic's height)
    topdown_size: int = 640              # px, side of topdown.png
    png_frames: bool = False             # also write every GIF frame as frames/NNN.png

    def validate(self) -> None:
        if self.frames < 1 or not self.fps > 0:
            raise ValueError(f'pictures: frames must be >= 1 and fps > 0 (got {self.frames}, {self.fps})')
        self.style.validate()


def sheet(frame: EpisodeFrame, scene: Scene, area, cfg: PictureConfig, caption: str = '') -> np.ndarray:
    """One picture: the mosaic and, at its right, the map (as tall as the mosaic)."""
    m = scene_mosaic(frame, scene, cfg.style, caption)
    side = cfg.map_size or m.shape[0]
    t = topdown(frame, area, (side, side), scene.scenario)
    if t.shape[0] != m.shape[0]:
        t = cv2.resize(t, (int(round(side * m.shape[0] / t.shape[0])), m.shape[0]))
    return np.concatenate([m, t], 1)


def write_gif(images: list[np.ndarray], path: Path, fps: float) -> Path:
    """An animated GIF (loops) of RGB images of one size."""
    import imageio.v3 as iio
    if not images:
        raise ValueError('write_gif: no images')
    iio.imwrite(path, np.stack(images), extension='.gif', duration=1000.0 / fps, loop=0)
    return path


def write_png(image: np.ndarray, path: Path) -> Path:
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise OSError(f'cannot write {path}')
    return path


def write_pictures(episode: Episode, out: Path, cfg: PictureConfig = PictureConfig()) -> dict:
    """Writes the episode's pictures into ``out``; returns {name: path} and the timing."""
    cfg.validate()
    if not episode.frames:
        raise ValueError(f'pictures: {episode.source}: no frames')
    if episode.scenario is None:
        raise ValueError(f'pictures: {episode.source}: no scenario to re-render the views from')
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    scene = Scene(episode.scenario)
    area = extent(episode.frames)
    chosen = episode.select(cfg.frames)
    images = [sheet(f, scene, area, cfg, episode.source) for f in chosen]
    files = {'gif': write_gif(images, out / 'mosaic.gif', cfg.fps),
             'mosaic': write_png(images[-1], out / 'mosaic.png'),
             'topdown': write_png(topdown(chosen[-1], area, (cfg.topdown_size,) * 2, episode.scenario,
                                          caption=episode.source), out / 'topdown.png')}
    if cfg.png_frames:
        (out / 'frames').mkdir(exist_ok=True)
        for k, img in enumerate(images):
            write_png(img, out / 'frames' / f'{k:03d}.png')
    return {'files': {k: str(v) for k, v in files.items()}, 'frames': len(images),
            'seconds': round(time.perf_counter() - t0, 2), 'notes': list(episode.notes)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='episode_pictures', description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n'.join(__doc__.splitlines()[1:]))
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument('--bag', type=Path, help='a bag recorded from the graph')
    src.add_argument('--fast-sim', metavar='SPEC', help='run one fast-simulator episode of SPEC')
    ap.add_argument('--scenario', help='scenario spec of the bag, where its recorded name does not resolve')
    ap.add_argument('--world-seed', type=int, help='fast sim: the World noise seed (default: the suite index)')
    ap.add_argument('--out', type=Path, required=True)
    ap.add_argument('--frames', type=int, default=PictureConfig.frames)
    ap.add_argument('--fps', type=float, default=PictureConfig.fps)
    ap.add_argument('--tile', default='400x225', help='px of one camera view, WxH')
    ap.add_argument('--png-frames', action='store_true')
    a = ap.parse_args(argv)
    from .topic_frames import EpisodeError, from_bag
    try:
        tw, th = (int(v) for v in a.tile.lower().split('x'))
        cfg = PictureConfig(frames=a.frames, fps=a.fps, png_frames=a.png_frames,
                            style=MosaicStyle(tile=(tw, th), inset_height=max(32, th * 4 // 9)))
        cfg.validate()
        if a.bag is not None:
            episode = from_bag(a.bag, a.scenario)
        else:
            from .sim_frames import from_fast_sim
            episode = from_fast_sim(a.fast_sim, a.world_seed)
        result = write_pictures(episode, a.out, cfg)
    except (ValueError, EpisodeError, OSError) as exc:
        print(f'episode_pictures: error: {exc}', file=sys.stderr)
        return 2
    print(f"episode_pictures: {result['frames']} frames in {result['seconds']} s: "
          + ', '.join(result['files'].values()), flush=True)
    for note in result['notes']:
        print(f'episode_pictures: note: {note}', file=sys.stderr, flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
