r"""MADDPG (Lowe et al. 2017) for the flat camera-level env: the paper's table 2 baseline.

One agent per camera i (``flat_env``). Its action is the concatenation
:math:`a_i = [\mathrm{onehot}(type), u]`: an LEA action type (7) and a duration parameter
:math:`u \in [-1, 1]` mapped log-uniformly to seconds in the LEA's range
(``ptz_lea_node.action.DurationScale``). (Version 1 also chose a detection "slot" whose score
was paid; it moved nothing, so staying wide paid best: ``flat_env`` explains the reward now.)

**Actor** :math:`\mu_i(x_i)` (decentralised): an MLP on the agent's own input
:math:`x_i = [o_i, a_i^{prev}]`, its observation and its own previous action (as the LEA's
state carries :math:`a_{t-1}, d_{t-1}`; the controller keeps it, the env does not). It outputs
type logits, and the mean m and log-std s of the pre-squash duration. Sampling
(training, and the targets of the update) follows the original MADDPG code's distributions:
the discrete part by the straight-through Gumbel-softmax (temperature tau_g: a hard one-hot
forward, the gradient of :math:`\mathrm{softmax}((\ell + g) / \tau_g)` backward, g Gumbel
noise), the duration by a reparameterised Gaussian, :math:`u = \tanh(m + e^{s}\epsilon)`
(tanh keeps it in range and differentiable). Greedy acting (evaluation) takes the argmaxes
and :math:`u = \tanh(m)`.

**Critic** :math:`Q_i(x_1..x_N, a_1..a_N)` (centralised, one per agent): an MLP on every
agent's input and action.

**Update**, on a batch of joint transitions (x, a, r, x', d) from the replay memory, for each
agent i in turn (the team reward r is every agent's):

.. math::
    y = r + \gamma (1 - d)\, Q_i'(x', a_1', .., a_N'), \quad a_j' \sim \mu_j'(x_j')

    L(\theta^Q_i) = \mathrm{mean}\,(Q_i(x, a) - y)^2

    L(\theta^\mu_i) = -\mathrm{mean}\, Q_i(x, a_1, .., \hat a_i, .., a_N)
                      + 10^{-3}\, \mathrm{mean}(\text{actor outputs}^2),
    \quad \hat a_i \sim \mu_i(x_i)

(the other agents' actions come from the batch; the output penalty and the gradient-norm
clip of 0.5 are the original code's), then every target network moves softly,
:math:`\theta' \leftarrow \tau \theta + (1 - \tau) \theta'`.

**Stacked agents.** The N actors (and the N critics) are separate networks, but their layers
are stored stacked (``AgentLinear``: one [N, in, out] weight, slice j is agent j's layer) and
run in one call; losses are summed over agents, whose parameters are disjoint, so each agent
gets exactly its own gradient; the gradient clip is per agent and Adam is elementwise. At
these sizes on one CPU thread that cuts about a third of an update's cost (measured: 16.6
-> 10.8 ms for a batch of 256 and 3 agents).

**Truth.** Nothing here reads simulator truth: actors and critics see the env's observations
(head state and detections) and the agents' actions; the reward the critics regress on is
computed from truth by ``flat_env``, which is allowed for rewards. ``play`` returns the
metrics' ``EpisodeRecord`` (truth, for evaluation only).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ptz_lea_node.action import NUM_TYPES, DurationScale

from .flat_env import FlatEnv
from .metrics import EpisodeRecord

FORMAT = 'ptz_gpa_node.maddpg_actors'
VERSION = 2                     # 1 had a detection-slot action (module docstring)
LOG_STD_RANGE = (-5.0, 1.0)    # pre-squash duration noise, e^-5 (greedy-like) .. e^1 (wide)
OUTPUT_PENALTY = 1e-3           # the original code's regulariser on the actor's outputs
GRAD_CLIP = 0.5                 # the original code's gradient-norm clip


@dataclass(frozen=True)
class MaddpgConfig:
    num_agents: int = 3            # cameras
    obs_dim: int = 35              # flat_env observation per camera
    hidden: int = 64               # two hidden layers of this width (the original code's 64)
    d_min: float = 0.2             # s, duration range of the actions
    d_max: float = 2.0

    def validate(self) -> None:
        if self.num_agents < 1 or self.obs_dim < 1 or self.hidden < 1:
            raise ValueError(f'maddpg config: sizes must be positive (got {self})')
        if not 0 < self.d_min < self.d_max:
            raise ValueError(f'maddpg config: need 0 < d_min < d_max (got {self.d_min}, {self.d_max})')

    @property
    def action_dim(self) -> int:
        return NUM_TYPES + 1

    @property
    def input_dim(self) -> int:
        """An actor's input: the observation and the agent's previous action."""
        return self.obs_dim + self.action_dim

    @staticmethod
    def for_env(env: FlatEnv, num_agents: int, hidden: int = 64) -> 'MaddpgConfig':
        return MaddpgConfig(num_agents=num_agents, obs_dim=env.obs_dim, hidden=hidden,
                            d_min=env.d_min, d_max=env.d_max)


class AgentLinear(nn.Module):
    """N independent linear layers, one per agent, applied at once: [B, N, n_in] -> [B, N, n_out].
    Agent j's slice is its own layer (nn.Linear's init); stacking only saves the per-call
    overhead of N small layers, which dominates at these sizes on one CPU thread."""

    def __init__(self, n: int, n_in: int, n_out: int):
        super().__init__()
        bound = 1.0 / math.sqrt(n_in)
        self.weight = nn.Parameter(torch.empty(n, n_in, n_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, n_out).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.einsum('bni,nio->bno', x, self.weight) + self.bias


def agent_mlp(n: int, n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    """Per agent: two hidden ReLU layers of ``hidden`` units (the original code's MLP)."""
    return nn.Sequential(AgentLinear(n, n_in, hidden), nn.ReLU(), AgentLinear(n, hidden, hidden),
                         nn.ReLU(), AgentLinear(n, hidden, n_out))


class Actors(nn.Module):
    """mu_1..mu_N: agent j's own input -> its type logits, duration mean and
    log-std (pre-tanh). Input [B, N, input_dim]; each agent sees only its own row."""

    def __init__(self, cfg: MaddpgConfig):
        super().__init__()
        self.cfg = cfg
        self.net = agent_mlp(cfg.num_agents, cfg.input_dim, cfg.hidden, NUM_TYPES + 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)

    def act(self, x: torch.Tensor, explore: bool, temperature: float = 1.0):
        """(actions [B, N, action_dim], raw outputs [B, N, .]): a sample (module docstring)
        when ``explore``, else the greedy actions; differentiable where sampling allows."""
        out = self.net(x)
        kind, mean = out[..., :NUM_TYPES], out[..., NUM_TYPES]
        if explore:
            kind = F.gumbel_softmax(kind, tau=temperature, hard=True)
            std = out[..., -1].clamp(*LOG_STD_RANGE).exp()
            u = torch.tanh(mean + std * torch.randn_like(mean))
        else:
            kind = F.one_hot(kind.argmax(-1), NUM_TYPES).to(out.dtype)
            u = torch.tanh(mean)
        return torch.cat([kind, u[..., None]], dim=-1), out


class Critics(nn.Module):
    """Q_1..Q_N: every agent's input and action -> one value per agent's critic."""

    def __init__(self, cfg: MaddpgConfig):
        super().__init__()
        self.n = cfg.num_agents
        self.net = agent_mlp(cfg.num_agents, cfg.num_agents * (cfg.input_dim + cfg.action_dim),
                             cfg.hidden, 1)

    def forward(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """x [B, N, input_dim], a [B, N, action_dim] (or [B, N, N, .]: critic i's own joint
        action in row i) -> [B, N], Q_i in column i."""
        b = x.shape[0]
        joint_x = x.reshape(b, 1, -1).expand(b, self.n, -1)
        joint_a = a.reshape(b, self.n, -1) if a.dim() == 4 else a.reshape(b, 1, -1).expand(b, self.n, -1)
        return self.net(torch.cat([joint_x, joint_a], dim=-1)).squeeze(-1)


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.mul_(1.0 - tau).add_(s, alpha=tau)


def clip_per_agent(module: nn.Module, max_norm: float) -> None:
    """The original code's gradient-norm clip, per agent: agent j's gradient (slice j of every
    stacked parameter) is scaled to norm <= max_norm on its own."""
    grads = [p.grad.reshape(p.shape[0], -1) for p in module.parameters() if p.grad is not None]
    norm = torch.cat(grads, dim=1).norm(dim=1)
    scale = (max_norm / (norm + 1e-6)).clamp(max=1.0)
    for p in module.parameters():
        if p.grad is not None:
            p.grad.mul_(scale.reshape(-1, *([1] * (p.dim() - 1))))


class Maddpg:
    """The learner: N actors and critics (stacked, module docstring), their target copies
    and Adam optimisers (elementwise, so one optimiser over the stack is N of them)."""

    def __init__(self, cfg: MaddpgConfig, lr: float = 1e-3, gamma: float = 0.9, tau: float = 0.01,
                 temperature: float = 1.0):
        cfg.validate()
        self.cfg, self.gamma, self.tau, self.temperature = cfg, gamma, tau, temperature
        self.actors, self.critics = Actors(cfg), Critics(cfg)
        self.target_actors, self.target_critics = Actors(cfg), Critics(cfg)
        self.target_actors.load_state_dict(self.actors.state_dict())
        self.target_critics.load_state_dict(self.critics.state_dict())
        self.actor_opt = torch.optim.Adam(self.actors.parameters(), lr=lr)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=lr)
        n = cfg.num_agents
        # mask[i, j] = 1 where critic i's joint action takes agent j's fresh policy sample.
        self._own = torch.eye(n).reshape(1, n, n, 1)

    def update(self, x, a, r, x2, done) -> dict:
        """One MADDPG update (module docstring) on tensors x, x2 [B, N, input_dim],
        a [B, N, action_dim], r, done [B]; returns the mean over agents of the critic and
        actor losses. Critic i's step depends only on the targets and the batch, and actor
        i's only on critic i, so updating all critics, then all actors, is the per-agent
        loop of the original code."""
        with torch.no_grad():
            a2, _ = self.target_actors.act(x2, True, self.temperature)
            y = r[:, None] + self.gamma * (1.0 - done[:, None]) * self.target_critics(x2, a2)
        q = self.critics(x, a)
        q_losses = ((q - y) ** 2).mean(dim=0)               # [N], agent i's MSE
        self.critic_opt.zero_grad()
        q_losses.sum().backward()
        clip_per_agent(self.critics, GRAD_CLIP)
        self.critic_opt.step()

        mine, raw = self.actors.act(x, True, self.temperature)
        # Critic i sees agent i's fresh sample and the others' stored actions.
        joint = self._own * mine[:, None] + (1.0 - self._own) * a[:, None]
        self.critics.requires_grad_(False)       # the actor step moves the actors only
        p_losses = -self.critics(x, joint).mean(dim=0) + OUTPUT_PENALTY * raw.pow(2).mean(dim=(0, 2))
        self.actor_opt.zero_grad()
        p_losses.sum().backward()
        self.critics.requires_grad_(True)
        clip_per_agent(self.actors, GRAD_CLIP)
        self.actor_opt.step()
        soft_update(self.target_actors, self.actors, self.tau)
        soft_update(self.target_critics, self.critics, self.tau)
        return {'critic_loss': float(q_losses.detach().mean()),
                'actor_loss': float(p_losses.detach().mean())}


class ReplayBuffer:
    """Joint transitions (x, a, r, x', done) of all agents, oldest overwritten first."""

    def __init__(self, capacity: int, cfg: MaddpgConfig, rng: np.random.Generator):
        n = cfg.num_agents
        self.x = np.zeros((capacity, n, cfg.input_dim), np.float32)
        self.x2 = np.zeros_like(self.x)
        self.a = np.zeros((capacity, n, cfg.action_dim), np.float32)
        self.r = np.zeros(capacity, np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.capacity, self.pos, self.full, self.rng = capacity, 0, False, rng

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(self, x, a, r: float, x2, done: bool) -> None:
        p = self.pos
        self.x[p], self.a[p], self.r[p], self.x2[p], self.done[p] = x, a, r, x2, float(done)
        self.pos = (p + 1) % self.capacity
        self.full = self.full or self.pos == 0

    def sample(self, n: int):
        idx = self.rng.integers(0, len(self), n)
        t = torch.as_tensor
        return t(self.x[idx]), t(self.a[idx]), t(self.r[idx]), t(self.x2[idx]), t(self.done[idx])


class MaddpgController:
    """The decentralised actors at run time: each camera's actor on its own observation and
    its own previous action. ``act`` is greedy unless ``explore`` (training's sampling)."""

    def __init__(self, actors: 'Actors', explore: bool = False, temperature: float = 1.0):
        self.actors, self.cfg = actors, actors.cfg
        self.explore, self.temperature = explore, temperature
        self.scale = DurationScale(self.cfg.d_min, self.cfg.d_max)
        self.reset()

    def reset(self) -> None:
        """A new episode: no previous action (all zeros)."""
        self.previous = np.zeros((self.cfg.num_agents, self.cfg.action_dim), np.float32)

    def inputs(self, observations) -> np.ndarray:
        """(N, input_dim): each agent's observation and its previous action."""
        try:
            obs = np.asarray(observations, dtype=np.float32)
        except (TypeError, ValueError) as exc:
            raise ValueError(f'maddpg controller: observations are not numbers ({exc})') from None
        if obs.shape != (self.cfg.num_agents, self.cfg.obs_dim):
            raise ValueError(f'maddpg controller: observations must have shape '
                             f'({self.cfg.num_agents}, {self.cfg.obs_dim}), got {obs.shape}')
        if not np.all(np.isfinite(obs)):
            raise ValueError('maddpg controller: observations must be finite')
        return np.concatenate([obs, self.previous], axis=1)

    def step(self, observations):
        """(inputs [N, input_dim], action vectors [N, action_dim], env actions [N, 2])."""
        x = self.inputs(observations)
        with torch.no_grad():
            vec, _ = self.actors.act(torch.as_tensor(x)[None], self.explore, self.temperature)
        self.previous = vec[0].numpy().astype(np.float32)
        return x, self.previous.copy(), self.env_actions(self.previous)

    def act(self, observations) -> np.ndarray:
        return self.step(observations)[2]

    def env_actions(self, vec: np.ndarray) -> np.ndarray:
        """Action vectors -> the env's (type, duration) rows."""
        kind = vec[:, :NUM_TYPES].argmax(1)
        duration = self.scale.seconds(vec[:, -1])
        return np.stack([kind, duration], axis=1).astype(np.float64)


def play(controller: MaddpgController, env: FlatEnv, seed: int | None = None,
         scenario=None, world_seed: int | None = None) -> EpisodeRecord:
    """One episode of ``controller`` on ``env`` (greedy unless the controller explores) until
    every target is enhanced or the time limit; returns its record (one step per joint step).
    ``world_seed``: the World's noise stream (default: drawn from ``seed``), so that an
    evaluation can give every method the same one."""
    options = {'scenario': scenario}
    if world_seed is not None:
        options['world_seed'] = int(world_seed)
    obs, _ = env.reset(seed=seed, options=options)
    if env.num_cameras != controller.cfg.num_agents:
        raise ValueError(f'play: {env.num_cameras} cameras, controller has '
                         f'{controller.cfg.num_agents} agents')
    controller.reset()
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(controller.act(obs))
        done = terminated or truncated
    return env.record()


# ---- weights ---------------------------------------------------------------------------------

def save_actors(path, actors: Actors, meta: dict | None = None) -> None:
    """The actors (all agents' stacked parameters) and their config, for evaluation."""
    torch.save({'format': FORMAT, 'version': VERSION, 'config': dataclasses.asdict(actors.cfg),
                'actors': actors.state_dict(), 'meta': meta or {}}, path)


def load_actors(path) -> tuple[Actors, dict]:
    """(actors, meta) from ``save_actors``' file; ValueError for anything else."""
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as exc:
        # torch's own message suggests weights_only=False, which these files never need.
        raise ValueError(f'maddpg weights {path}: not a readable torch weights file '
                         f'({type(exc).__name__})') from None
    if not isinstance(blob, dict) or blob.get('format') != FORMAT:
        raise ValueError(f'maddpg weights {path}: not a MADDPG actors file (format {FORMAT!r})')
    if blob.get('version') != VERSION:
        raise ValueError(f'maddpg weights {path}: version {blob.get("version")} of the actors '
                         f'file, this code reads version {VERSION} (retrain: '
                         'scripts/maddpg_train.sh)')
    try:
        cfg = MaddpgConfig(**blob['config'])
        cfg.validate()
        actors = Actors(cfg)
        actors.load_state_dict(blob['actors'])
    except (KeyError, TypeError, RuntimeError, ValueError) as exc:
        raise ValueError(f'maddpg weights {path}: {exc}') from None
    actors.eval()
    return actors, dict(blob.get('meta') or {})


def load_controller(path) -> MaddpgController:
    return MaddpgController(load_actors(path)[0])
