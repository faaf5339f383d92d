"""A blind LEA says so: InputWatch's rules on a given clock, and lea_node in-process warning once on
its log and on every /diagnostics message while its detector's input is silent, naming the topic."""
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from ptz_interfaces.msg import DetectionArray
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter

from ptz_lea_node.config import LeaNodeConfig
from ptz_lea_node.input_watch import InputWatch
from ptz_lea_node.lea_node import LeaNode


def test_warns_once_per_silence_and_describes_it_while_it_lasts():
    w = InputWatch('/cam0/sim/detections', 3.0, now=10.0, hint='start a simulator')
    assert w.check(12.9) is None and w.silent_for(12.9) is None
    first = w.check(13.0)
    assert first == 'blind: nothing on /cam0/sim/detections for 3.0 s since start (start a simulator)'
    assert w.check(14.0) is None and w.check(60.0) is None        # logged once
    assert w.silent_for(60.0) == pytest.approx(50.0)
    assert 'for 50.0 s since start' in w.describe(60.0)             # diagnostics keep saying it
    assert w.heard(61.0) == '/cam0/sim/detections: messages again after 51.0 s of silence'
    assert w.silent_for(62.0) is None and w.heard(62.0) is None   # no silence was warned about
    assert w.check(65.5) is not None                               # a new silence: warned again
    assert 'since start' not in w.describe(65.5) and w.messages == 2
    with pytest.raises(ValueError, match='input_timeout must be > 0'):
        InputWatch('x', 0.0, now=0.0)


def test_the_detectors_input_and_what_to_check():
    assert LeaNodeConfig().detector_input()[0] == 'sim/detections'
    assert 'detector_backend onnx or hog' in LeaNodeConfig().detector_input()[1]
    topic, hint = LeaNodeConfig(detector_backend='hog').detector_input()
    assert topic == 'image_raw' and 'image_qos sensor_data' in hint
    _, hint = LeaNodeConfig(detector_backend='hog', image_qos='sensor_data').detector_input()
    assert 'image_qos' not in hint
    with pytest.raises(ValueError, match='input_timeout must be > 0'):
        LeaNodeConfig.from_values({'input_timeout': 0.0})


def test_lea_node_with_a_silent_detector_input_warns_once_and_keeps_warning(ros):
    node = LeaNode(namespace='/cam0', context=ros.context,
                   parameter_overrides=[Parameter('policy', value='noop'),
                                        Parameter('standalone', value=False),
                                        Parameter('input_timeout', value=0.5)])
    try:
        diags = ros.collect(DiagnosticArray, '/diagnostics')
        logs = ros.collect(Log, '/rosout')
        ros.executor.add_node(node)
        mine = lambda: [d.status[0] for d in diags if d.status[0].hardware_id == 'cam0']
        blind = lambda: [s for s in mine() if '/cam0/sim/detections' in s.message]
        assert ros.spin_until(lambda: len(blind()) >= 2, 5.0), [s.message for s in mine()]
        assert all(s.level == DiagnosticStatus.WARN and 'blind: nothing on' in s.message
                   and 'detector_backend onnx or hog' in s.message for s in blind())
        warned = [m for m in logs if m.name == 'cam0.lea_node' and 'blind' in m.msg]
        assert len(warned) == 1 and warned[0].level == Log.WARN, [m.msg for m in logs]
        assert '/cam0/sim/detections' in warned[0].msg

        # Messages end it: one line on the log, and the diagnostics stop saying "blind".
        pub = ros.node.create_publisher(DetectionArray, '/cam0/sim/detections', 10)
        ros.wait_for_subscribers(pub)
        n = len(mine())
        for _ in range(30):
            pub.publish(DetectionArray(camera_id='cam0', image_width=64, image_height=36))
            ros.spin_for(0.1)
            if len(mine()) > n + 1:
                break
        assert len(mine()) > n + 1 and 'blind' not in mine()[-1].message, mine()[-1].message
        back = [m.msg for m in logs if m.name == 'cam0.lea_node' and 'messages again' in m.msg]
        assert len(back) == 1 and back[0].startswith('/cam0/sim/detections: messages again')
    finally:
        ros.executor.remove_node(node)
        node.destroy_node()
