"""Episode frames from the fast simulator: one planner episode as the evaluation plays it.

``from_fast_sim`` runs ``ptz_gpa_node``'s option-level env with the GNN planner (the
evaluation's episode: until every target is enhanced, ``max_steps`` decisions or
``max_episode_time`` s) and takes a frame every time the env advances its World, which is every
moment some LEA looks at a frame (``option_env`` explains the event-driven schedule). Taking a
frame only reads the World (head states, detections, truth) and the LEA runtimes' statuses, so
the episode is the one the evaluation scores. Boxes are the simulator's detections with their
truth ids; the LEA's target is the detection its executor matched (exact, where the bag can
only match by position).
"""
from __future__ import annotations

from pathlib import Path

from .frames import NO_ID, Box, CameraFrame, Episode, EpisodeFrame, FusedTarget, TargetFrame, with_global_ids


def frame_from_world(world, runtimes=(), assignments=None, decision=None) -> EpisodeFrame:
    """The frame of a ``World`` now; ``runtimes``: the LEA runtimes per camera index,
    ``assignments``: the AssignmentSet in force, ``decision``: the planner Decision it came
    from (its fused targets)."""
    cams = []
    for c, cid in enumerate(world.camera_ids):
        hs = world.head_state(c)
        bx = tuple(Box(d.cx, d.cy, d.width, d.height, d.confidence, d.class_name, d.track_id, d.truth_id,
                       (d.ground[0], d.ground[1]) if d.ground is not None else None)
                   for d in world.detections_with_rays(c))
        gid, pos = NO_ID, None
        if assignments is not None:
            mine = assignments.for_camera(cid)
            if mine:
                gid = mine[0].target_id
                wp = mine[0].world_position
                pos = (float(wp[0]), float(wp[1])) if wp is not None else None
        state, conf, truth_id = '', 0.0, NO_ID
        if c < len(runtimes):
            s = runtimes[c].status()
            state, conf, truth_id = s.state.name, float(s.confidence), int(s.truth_id)
        cams.append(CameraFrame(
            camera_id=cid, pan=hs.pan, tilt=hs.tilt, zoom=hs.zoom, hfov=hs.hfov,
            mount=(hs.mount_x, hs.mount_y, hs.mount_z), mount_yaw=hs.mount_yaw,
            rates=(hs.pan_rate, hs.tilt_rate, hs.zoom_rate), image_size=tuple(world.image_sizes[c]),
            boxes=bx, box_source='sim', assigned_id=gid, assigned_position=pos, lea_state=state, lea_confidence=conf,
            lea_truth_id=truth_id))
    truth = world.truth()
    targets = tuple(TargetFrame(t.id, t.class_name, t.position[0], t.position[1], t.heading, t.enhanced)
                    for t in truth.targets)
    fused = ()
    if decision is not None:
        fused = tuple(FusedTarget(g.id, float(g.position[0]), float(g.position[1]), bool(g.position_known),
                                  bool(g.enhanced)) for g in decision.targets)
    step = assignments.decision_step if assignments is not None else 0
    return with_global_ids(EpisodeFrame(time=world.time, cameras=tuple(cams), targets=targets,
                                        fused=fused, decision_step=int(step)))


def _capturing_env(cfg, on_frame):
    from ptz_lab.option_env import OptionEnv

    class CapturingEnv(OptionEnv):
        # _track_best is where OptionEnv hands every World advance to its recorder; a frame is
        # taken at the same moments (after the recorder, reading only).
        def _track_best(self):
            super()._track_best()
            on_frame(self)

    return CapturingEnv(cfg)


def from_fast_sim(spec: str, world_seed: int | None = None, weights: str | Path | None = None,
                  max_steps: int = 10, max_episode_time: float = 30.0, features: bool = True) -> Episode:
    """One episode of scenario ``spec`` (``catalog.resolve``: e.g. ``suite:base:0:0``) in the
    fast simulator with the GNN planner. ``world_seed``: the World's noise stream (default: the
    suite index, as ``evaluate`` uses it, else 0); ``weights``: the planner's weights file
    (default: gpa_node's); ``features``: appearance features as lea_node computes them (off:
    faster, the LEAs then follow targets by position only)."""
    import torch

    from ptz_gpa_node.node_config import GpaNodeConfig
    from ptz_lab.baselines import make_planner
    from ptz_lab.option_env import OptionEnvConfig
    from ptz_sim_node.catalog import resolve

    from .topic_frames import EpisodeError
    try:
        scenario = resolve(spec)
    except Exception as exc:   # ScenarioError, OSError: one line naming the spec
        raise EpisodeError(f'fast sim: scenario {spec!r}: {exc}') from None
    if world_seed is None:
        parts = spec.split(':')
        world_seed = int(parts[3]) if spec.startswith('suite:') and len(parts) == 4 else 0
    if weights is None:
        weights = GpaNodeConfig.from_values(GpaNodeConfig.defaults()).weights_path
    torch.set_num_threads(1)
    state = {'assignments': None, 'decision': None}
    frames: list[EpisodeFrame] = []

    def on_frame(env):
        frames.append(frame_from_world(env.world, env.runtimes, state['assignments'], state['decision']))

    cfg = OptionEnvConfig(scenarios=(scenario,), end_when='all_enhanced', max_steps=max_steps,
                          max_episode_time=max_episode_time, features=features)
    env = _capturing_env(cfg, on_frame)
    planner = make_planner('gnn', weights)
    obs, _ = env.reset(seed=int(world_seed), options={'scenario': scenario, 'world_seed': int(world_seed)})
    planner.reset()
    on_frame(env)
    graph, done, step = planner.observe(obs), False, 0
    while not done:      # episode.play's loop, keeping each decision for the frames
        step += 1
        d = planner.decide(graph, step)
        state['assignments'], state['decision'] = d.assignments, d
        obs, _, terminated, truncated, _ = env.step(d.assignments)
        graph, done = planner.observe(obs), terminated or truncated
    return Episode(frames=frames, scenario=scenario, source=f'fast sim {spec}')
