"""The scenarios an env draws its episodes from: a seeded suite, generated lazily (a scenario is
built the first time it is drawn, then kept), or an explicit tuple of Scenario objects. The
option-level env and the flat MADDPG env share it, so both pick scenario i the same way."""
from __future__ import annotations

import numpy as np
from ptz_sim_node.scenario import Scenario
from ptz_sim_node.suites import SIZES, generate


class ScenarioPool:
    def __init__(self, suite: str, suite_seed: int, scenarios: tuple = ()):
        self.suite, self.suite_seed, self.scenarios = suite, suite_seed, tuple(scenarios)
        self._cache: dict[int, Scenario] = {}

    def __len__(self) -> int:
        return len(self.scenarios) if self.scenarios else SIZES[self.suite]

    def pick(self, choice, rng: np.random.Generator) -> Scenario:
        """``choice``: a Scenario (used as it is), an index into the pool, or None (uniform from
        ``rng``). Raises ValueError for an index out of range."""
        if isinstance(choice, Scenario):
            return choice
        n = len(self)
        i = int(rng.integers(n)) if choice is None else int(choice)
        if not 0 <= i < n:
            raise ValueError(f'scenario index {i} out of range 0..{n - 1}')
        if self.scenarios:
            return self.scenarios[i]
        if i not in self._cache:
            self._cache[i] = generate(self.suite, self.suite_seed, i)
        return self._cache[i]

    def episode(self, options: dict | None, rng: np.random.Generator) -> tuple[Scenario, int]:
        """An env's ``reset`` options -> (scenario, World noise seed): ``options['scenario']``
        as ``pick`` takes it, ``options['world_seed']`` or one drawn from ``rng``."""
        options = options or {}
        scenario = self.pick(options.get('scenario'), rng)
        world_seed = options.get('world_seed')
        if world_seed is None:
            world_seed = int(rng.integers(2 ** 31))
        return scenario, int(world_seed)
