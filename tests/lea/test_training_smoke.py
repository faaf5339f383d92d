"""train_lea (DQN) and train_lea_pdqn (P-DQN) run end to end for a few hundred steps: weights,
JSON log and curve are written, and the weights load into the policy the node uses."""
import json
import subprocess

import pytest

from harness import executable
from ptz_lab import train_lea, train_lea_pdqn
from ptz_lea_node.action import ActionConfig, ActionSpace
from ptz_lea_node.policies import load_policy
from ptz_lea_node.pqnet import PDQNPolicy
from ptz_lea_node.qnet import QPolicy, WeightsError
from ptz_lea_node.state import NETWORK_INPUT_DIM
from ptz_lea_node.weights import read_weights


def run_trainer(exe: str, tmp_path):
    """A few hundred decisions of one trainer; its output folder and finished process."""
    out = tmp_path / 'run'
    cmd = [str(executable('ptz_lab', exe)), '--total-timesteps', '400',
           '--num-envs', '4', '--learning-starts', '100', '--batch-size', '32',
           '--eval-every', '200', '--eval-cases', '4', '--suite-seeds', '107',
           '--out-dir', str(out), '--seed', '3', '--progress', 'false',
           '--weights-out', str(tmp_path / 'copy.pt')]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-3000:]
    return out, res


@pytest.mark.slow
def test_train_lea_smoke(tmp_path):
    out, res = run_trainer('train_lea', tmp_path)
    summary = json.loads(res.stdout)
    assert summary['wall_s'] > 0
    log = json.loads((out / 'training_log.json').read_text())
    assert log['args']['seed'] == 3 and log['args']['total_timesteps'] == 400
    assert log['algorithm'] == 'dqn' and log['args']['suites'] == 'base,complex'
    assert len(log['validation']) == 2 and log['validation'][-1]['step'] == 400
    assert sum(log['curve']['episodes']) > 0 and log['curve']['bin_width'] == 5000
    assert (out / 'training_curve.png').stat().st_size > 5000
    for weights in (out / 'lea_dqn.pt', out / 'lea_dqn_last.pt', tmp_path / 'copy.pt'):
        policy = QPolicy.from_file(weights, ActionSpace(ActionConfig()))
        assert policy.q_values(__import__('numpy').zeros((1, NETWORK_INPUT_DIM), 'float32')).shape == (1, 28)
    with pytest.raises(WeightsError, match='durations'):
        QPolicy.from_file(out / 'lea_dqn.pt', ActionSpace(ActionConfig(durations=(0.5, 1.0))))


@pytest.mark.slow
def test_train_lea_pdqn_smoke(tmp_path):
    out, res = run_trainer('train_lea_pdqn', tmp_path)
    assert json.loads(res.stdout)['decisions_per_s'] > 0
    log = json.loads((out / 'training_log.json').read_text())
    assert log['algorithm'] == 'pdqn' and log['duration_range'] == [0.2, 2.0]
    assert len(log['validation']) == 2 and log['validation'][-1]['step'] == 400
    assert (out / 'training_curve.png').stat().st_size > 5000
    for weights in (out / 'lea_pdqn.pt', out / 'lea_pdqn_last.pt', tmp_path / 'copy.pt'):
        assert read_weights(weights)['kind'] == 'pdqn'
        assert isinstance(load_policy(weights, ActionSpace(ActionConfig())), PDQNPolicy)


@pytest.mark.slow
@pytest.mark.parametrize('exe,extra', [('train_lea_dqfd', []), ('train_lea_mpdqn', []),
                                       ('train_lea_dqfd', ['--menu', 'true'])],
                         ids=['dqfd', 'mpdqn', 'dqfd_menu'])
def test_batched_trainers_smoke(exe, extra, tmp_path):
    """Demonstrations, pre-training and RL on the batched env for a few hundred decisions; the
    weights read inputs v2 over the compound types (or pick rule-menu entries) and load into
    the node's policy."""
    import numpy as np
    from ptz_lea_node.state import Observation, StateBuilder, Context, input_dim
    out = tmp_path / 'run'
    cmd = [str(executable('ptz_lab', exe)), '--total-timesteps', '600', '--num-envs', '16',
           '--demo-decisions', '400', '--pretrain-steps', '20', '--batch-size', '32',
           '--train-every', '4', '--eval-every', '600', '--eval-cases', '2',
           '--suite-seeds', '107', '--out-dir', str(out), '--seed', '3', '--progress', 'false'] + extra
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    log = json.loads((out / 'training_log.json').read_text())
    assert log['phases']['demonstrations']['decisions'] >= 400 and log['inputs'] == 'v2'
    assert len(log['validation']) == 2 and log['validation'][-1]['step'] >= 600
    assert sum(log['curve']['episodes']) > 0 and log['command'].startswith(exe)
    name = 'lea_dqfd' if exe == 'train_lea_dqfd' else 'lea_mpdqn'
    for weights in (out / f'{name}.pt', out / f'{name}_last.pt'):
        blob = read_weights(weights)
        assert blob['inputs'] == 'v2' and blob['n_inputs'] == input_dim('v2')
        assert blob['kind'] == ('menu' if extra else 'dqn' if exe == 'train_lea_dqfd' else 'pdqn')
        policy = load_policy(weights, ActionSpace(ActionConfig()))
        s = StateBuilder().build(Observation(True, 0.1, 0.0, 0.01, 0.5, zoom_fraction=0.2),
                                 Context(hfov=0.5, pan_speed=0.3, tilt_speed=0.5, distance=80.0))
        a = policy.act(s)
        assert 0 <= int(a.type) < 27 and 0.2 <= a.duration <= 2.0
    assert np.isfinite(json.loads(res.stdout)['decisions_per_s'])


@pytest.mark.parametrize('module', [train_lea, train_lea_pdqn], ids=['train_lea', 'train_lea_pdqn'])
def test_train_lea_rejects_bad_arguments(module, capsys):
    # Seeds outside 100..999 belong to evaluation (0, ...) or validation (50). In-process: the
    # installed executables' exit status and --help are checked once each below.
    bad = [(['--suite-seeds', s], 'suite-seeds') for s in ('0', '50', '7')] + [
        (['--gamma', '1.5'], 'gamma'), (['--suites', 'base,scale'], 'suites')]
    for argv, word in bad:
        with pytest.raises(SystemExit) as exc:
            module.parse_args(argv)
        assert exc.value.code == 2 and word in capsys.readouterr().err


def test_train_lea_executables_exit_2_on_bad_arguments_and_document_their_fields():
    for name in ('train_lea', 'train_lea_pdqn'):
        exe = str(executable('ptz_lab', name))
        res = subprocess.run([exe, '--gamma', '1.5'], capture_output=True, text=True, timeout=60)
        assert res.returncode == 2 and 'gamma' in res.stderr
        res = subprocess.run([exe, '--help'], capture_output=True, text=True, timeout=60)
        assert res.returncode == 0 and 'decision budget' in ' '.join(res.stdout.split())   # field docs


def test_weights_errors(tmp_path):
    with pytest.raises(WeightsError, match='does not exist'):
        QPolicy.from_file(tmp_path / 'none.pt')
    junk = tmp_path / 'junk.pt'
    junk.write_bytes(b'nope')
    with pytest.raises(WeightsError, match='cannot read'):
        QPolicy.from_file(junk)
