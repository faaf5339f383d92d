"""The trained LEA's weights file, for both trainers: one format, told apart by ``kind``.

A file is a ``torch.save``d dict:

    kind            'dqn'  (``qnet``: Q-network over the type x duration grid),
                    'pdqn' (``pqnet``: duration actor + Q-network over all types' durations) or
                    'menu' (``qnet.MenuPolicy``: Q-network over the entries of ``rule_menu``);
                    files written before kinds existed are 'dqn'
    inputs          which state vector it reads (``state.INPUTS``; files without it: 'v1')
    n_inputs        length of that vector (``state.input_dim``)
    types           dqn: the action types' set (``action.TYPE_SETS``; files without it: 'paper')
    hidden          width of the hidden layers
    reference_hfov  the action space's proportional-speed reference (rad)
    state_dict      the Q-network
    durations       dqn, menu: the duration grid (s); the running LEA must be configured with the same
    menu            menu: the entries' names, in the network's output order
    duration_range  pdqn: [d_min, d_max] (s); must equal the configured grid's first and last value
    actor_state_dict pdqn: the duration actor
    meta            seed, budget, algorithm, validation (free-form, for people)

``policies.load_policy`` reads either kind into the ``Policy`` lea_node and evaluation run, and
refuses a file that does not fit the running configuration with a message instead of driving the
head with a mismatched action table. (The loader lives in ``policies`` so that this module, which
``qnet`` and ``pqnet`` import, imports neither of them.)
"""
from __future__ import annotations

import os
from pathlib import Path

import torch

from .state import INPUTS, input_dim

WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'
DEFAULT_WEIGHTS = WEIGHTS_DIR / 'lea.pt'     # the shipped policy (either kind)
KINDS = ('dqn', 'pdqn', 'menu')


class WeightsError(ValueError):
    pass


def read_weights(path, kind: str | None = None) -> dict:
    """The checked contents of a weights file (``kind``: the one it must be, None: either)."""
    path = str(path)
    if not path:
        raise WeightsError('no LEA weights path given')
    if not os.path.isfile(path):
        raise WeightsError(f'LEA weights file {path!r} does not exist')
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as exc:
        raise WeightsError(f'cannot read LEA weights {path!r}: {str(exc).strip()[:200]}') from None
    if not isinstance(blob, dict) or 'state_dict' not in blob:
        raise WeightsError(f'{path!r} is not an LEA weights file (no state_dict)')
    blob.setdefault('kind', 'dqn')   # files from before the P-DQN variant
    if blob['kind'] not in KINDS:
        raise WeightsError(f'{path!r} has kind {blob["kind"]!r}, expected one of {KINDS}')
    if kind is not None and blob['kind'] != kind:
        raise WeightsError(f'{path!r} holds {blob["kind"]} weights, not {kind}')
    blob.setdefault('inputs', 'v1')  # files from before the context inputs
    blob.setdefault('types', 'paper')
    if blob['inputs'] not in INPUTS:
        raise WeightsError(f'{path!r} reads inputs {blob["inputs"]!r}, this LEA builds {INPUTS}')
    if blob.get('n_inputs') != input_dim(blob['inputs']):
        raise WeightsError(f'{path!r} was trained on {blob.get("n_inputs")} state inputs, this '
                           f'LEA builds {input_dim(blob["inputs"])} for inputs {blob["inputs"]!r}')
    return blob


def save(path, blob: dict) -> None:
    if blob.get('kind') not in KINDS:
        raise WeightsError(f'weights kind must be one of {KINDS}, got {blob.get("kind")!r}')
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    inputs = blob.get('inputs', 'v1')
    torch.save({**blob, 'inputs': inputs, 'n_inputs': input_dim(inputs)}, str(path))
