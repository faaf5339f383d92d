"""Print every PtzState of a topic as one JSON line, and optionally send one PtzCommand first.

    ptz_probe.py /cam0/ptz/state [--send /cam0/ptz/cmd MODE PAN TILT ZOOM]

For tests whose driver runs in a network namespace the pytest process cannot listen in
(test_ipycam.py). Prints "probe: listening" once subscribed; with --send, "probe: sent" after the
command went out to a matched subscriber. Runs until SIGINT or SIGTERM."""
import json
import signal
import sys

import rclpy
from ptz_interfaces.msg import PtzCommand, PtzState
from rclpy.qos import qos_profile_sensor_data


def main():
    topic = sys.argv[1]
    send = sys.argv[sys.argv.index('--send') + 1:] if '--send' in sys.argv else None
    rclpy.init()
    node = rclpy.create_node('ptz_probe')
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))

    def on_state(m):
        print(json.dumps({'status': m.status, 'message': m.status_message, 'pan': m.pan,
                          'tilt': m.tilt, 'zoom': m.zoom, 'moving': m.moving}), flush=True)
    node.create_subscription(PtzState, topic, on_state, qos_profile_sensor_data)
    print('probe: listening', flush=True)
    if send:
        pub = node.create_publisher(PtzCommand, send[0], 10)
        while pub.get_subscription_count() < 1 and not stop:
            rclpy.spin_once(node, timeout_sec=0.05)
        mode = getattr(PtzCommand, f'MODE_{send[1].upper()}')
        pan, tilt, zoom = (float(v) for v in send[2:5])
        msg = PtzCommand(mode=mode, pan=pan, tilt=tilt, zoom=zoom)
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)
        print('probe: sent', flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
