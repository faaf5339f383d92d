"""The option-level multi-camera env the Global Planner trains on, ROS-free.

One planner step (paper section 3.3, figure 4) hands every camera's ``LeaRuntime`` the same
AssignmentSet; then all LEAs run concurrently in simulated time on one ``World`` until a subset
of them has finished, and the planner decides again. The LEAs are the real thing: the runtime
and executor lea_node runs, built by ``config.make_runtime`` from lea_node's parameters
(standalone mode off, as in evaluation: the env is the planner), with the shipped policy, fed
every frame by ``lea_on_world.LeaScheduler`` (decision frames rendered for appearance features;
rays and foot points as lea_node annotates them).

**Frame by frame.** The LEAs run on ``lea_on_world.LeaScheduler``, the one loop that runs LEAs
on a World: every frame each camera takes (the World's frame clock) is presented to its runtime,
which decides on the frames its readiness rule allows (the end of a velocity command plus
settle time; a still head after an absolute move) and feeds the others to the success rule.
Heads that are not deciding keep executing their commands. The World's per-frame success rule
(``World.enhanced``) and the LEAs' DONE count the same frames.

**When a step ends.** A camera *works* in a step if its LEA runs a task in it (a new one or one
it keeps). The step ends at the first moment some working camera's LEA is no longer busy (DONE,
LOST, FAILED, or idle), after every camera due at that moment has decided; the others keep
their tasks, and ``assignments.make_assignments`` locks them in the next decision (the runtime
does not restart a locked repeat, nor a DONE task sent again: it holds that one, which is no
work). A step in which no camera works (every LEA idle or finished and none given a task) only
lets ``idle_step_time`` pass (1 s, as gpa_node decides every ``idle_decision_period`` while
no camera has a task: with one frame, a planner that leaves every camera idle while it waits
for an arrival spent ``max_steps`` in a few seconds); a step never lasts longer than
``max_step_time``.

**Observation** (``PlannerInput``): per camera only what gpa_node hears: the head state now,
the latest frame's detections as lea_node publishes them, and a LeaReport of the runtime's
status. The one difference: ``Detection.truth_id`` is cleared (NO_ID). The planner must never
read it, so the env does not hand it over; ``info['detection_truth']`` carries it beside the
observation for metrics (e.g. scoring a tracker's association).

**Reward** (eq. 8-10, simulator truth, allowed for rewards and metrics only):
``r = lambda * coverage + (1 - lambda) * confidence`` on the frame the step ends with.
- coverage (eq. 8): the fraction of the scenario's targets that at least one camera detects
  in that frame (the detection the success rule counts: in view and the noisy score over the
  detector's threshold).
- confidence (eq. 9, "C_i, the confidence of the detected target for camera i at the moment
  a portion of the cameras complete their tasks", mean over all n cameras): C_i is the
  observed score, in camera i's frame, of the target its LEA is on (the truth id of the LEA's
  latest matched detection); 0 for a camera without a task or whose LEA has not found its
  target. An idle camera thus lowers the mean, as n counts every camera.

**Beyond the paper** (``enhance_bonus`` > 0, off by default): eq. 9 pays a camera for the
confidence it sees, whether or not that target still needs work, so two cameras on one target
earn as much as two targets enhanced. The bonus adds ``enhance_bonus * (targets the success
rule confirmed in this step) / (targets)``: over an episode it sums to ``enhance_bonus * VERA``,
and with the discount it pays more for the same targets enhanced sooner.

**Termination** (section 4.2.2: "the average confidence of all observed targets reaches 0.8
or above for two consecutive steps"; truncation after ``max_steps`` planner steps). The *mean
confidence* at a step's end is the mean over all the scenario's targets of
- for a target the one success rule has confirmed (``World.enhanced``): the best observed score
  any camera reached for it since reset: it is processed, and need not be held in view;
- for any other: the best observed score some camera gives it in the step's last frame (0 if
  no camera detects it now).
All targets, not only the detected ones, so that an episode cannot end by never finding one.
The current score for targets still to do is what makes "two consecutive steps" mean
something: the rest must be seen well on both. Measured with a nearest-target planner on 60
base episodes: the plain best-so-far mean (monotone) ended 3- and 4-target episodes after 2-3
steps with 69 % and 63 % of their targets enhanced (this rule: 89 % and 80 %; all 10 steps:
89 % and 82 %), and the plain current mean never ended a 4-target episode (three zoomed
cameras cannot hold four targets).

Evaluation ends episodes differently (``end_when='all_enhanced'``): when the success rule has
held for every target, or at ``max_steps`` / ``max_episode_time``. The paper's rule is a
training signal; with it an episode may stop with targets still to do, which would cap VERA
by the rule rather than by the planner. ``record()`` hands the episode to the metrics
(``record.EpisodeRecorder``).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from ptz_common.assignment import AssignmentSet
from ptz_common.detection import NO_ID
from ptz_gpa_node.observation import CameraObservation, LeaReport, PlannerInput
from ptz_lea_node.config import LeaNodeConfig, make_runtime
from ptz_lea_node.features import FeatureExtractor
from ptz_lea_node.policies import make_policy
from ptz_lea_node.runtime import STAMP_TOLERANCE, LeaRuntime
from ptz_lea_node.task import ACTIVE, TaskState
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES
from ptz_sim_node.world import World

from . import lea_on_world as sa
from .metrics import EpisodeRecord, enhanced_share
from .record import EpisodeRecorder
from .scenario_pool import ScenarioPool

END_WHEN = ('paper', 'all_enhanced')


@dataclass(frozen=True)
class OptionEnvConfig:
    suite: str = 'base'              # scenarios drawn uniformly from this suite (base | complex | scale)
    suite_seed: int = 100            # the suite's seed; training keeps to 100..999 (cases.TRAINING_SEEDS)
    scenarios: tuple = ()            # Scenario objects to draw from instead of the suite
    # The LEA's parameters: lea_node's defaults (policy 'trained' = the shipped weights), but no
    # standalone mode: the env is the planner, and a step may outlast standalone_timeout.
    lea: LeaNodeConfig = field(default_factory=lambda: LeaNodeConfig(standalone=False))
    features: bool = True            # render decision frames for appearance features (False:
                                     # the comparator matches by position only; faster)
    coverage_weight: float = 0.5     # lambda of eq. 10
    enhance_bonus: float = 0.0       # beyond the paper: reward for each target the success rule
                                     # confirms in the step, times this / the target count
    max_step_time: float = 20.0      # s of simulated time one planner step may last at most
    idle_step_time: float = 1.0      # s a step lasts when no LEA works: gpa_node's idle_decision_period; 0 = one frame
    max_steps: int = 10              # planner steps before truncation
    done_mean_confidence: float = 0.8   # termination: mean confidence to reach ...
    done_steps: int = 2              # ... on this many consecutive steps
    end_when: str = 'paper'          # 'paper': the rule above (training); 'all_enhanced': when
                                     # every target is enhanced (evaluation: AS and time to all)
    max_episode_time: float = math.inf  # s of simulated time after which an episode is truncated

    def validate(self) -> None:
        problems = []
        if not self.scenarios and self.suite not in SIZES:
            problems.append(f'suite {self.suite!r} is not one of {list(SIZES)}')
        if not all(isinstance(s, Scenario) for s in self.scenarios):
            problems.append('scenarios must be ptz_sim_node Scenario objects')
        if not 0.0 <= self.coverage_weight <= 1.0:
            problems.append(f'coverage_weight must be in [0, 1], got {self.coverage_weight}')
        if not (math.isfinite(self.enhance_bonus) and self.enhance_bonus >= 0):
            problems.append(f'enhance_bonus must be a finite number >= 0, got {self.enhance_bonus}')
        if not self.max_step_time > 0:
            problems.append(f'max_step_time must be > 0, got {self.max_step_time}')
        if not self.idle_step_time >= 0:
            problems.append(f'idle_step_time must be >= 0, got {self.idle_step_time}')
        if self.max_steps < 1 or self.done_steps < 1:
            problems.append('max_steps and done_steps must be >= 1')
        if self.end_when not in END_WHEN:
            problems.append(f'end_when {self.end_when!r} is not one of {list(END_WHEN)}')
        if not self.max_episode_time > 0:
            problems.append(f'max_episode_time must be > 0, got {self.max_episode_time}')
        if self.lea.standalone:
            # The runtime would pick its own targets whenever a step outlasts the timeout.
            problems.append('lea.standalone must be False: the env is the planner')
        if problems:
            raise ValueError('option env: ' + '; '.join(problems))
        self.lea.validate()


# ---- reward and termination: pure functions of truth arrays ------------------------------

def coverage(observed: np.ndarray) -> float:
    """Eq. 8: the fraction of targets (columns of the cameras x targets observed scores, 0 =
    not detected) that some camera detects; 1 for a scene without targets."""
    observed = np.asarray(observed, dtype=np.float64)
    if observed.shape[1] == 0:
        return 1.0
    return float(np.count_nonzero((observed > 0).any(axis=0))) / observed.shape[1]


def camera_confidences(observed: np.ndarray, on_target: list[int | None]) -> np.ndarray:
    """C_i of eq. 9: camera i's observed score of the target (column index) its LEA is on,
    0 where ``on_target[i]`` is None."""
    return np.array([0.0 if t is None else float(observed[i, t]) for i, t in enumerate(on_target)])


def reward(cov: float, confidences, coverage_weight: float) -> float:
    """Eq. 10 with eq. 9's mean over all cameras."""
    conf = float(np.mean(confidences)) if len(confidences) else 0.0
    return coverage_weight * cov + (1.0 - coverage_weight) * conf


def episode_done(history, threshold: float, steps: int) -> bool:
    """Whether the last ``steps`` values of the mean confidence all reach ``threshold``."""
    return len(history) >= steps and all(h >= threshold for h in history[-steps:])


# ---- the env --------------------------------------------------------------------------------

class OptionEnv:
    """Gymnasium-style: ``reset(seed, options) -> (PlannerInput, info)`` and
    ``step(AssignmentSet) -> (PlannerInput, reward, terminated, truncated, info)``.
    ``options``: ``scenario`` (a Scenario, or an index into the suite / ``scenarios``) and
    ``world_seed`` (the World's noise stream), both drawn from the env's rng by default."""

    def __init__(self, cfg: OptionEnvConfig = OptionEnvConfig()):
        cfg.validate()
        self.cfg = cfg
        self.space = cfg.lea.action_space()
        self.features = FeatureExtractor(cfg.lea.feature_config()) if cfg.features else None
        self.rng = np.random.default_rng()
        self._policies: list = []          # one per camera index, as one lea_node per camera
        self._pool = ScenarioPool(cfg.suite, cfg.suite_seed, cfg.scenarios)
        self.world: World | None = None
        self.runtimes: list[LeaRuntime] = []
        self.total_steps = 0               # planner steps since construction (speed reports)
        self.total_decisions = 0           # frames an LEA executor decided on, since construction

    # ---- episode ---------------------------------------------------------------------
    def _policy(self, cam: int):
        while len(self._policies) <= cam:
            c = self.cfg.lea
            self._policies.append(make_policy(c.policy, self.space, c.policy_weights or None,
                                              c.rule_zoom_time))
        return self._policies[cam]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        scenario, world_seed = self._pool.episode(options, self.rng)
        w = self.world = World(scenario, seed=int(world_seed))
        self.runtimes = [make_runtime(self.cfg.lea, cid, self._policy(c), self.space, now=w.time)
                         for c, cid in enumerate(w.camera_ids)]
        for c, rt in enumerate(self.runtimes):
            rt.on_state(w.head_state(c))
        self.sched = sa.LeaScheduler(w, self.runtimes, self.features)
        self.steps = 0
        self.last_decision_step: int | None = None
        self.recorder = EpisodeRecorder(w)       # truth, for the reward, termination and metrics
        self.history: list[float] = []
        self.over = False
        info = {'scenario': scenario.name, 'world_seed': int(world_seed),
                'target_ids': w.target_ids, 'mean_confidence': self.mean_confidence,
                'detection_truth': self._detection_truth()}
        return self._observe(), info

    @property
    def best(self) -> np.ndarray:
        """Best observed score per target since reset (truth)."""
        return self.recorder.best

    def record(self) -> EpisodeRecord:
        """The episode so far as the metrics read it (one entry per planner step)."""
        return self.recorder.record()

    @property
    def mean_confidence(self) -> float:
        """The termination quantity now (module docstring); 1 for a scene without targets."""
        w = self.world
        if not w.num_targets:
            return 1.0
        current = w.observed_confidence().max(axis=0)
        return float(np.where(w.enhanced(), self.best, current).mean())

    def _track_best(self) -> None:
        self.recorder.frame()

    # ---- one planner step -------------------------------------------------------------
    def step(self, assignments: AssignmentSet):
        if self.world is None:
            raise RuntimeError('option env: reset() before step()')
        if self.over:
            raise RuntimeError('option env: the episode is over; reset() first')
        d = int(assignments.decision_step)
        if self.last_decision_step is not None and d <= self.last_decision_step:
            # The runtime keeps a task whose decision step repeats: a reused number would
            # silently stop a finished LEA from taking its next task.
            raise ValueError(f'decision_step {d} does not follow {self.last_decision_step}')
        self.last_decision_step = d
        w = self.world
        t0 = w.time
        enhanced_before = w.enhanced()
        before = [rt.lea.machine.task for rt in self.runtimes]
        for rt in self.runtimes:
            rt.on_assignments(assignments, now=w.time)
        finished, timed_out, log = self._run(t0, before)
        self.steps += 1
        self.total_steps += 1
        self.total_decisions += sum(1 for e in log if e[3])

        # Truth from here on: reward, termination and metrics, never the observation.
        observed = w.observed_confidence()
        on_target = []
        for rt in self.runtimes:
            s = rt.status()
            on = s.state != TaskState.IDLE and s.truth_id in w.target_ids
            on_target.append(w.target_ids.index(s.truth_id) if on else None)
        cov = coverage(observed)
        confs = camera_confidences(observed, on_target)
        r = reward(cov, confs, self.cfg.coverage_weight)
        self.history.append(self.mean_confidence)
        self.recorder.step_end()
        enhanced, enhanced_nf = w.enhanced(), w.enhanced_noise_free()
        newly = int(np.count_nonzero(enhanced & ~enhanced_before))
        if self.cfg.enhance_bonus and w.num_targets:
            r += self.cfg.enhance_bonus * newly / w.num_targets
        if self.cfg.end_when == 'all_enhanced':
            terminated = bool(enhanced.all())
        else:
            terminated = episode_done(self.history, self.cfg.done_mean_confidence, self.cfg.done_steps)
        truncated = not terminated and (
            self.steps >= self.cfg.max_steps
            or w.time - self.recorder.start_time >= self.cfg.max_episode_time - STAMP_TOLERANCE)
        self.over = terminated or truncated
        info = {
            'step': self.steps, 'decision_step': d, 'sim_time': w.time, 'step_time': w.time - t0,
            'finished': finished, 'timed_out': timed_out, 'lea_frames': len(log),
            'newly_enhanced': newly,
            'lea_decisions': sum(1 for e in log if e[3]),
            # (time, camera id, commands, decided) of every frame handed to an LEA runtime
            'decisions': tuple(log),
            'coverage': cov, 'coverage_noise_free': coverage(w.visible_matrix()),
            'confidence': float(np.mean(confs)) if len(confs) else 0.0,
            'camera_confidence': dict(zip(w.camera_ids, confs.tolist())),
            'mean_confidence': self.history[-1],
            'best_confidence': tuple(self.best.tolist()), 'target_ids': w.target_ids,
            'current_confidence': tuple(observed.max(axis=0).tolist()) if w.num_targets else (),
            'enhanced': tuple(bool(x) for x in enhanced),
            'enhanced_noise_free': tuple(bool(x) for x in enhanced_nf),
            'vera': enhanced_share(enhanced), 'vera_noise_free': enhanced_share(enhanced_nf),
            'lea_states': {rt.camera_id: rt.lea.state.name for rt in self.runtimes},
            'detection_truth': self._detection_truth(),
        }
        return self._observe(), r, terminated, truncated, info

    def _run(self, t0: float, before: list) -> tuple[tuple[str, ...], bool, list]:
        """All LEAs, frame by frame, until a working one finishes (module docstring)."""
        w, cfg = self.world, self.cfg
        end = min(t0 + cfg.max_step_time, self.recorder.start_time + cfg.max_episode_time)
        working: set[int] = set()
        log: list = []
        active = [c for c, rt in enumerate(self.runtimes) if sa.busy(rt)]
        # Every camera looks at its current frame first: its assignment applies there.
        cams = list(active)
        while active:
            finished = []
            for c in cams:
                if c not in active:
                    continue
                rt = self.runtimes[c]
                look = self.sched.present(c)
                if look.deciding:
                    # Decided: the executor stepped its task on the frame (not: it only took a
                    # repeat of its running task, or it has no task).
                    decided = look.result.report and rt.lea.machine.task is not None
                    log.append((w.time, w.camera_ids[c], look.commands, decided))
                task = rt.lea.machine.task
                # A new task this step, or the running one kept: this camera works. (A task the
                # planner ended with NO_TARGET is not a finish.)
                if task is not None and (task.state in ACTIVE or task is not before[c]):
                    working.add(c)
                if not sa.busy(rt):
                    active.remove(c)
                    if c in working:
                        finished.append(c)
            if finished:
                return tuple(w.camera_ids[c] for c in finished), False, log
            if not active:
                break
            cams = self.sched.next_frame(end)
            if cams is None:
                break
            self._track_best()
        if not working:
            # Nothing to wait for: let a little time pass, so the planner sees a new frame.
            self._pass(cfg.idle_step_time or 1.0 / float(w.frame_rates.max()))
            return (), False, log
        self._pass(end - w.time)
        return (), True, log

    def _pass(self, dt: float) -> None:
        """Let ``dt`` s pass, frame by frame, with no LEA busy (the recorder sees every frame)."""
        until = self.world.time + dt
        while self.sched.next_frame(until) is not None:
            self._track_best()
        if until > self.world.time:
            self.world.advance(until - self.world.time)

    # ---- what the planner hears ------------------------------------------------------------
    def _frame(self, c: int) -> list:
        """Camera ``c``'s annotated detections of its latest frame, with features, rendered once
        per frame (the LEA and the observation share it)."""
        return self.sched.detections(c, features=True)

    def _observe(self) -> PlannerInput:
        w = self.world
        cams = []
        for c, rt in enumerate(self.runtimes):
            s = rt.status()
            report = LeaReport(state=int(s.state), target_id=int(s.target_id),
                               decision_step=int(s.decision_step), confidence=float(s.confidence),
                               best_confidence=float(s.best_confidence), steps=int(s.steps),
                               stamp=w.time)
            dets = tuple(dataclasses.replace(d, truth_id=NO_ID) for d in self._frame(c))
            cams.append(CameraObservation(camera_id=w.camera_ids[c], head=w.head_state(c),
                                          detections=dets, detections_stamp=w.frame_time(c), lea=report))
        return PlannerInput(stamp=w.time, cameras=tuple(cams))

    def _detection_truth(self) -> dict[str, tuple[int, ...]]:
        """Ground-truth id of each observed detection, camera by camera, in observation order."""
        return {self.world.camera_ids[c]: tuple(d.truth_id for d in self._frame(c))
                for c in range(len(self.runtimes))}
