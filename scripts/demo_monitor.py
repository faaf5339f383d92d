"""Watch a running simulated graph: print live ACR / VERA and each LEA's task, and at the end
write a JSON summary and the last image of every camera to the output folder.

    python scripts/demo_monitor.py --duration 60 --out out/demo
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from ptz_interfaces.msg import LeaStatus, SimMetrics, SimTruth

STATES = {getattr(LeaStatus, n): n[len('STATE_'):].lower() for n in dir(LeaStatus) if n.startswith('STATE_')}


def image_to_bgr(msg: Image) -> np.ndarray:
    if msg.encoding not in ('rgb8', 'bgr8'):
        raise ValueError(f'unsupported image encoding {msg.encoding!r}')
    img = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)[:, :msg.width * 3]
    img = img.reshape(msg.height, msg.width, 3)
    return img[:, :, ::-1].copy() if msg.encoding == 'rgb8' else img.copy()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=60.0, help='seconds to watch')
    ap.add_argument('--out', type=Path, default=Path('out/demo'), help='folder for summary and pictures')
    ap.add_argument('--wait', type=float, default=30.0, help='seconds to wait for the simulator')
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    rclpy.init()
    node = rclpy.create_node('demo_monitor')
    state: dict = {'metrics': None, 'truth': None, 'status': {}, 'images': {}, 'done': {}}
    node.create_subscription(SimMetrics, '/sim/metrics', lambda m: state.__setitem__('metrics', m), 10)

    def on_truth(msg: SimTruth):
        first = state['truth'] is None
        state['truth'] = msg
        if first:
            for cam in msg.camera_ids:
                node.create_subscription(LeaStatus, f'/{cam}/lea/status',
                                         lambda m: on_status(m), 10)
                node.create_subscription(Image, f'/{cam}/image_raw',
                                         lambda m, c=cam: state['images'].__setitem__(c, m),
                                         qos_profile_sensor_data)

    def on_status(msg: LeaStatus):
        prev = state['status'].get(msg.camera_id)
        state['status'][msg.camera_id] = msg
        # Heartbeats repeat a state: count entries into DONE, not messages.
        if msg.state == LeaStatus.STATE_DONE and (prev is None or prev.state != LeaStatus.STATE_DONE):
            state['done'][msg.camera_id] = state['done'].get(msg.camera_id, 0) + 1

    node.create_subscription(SimTruth, '/sim/truth', on_truth, 10)
    try:
        deadline = time.monotonic() + args.wait
        while state['truth'] is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if state['truth'] is None:
            print(f'demo_monitor: no /sim/truth within {args.wait} s; is sim_node running?', file=sys.stderr)
            return 1
        print(f"demo_monitor: scenario {state['truth'].scenario}, cameras {list(state['truth'].camera_ids)}")
        end = time.monotonic() + args.duration
        next_print = time.monotonic()
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() >= next_print and state['metrics'] is not None:
                next_print += 5.0
                m = state['metrics']
                lea = ', '.join(f"{c}:{STATES.get(s.state, s.state)}({s.confidence:.2f})"
                                for c, s in sorted(state['status'].items()))
                print(f't={state["truth"].sim_time:6.1f}s  coverage {m.coverage:4.0%}  ACR {m.acr:5.1%}  '
                      f'VERA {m.vera:5.1%} ({m.num_enhanced}/{m.num_targets})  LEA {lea}', flush=True)
        m = state['metrics']
        summary = {
            'scenario': state['truth'].scenario,
            'steps': int(m.step) if m else 0,
            'acr': m.acr if m else None,
            'vera': m.vera if m else None,
            'num_targets': m.num_targets if m else None,
            'num_enhanced': m.num_enhanced if m else None,
            'targets': [{'id': t.id, 'class': t.class_name, 'best_confidence': round(float(t.best_confidence), 3),
                         'enhanced': bool(t.enhanced)} for t in state['truth'].targets],
            'lea_tasks_done': dict(sorted(state['done'].items())),
        }
        for cam, img in state['images'].items():
            cv2.imwrite(str(args.out / f'{cam}.png'), image_to_bgr(img))
        (args.out / 'summary.json').write_text(json.dumps(summary, indent=2))
        print(json.dumps(summary))
        return 0
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
