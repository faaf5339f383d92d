r"""The evaluation metrics of the paper's section 4.3 (eq. 15-19), ROS-free, plain numpy.

One :class:`EpisodeRecord` holds, for one episode of ``T`` planner steps and ``M`` targets,
what the metrics read; the functions take a non-empty sequence of records (one suite cell:
one method, one target count) and return plain floats. Every quantity is simulator truth,
allowed for metrics (never for a planner's observation).

The record
----------
- ``covered[t, j]`` is :math:`I_{j,t}`: target ``j`` is detected (in view and its noisy score
  over the detector threshold) by at least one camera in the frame planner step ``t`` ends
  with: what ``option_env.coverage`` counts.
- ``enhanced[t, j]``: the simulator's one success rule (observed confidence >= 0.9 on
  consecutive frames of one camera) has held for target ``j`` at some frame since reset, as
  ``World.enhanced()`` reads at the end of step ``t``. It is cumulative, so it must never go
  from True back to False along ``t``.
- ``initial_confidence[j]``: :math:`C_{i,j}^{initial}`, the best observed confidence of target
  ``j`` on the frame it was first detected; ``None`` for a target never detected in the
  episode (such a target is outside :math:`M_i`, see IAC/EAC).
- ``final_confidence[j]``: :math:`C_{i,j}^{enhance}`, the target's confidence when the episode
  is over ("after visual enhancement is completed"); ``None`` exactly where the initial one is.
  Which score the caller stores is its choice; the paper's MADDPG rows (EAC 0.45 below IAC
  0.86) show it is not a best-so-far score, which can never fall below the first one.
- ``frame_coverage``: ACR_time, the coverage averaged over every frame instant of the episode
  (the World's frame clock), the same samples for every method; ``None`` when not recorded.
  The paper's ACR (eq. 15, ``acr``) samples coverage at step ends only: 3-6 samples per
  episode for a planner, taken just when some LEA has zoomed in.
- ``step_times[t]``: the simulated time (s) at the end of step ``t``; ``start_time`` the time
  the episode began (reset).

Consistency is checked on construction (``ValueError``): at least one step and one target,
flags of shape ``(T, M)`` holding only booleans (or 0/1), confidences finite and in [0, 1],
``enhanced`` monotone and only on detected targets, a target covered at a step end has an
initial confidence, times finite, non-decreasing and not before ``start_time``.

The metrics
-----------
**ACR**, eq. 15:

.. math:: ACR = \frac{1}{N} \sum_{i=1}^N \bar{C}_i
              = \frac{1}{N} \sum_{i=1}^N \left(\frac{1}{T_i} \sum_{t=1}^T \bar{C}_{i,t} \right)

with the per-step coverage rate of eq. 8, :math:`r_t^{coverage} = \frac{1}{m}\sum_{j=1}^m
I_{j,t}` (m: the targets present in the scene, detected or not). :func:`acr` takes, per episode,
the mean over its own ``T_i`` steps of ``covered.mean(axis=1)``, then the plain mean over
episodes: an episode of 10 steps weighs the same as one of 2 (the per-episode mean first, as
the equation's brackets say, not the mean over all steps of all episodes).

**VERA**, eq. 16: :math:`VERA = \frac{N_{enhancement}}{N_{target}}`, "N_enhancement is the
number of targets that have completed visual enhancement and N_target is the total number of
targets in the experiment". :func:`vera` counts targets: the targets whose success rule held
at any step (``enhanced[-1]``), summed over the episodes, over all targets of all episodes
(detected or not: a target never found is a target not enhanced). Within one table row every
episode has the same target count, so this equals the mean of the per-episode shares; with
mixed counts it weighs every target the same.

**IAC / EAC**, eq. 17-18: :math:`IAC = \mu_{initial} \pm \sigma_{initial}`,
:math:`EAC = \mu_{enhance} \pm \sigma_{enhance}`, with

.. math:: \mu = \frac{1}{N} \sum_{i=1}^N C_i, \quad
          \sigma = \sqrt{\frac{1}{N} \sum_{i=1}^N (C_i - \mu)^2}, \quad
          C_i = \frac{1}{M_i} \sum_{j=1}^{M_i} C_{i,j}

"where M_i is the number of detected targets in the i-th experiment, C_i^initial is the mean of
the initial confidence values for all targets in the i-th experiment, and C_i^enhance is the
mean confidence after enhancement in the same experiment". So :func:`iac` / :func:`eac` first
average over the episode's *detected* targets (those with a confidence, not ``None``), all of
them, enhanced or not (averaging over enhanced targets only would put EAC >= 0.9 by
construction, and the paper's MADDPG EAC of 0.45 rules that out), then return the mean and the
*population* standard deviation (1/N, as written; 0 for one episode) of those per-episode
means. An episode that detected no target has no :math:`C_i` and is left out; with none left
the result is ``(nan, nan)``.

**AS**, eq. 19: :math:`AS = \frac{\sum_{i=1}^N B_i}{N}`, "B_i is the number of steps taken in
the i-th experiment": the mean over episodes of the number of planner (GPA) steps the episode
ran, i.e. its record's ``T``, whether it ended by the termination rule or by truncation.

**Time to all enhanced** (issue 11, not in the paper): per episode, ``step_times[t] -
start_time`` for the first step ``t`` at whose end every target is enhanced: the resolution is
the planner step, as the record holds the flags at step ends. An episode that never gets there
is *censored* at its end, ``step_times[-1] - start_time``: :func:`time_to_all` returns the mean
over all episodes with that rule (a lower bound on the true mean whenever some are censored, and
a failing method is never reported faster than its episodes last) together with the number of
episodes that did get there and the mean over those alone.

:func:`summarise` gives the dict of issue 11's JSON layout (``ACR``, ``VERA``, ``IAC_mean``,
``IAC_std``, ``EAC_mean``, ``EAC_std``, ``AS``, ``time_to_all_s``, ``episodes``; rates as
fractions in [0, 1]) plus ``time_to_all_reached``, the count of uncensored episodes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence

import numpy as np

__all__ = ['EpisodeRecord', 'TimeToAll', 'acr', 'vera', 'iac', 'eac', 'average_steps',
           'time_to_all', 'summarise', 'SUMMARY_KEYS', 'acr_time', 'enhanced_share']

SUMMARY_KEYS = ('ACR', 'ACR_time', 'VERA', 'IAC_mean', 'IAC_std', 'EAC_mean', 'EAC_std', 'AS',
                'time_to_all_s', 'episodes', 'time_to_all_reached')


def _flags(name: str, value) -> np.ndarray:
    """A (T, M) bool array from booleans or 0/1 values; anything else is an error."""
    try:
        a = np.asarray(value)
    except Exception as exc:  # ragged nested lists
        raise ValueError(f'{name}: not a (steps, targets) array of flags ({exc})') from None
    if a.dtype == object:
        raise ValueError(f'{name}: not a (steps, targets) array of flags (ragged rows?)')
    if a.ndim != 2:
        raise ValueError(f'{name}: expected shape (steps, targets), got {a.shape}')
    if a.dtype != bool:
        if not np.issubdtype(a.dtype, np.number):
            raise ValueError(f'{name}: flags must be booleans or 0/1, got dtype {a.dtype}')
        if not np.all((a == 0) | (a == 1)):
            raise ValueError(f'{name}: flags must be booleans or 0/1')
        a = a.astype(bool)
    return a.copy()


def _confidences(name: str, value, m: int) -> tuple:
    """A length-m tuple of float in [0, 1] or None (never detected)."""
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f'{name}: expected a sequence of {m} confidences') from None
    if len(items) != m:
        raise ValueError(f'{name}: {len(items)} values for {m} targets')
    out = []
    for j, c in enumerate(items):
        if c is None:
            out.append(None)
            continue
        try:
            f = float(c)
        except (TypeError, ValueError):
            raise ValueError(f'{name}[{j}]: not a number: {c!r}') from None
        if math.isnan(f):
            raise ValueError(f'{name}[{j}] is NaN (use None for a target never detected)')
        if not 0.0 <= f <= 1.0:
            raise ValueError(f'{name}[{j}] = {f} is outside [0, 1]')
        out.append(f)
    return tuple(out)


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode as the metrics read it (module docstring): ``T`` steps, ``M`` targets."""

    covered: np.ndarray                              # (T, M) bool, I_{j,t}
    enhanced: np.ndarray                             # (T, M) bool, World.enhanced() per step
    initial_confidence: tuple[Optional[float], ...]  # (M,) C^initial_{i,j}; None: never seen
    final_confidence: tuple[Optional[float], ...]    # (M,) C^enhance_{i,j}; None: never seen
    step_times: np.ndarray                           # (T,) simulated s at each step's end
    start_time: float = 0.0
    frame_coverage: Optional[float] = None           # ACR_time: coverage over every frame

    def __post_init__(self):
        cov = _flags('covered', self.covered)
        enh = _flags('enhanced', self.enhanced)
        if cov.shape[0] == 0:
            raise ValueError('episode has no steps')
        if cov.shape[1] == 0:
            raise ValueError('episode has no targets')
        if enh.shape != cov.shape:
            raise ValueError(f'enhanced has shape {enh.shape}, covered {cov.shape}')
        t_steps, m = cov.shape
        if np.any(enh[:-1] & ~enh[1:]):
            t, j = map(int, np.argwhere(enh[:-1] & ~enh[1:])[0])
            raise ValueError(f'enhanced is cumulative (World.enhanced), but target {j} is '
                             f'enhanced at step {t} and not at step {t + 1}')
        init = _confidences('initial_confidence', self.initial_confidence, m)
        final = _confidences('final_confidence', self.final_confidence, m)
        for j in range(m):
            if (init[j] is None) != (final[j] is None):
                raise ValueError(f'target {j}: initial and final confidence must both be None '
                                 f'(never detected) or both numbers')
            if init[j] is None and cov[:, j].any():
                raise ValueError(f'target {j} is covered at some step but has no initial '
                                 f'confidence')
            if init[j] is None and enh[-1, j]:
                raise ValueError(f'target {j} is enhanced but has no initial confidence')
        try:
            times = np.asarray(self.step_times, dtype=float)
            start = float(self.start_time)
        except (TypeError, ValueError) as exc:
            raise ValueError(f'step_times / start_time: not numbers ({exc})') from None
        if times.shape != (t_steps,):
            raise ValueError(f'step_times has shape {times.shape}, expected ({t_steps},)')
        if not (np.all(np.isfinite(times)) and math.isfinite(start)):
            raise ValueError('step_times and start_time must be finite')
        if times[0] < start or np.any(np.diff(times) < 0):
            raise ValueError('step_times must be non-decreasing and not before start_time')
        if self.frame_coverage is not None:
            fc = self.frame_coverage
            if isinstance(fc, bool) or not isinstance(fc, (int, float)) or not 0.0 <= fc <= 1.0:
                raise ValueError(f'frame_coverage must be a number in [0, 1] or None, got {fc!r}')
            object.__setattr__(self, 'frame_coverage', float(fc))
        object.__setattr__(self, 'covered', cov)
        object.__setattr__(self, 'enhanced', enh)
        object.__setattr__(self, 'initial_confidence', init)
        object.__setattr__(self, 'final_confidence', final)
        object.__setattr__(self, 'step_times', times)
        object.__setattr__(self, 'start_time', start)

    # ---- per-episode quantities ----------------------------------------------------------
    @property
    def steps(self) -> int:
        """B_i of eq. 19 (and T_i of eq. 15): the planner steps the episode ran."""
        return int(self.covered.shape[0])

    @property
    def num_targets(self) -> int:
        return int(self.covered.shape[1])

    def coverage_rates(self) -> np.ndarray:
        """(T,) the per-step coverage rate of eq. 8 (over all the scene's targets)."""
        return self.covered.mean(axis=1)

    def mean_coverage(self) -> float:
        """C-bar_i of eq. 15: the mean over this episode's steps of the coverage rate."""
        return float(self.coverage_rates().mean())

    def enhanced_count(self) -> int:
        """Targets enhanced by the episode's end (the success rule held at some step)."""
        return int(np.count_nonzero(self.enhanced[-1]))

    def mean_initial_confidence(self) -> Optional[float]:
        """C_i^initial of eq. 17: mean over the detected targets; None if none was detected."""
        vals = [c for c in self.initial_confidence if c is not None]
        return float(np.mean(vals)) if vals else None

    def mean_final_confidence(self) -> Optional[float]:
        """C_i^enhance of eq. 18: mean over the detected targets; None if none was detected."""
        vals = [c for c in self.final_confidence if c is not None]
        return float(np.mean(vals)) if vals else None

    def all_enhanced_time(self) -> Optional[float]:
        """Simulated seconds from start to the end of the first step with every target
        enhanced; None if the episode never got there."""
        done = np.flatnonzero(self.enhanced.all(axis=1))
        if done.size == 0:
            return None
        return float(self.step_times[done[0]] - self.start_time)

    def duration(self) -> float:
        """Simulated seconds from start to the end of the last step."""
        return float(self.step_times[-1] - self.start_time)


def _check(episodes) -> list[EpisodeRecord]:
    eps = list(episodes)
    if not eps:
        raise ValueError('no episodes')
    for k, e in enumerate(eps):
        if not isinstance(e, EpisodeRecord):
            raise ValueError(f'episode {k} is a {type(e).__name__}, not an EpisodeRecord')
    return eps


def acr(episodes: Sequence[EpisodeRecord]) -> float:
    """Eq. 15: mean over episodes of each episode's mean per-step coverage rate."""
    return float(np.mean([e.mean_coverage() for e in _check(episodes)]))


def acr_time(episodes: Sequence[EpisodeRecord]) -> Optional[float]:
    """ACR at the frame clock: mean over episodes of the coverage averaged over every frame of
    the episode (``frame_coverage``); None when some record has none (built by hand)."""
    vals = [e.frame_coverage for e in _check(episodes)]
    return None if any(v is None for v in vals) else float(np.mean(vals))


def enhanced_share(enhanced) -> float:
    """One episode's VERA now: the share of its targets the success rule has confirmed
    (``World.enhanced()``). The envs' per-step ``info['vera']`` is this; a scene without
    targets has none, and is an error rather than a 0 or a 1."""
    flags = np.asarray(enhanced, dtype=bool)
    if flags.size == 0:
        raise ValueError('VERA of a scene without targets is not defined')
    return float(flags.mean())


def vera(episodes: Sequence[EpisodeRecord]) -> float:
    """Eq. 16: targets enhanced over all targets, counted over all the episodes."""
    eps = _check(episodes)
    return sum(e.enhanced_count() for e in eps) / sum(e.num_targets for e in eps)


def _mean_std(values) -> tuple[float, float]:
    vals = [v for v in values if v is not None]
    if not vals:
        return math.nan, math.nan
    a = np.asarray(vals, dtype=float)
    return float(a.mean()), float(a.std())       # population std (1/N), as eq. 17-18


def iac(episodes: Sequence[EpisodeRecord]) -> tuple[float, float]:
    """Eq. 17: (mean, population std) over episodes of the per-episode mean initial
    confidence of the detected targets."""
    return _mean_std(e.mean_initial_confidence() for e in _check(episodes))


def eac(episodes: Sequence[EpisodeRecord]) -> tuple[float, float]:
    """Eq. 18: (mean, population std) over episodes of the per-episode mean final confidence
    of the detected targets (enhanced or not)."""
    return _mean_std(e.mean_final_confidence() for e in _check(episodes))


def average_steps(episodes: Sequence[EpisodeRecord]) -> float:
    """Eq. 19: the mean number of planner steps per episode."""
    return float(np.mean([e.steps for e in _check(episodes)]))


class TimeToAll(NamedTuple):
    mean_s: float          # over all episodes, a never-finished one counted at its end
    reached: int           # episodes in which every target got enhanced
    episodes: int
    mean_reached_s: float  # over the ``reached`` episodes alone; nan if none


def time_to_all(episodes: Sequence[EpisodeRecord], censor_at: float | None = None) -> TimeToAll:
    """Mean simulated seconds until every target is enhanced (module docstring: censored at
    the episode's end where that never happens, or at ``censor_at`` if that is later: an
    evaluation's time budget, so that a method whose episodes stop early by a step limit is
    not reported faster than the budget it failed to finish in)."""
    eps = _check(episodes)
    if censor_at is not None and not (math.isfinite(censor_at) and censor_at >= 0):
        raise ValueError(f'censor_at must be a finite number >= 0, got {censor_at}')
    floor = 0.0 if censor_at is None else float(censor_at)
    times = [e.all_enhanced_time() for e in eps]
    reached = [t for t in times if t is not None]
    censored = [t if t is not None else max(e.duration(), floor) for t, e in zip(times, eps)]
    return TimeToAll(mean_s=float(np.mean(censored)), reached=len(reached), episodes=len(eps),
                     mean_reached_s=float(np.mean(reached)) if reached else math.nan)


def summarise(episodes: Sequence[EpisodeRecord], censor_at: float | None = None) -> dict:
    """Issue 11's per-cell dict (``SUMMARY_KEYS``); rates as fractions in [0, 1];
    ``censor_at`` as in ``time_to_all``."""
    eps = _check(episodes)
    iac_m, iac_s = iac(eps)
    eac_m, eac_s = eac(eps)
    tta = time_to_all(eps, censor_at)
    return {'ACR': acr(eps), 'ACR_time': acr_time(eps), 'VERA': vera(eps), 'IAC_mean': iac_m, 'IAC_std': iac_s,
            'EAC_mean': eac_m, 'EAC_std': eac_s, 'AS': average_steps(eps),
            'time_to_all_s': tta.mean_s, 'episodes': len(eps),
            'time_to_all_reached': tta.reached}
