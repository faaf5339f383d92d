"""A stand-alone commanding process for the deadman tests: publishes PtzCommand velocity
commands on a topic until it is killed.

    commander.py TOPIC PAN_RATE DURATION [REPEAT_HZ]

REPEAT_HZ 0 sends a single command (after the driver's subscription matched); otherwise the
command is re-sent at that rate. Prints 'SENT' after the first publish."""
import sys
import time

import rclpy
from ptz_interfaces.msg import PtzCommand


def main():
    topic, pan_rate, duration = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    repeat_hz = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
    rclpy.init()
    node = rclpy.create_node('commander')
    pub = node.create_publisher(PtzCommand, topic, 10)
    while pub.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    msg = PtzCommand()
    msg.mode = PtzCommand.MODE_VELOCITY
    msg.pan_rate = pan_rate
    msg.duration = duration
    msg.header.stamp = node.get_clock().now().to_msg()
    pub.publish(msg)
    print('SENT', flush=True)
    while True:
        if repeat_hz > 0:
            time.sleep(1.0 / repeat_hz)
            msg.header.stamp = node.get_clock().now().to_msg()
            pub.publish(msg)
        else:
            time.sleep(1.0)


if __name__ == '__main__':
    main()
