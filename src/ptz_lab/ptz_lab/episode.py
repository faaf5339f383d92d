"""One greedy episode of a planner on the option-level env: the loop validation, comparison
and the figure tests share (training explores and stores transitions, so it keeps its own)."""
from __future__ import annotations

from .option_env import OptionEnv


def play(planner, env: OptionEnv, seed: int | None = None, options: dict | None = None) -> list:
    """Run ``planner`` (``reset`` / ``observe`` / ``decide``) greedily until the episode ends;
    returns one (decision, reward, info) per planner step."""
    obs, _ = env.reset(seed=seed, options=options)
    planner.reset()
    graph, done, steps = planner.observe(obs), False, []
    while not done:
        d = planner.decide(graph, len(steps) + 1)
        obs, reward, terminated, truncated, info = env.step(d.assignments)
        steps.append((d, float(reward), info))
        graph, done = planner.observe(obs), terminated or truncated
    return steps
