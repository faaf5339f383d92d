"""The DQN's replay memory of planner graphs, and a batch collation that keeps up with it.

``Batch.from_data_list`` walks every attribute of every graph in Python; for table 1's 256
transitions (512 graphs per gradient step) that is ~50 ms, as long as the forward pass. Every
``PlannerGraph`` has the same tensor attributes, so ``collate`` concatenates each once and adds
the per-graph offsets as ``PlannerGraph.__inc__`` defines them, vectorised. The result is a
``PlannerGraph`` carrying what the model reads in a batch (``num_graphs``, ``batch``, ``ptr``),
equal to PyG's batch on those fields (a test checks).
"""
from __future__ import annotations

from collections import deque

import numpy as np
import torch

from ptz_gpa_node.graph import PlannerGraph

# Attribute -> what each graph's values are offset by (None: concatenated as they are).
_OFFSET = {
    'edge_index': 'nodes', 'cam_node': 'nodes', 'tgt_node': 'nodes',
    'cam_graph': 'graph', 'tgt_graph': 'graph',
    'pair_cam': 'cams', 'pair_tgt': 'tgts',
    'cam_x': None, 'tgt_x': None, 'node_type': None, 'edge_attr': None, 'edge_type': None,
    'feasible': None, 'cam_ntgt': None, 'num_cams': None, 'num_tgts': None, 'target_ids': None,
    'pair_x': None,
}


def collate(graphs: list[PlannerGraph]) -> PlannerGraph:
    """One batched PlannerGraph of ``graphs`` (as ``Batch.from_data_list`` on the model's fields)."""
    if not graphs:
        raise ValueError('collate: no graphs')
    nodes = torch.tensor([g.num_nodes for g in graphs])
    cams = torch.cat([g.num_cams for g in graphs])
    tgts = torch.cat([g.num_tgts for g in graphs])
    start = {'nodes': torch.cumsum(nodes, 0) - nodes, 'cams': torch.cumsum(cams, 0) - cams,
             'tgts': torch.cumsum(tgts, 0) - tgts, 'graph': torch.arange(len(graphs))}
    out = {}
    for key, kind in _OFFSET.items():
        parts = [g[key] for g in graphs]
        dim = -1 if key == 'edge_index' else 0
        cat = torch.cat(parts, dim)
        if kind is not None:
            sizes = torch.tensor([p.shape[dim] for p in parts])
            cat = cat + torch.repeat_interleave(start[kind], sizes)
        out[key] = cat
    b = PlannerGraph(num_nodes=int(nodes.sum()), **out)
    b.num_graphs = len(graphs)
    b.batch = torch.repeat_interleave(torch.arange(len(graphs)), nodes)
    b.ptr = torch.cat([torch.zeros(1, dtype=torch.long), torch.cumsum(nodes, 0)])
    b.camera_ids = [g.camera_ids for g in graphs]
    return b


class ReplayMemory:
    """Transitions (graph, choice [C], reward, next graph, terminal), oldest dropped first."""

    def __init__(self, capacity: int):
        self.items: deque = deque(maxlen=int(capacity))

    def __len__(self) -> int:
        return len(self.items)

    def add(self, graph, choice, reward: float, next_graph, terminal: bool) -> None:
        self.items.append((graph, choice, float(reward), next_graph, float(terminal)))

    def sample(self, n: int, rng: np.random.Generator):
        """(batch, choices [C_total], rewards [n], next batch, terminals [n]) of n distinct
        transitions."""
        picked = [self.items[i] for i in rng.choice(len(self.items), n, replace=False)]
        return (collate([p[0] for p in picked]), torch.cat([p[1] for p in picked]),
                torch.tensor([p[2] for p in picked]), collate([p[3] for p in picked]),
                torch.tensor([p[4] for p in picked]))
