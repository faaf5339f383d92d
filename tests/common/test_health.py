"""ptz_common.health: the graph's one verdict is the worst status, a status not heard for
stale_after s is STALE, an expected one never heard is STALE, and nothing heard is STALE."""
import math

import pytest

from ptz_common.health import ERROR, OK, STALE, WARN, GraphHealth


def test_the_worst_status_wins_and_the_line_names_the_ones_not_ok():
    h = GraphHealth()
    h.update('gpa_node: planner', OK, '3/3 cameras live', 10.0)
    h.update('cam0.lea_node: cam0', WARN, 'blind', 10.0)
    h.update('sim_node', OK, '', 10.0)
    s = h.summary(10.5)
    assert s.level == WARN and s.level_name == 'WARN'
    assert s.line() == 'WARN: 3 statuses; cam0.lea_node: cam0 WARN (blind)'
    h.update('cam0.lea_node: cam0', OK, 'idle', 11.0)
    assert h.summary(11.0).line() == 'OK: 3 statuses, all OK'
    h.update('cam1/onvif: cam1', ERROR, 'link down', 11.0)
    assert h.summary(11.0).level == ERROR


def test_a_status_not_heard_for_stale_after_goes_stale():
    h = GraphHealth(stale_after=5.0)
    h.update('gpa_node: planner', OK, '', 0.0)
    h.update('sim_node', OK, '', 4.0)
    assert h.summary(5.0).level == OK
    s = h.summary(5.2)
    assert s.level == STALE
    assert 'gpa_node: planner STALE (not heard for 5.2 s)' in s.line()
    assert [e.level for e in s.entries] == [STALE, OK]


def test_expected_statuses_and_an_empty_graph_are_stale():
    assert GraphHealth().summary(0.0).level == STALE
    assert GraphHealth().summary(0.0).line() == 'STALE: 0 statuses (no /diagnostics heard)'
    h = GraphHealth(expect=('gpa_node: planner',))
    h.update('sim_node', OK, '', 1.0)
    s = h.summary(1.0)
    assert s.level == STALE and 'gpa_node: planner STALE (never heard)' in s.line()
    assert s.entries[0].heard == -math.inf


def test_unknown_levels_count_as_errors_and_bad_settings_are_refused():
    h = GraphHealth()
    h.update('x', 7, 'odd', 0.0)
    assert h.summary(0.0).level == ERROR
    with pytest.raises(ValueError, match='stale_after'):
        GraphHealth(stale_after=0.0)
    long = GraphHealth()
    for k in range(50):
        long.update(f'node{k}', WARN, 'a long message ' * 3, 0.0)
    assert len(long.summary(0.0).line(width=120)) == 120


def test_input_rates_count_over_the_window_and_name_silent_inputs():
    from ptz_common.input_rates import InputRates
    r = InputRates(expected=('ptz/state', 'detections'), window=2.0, stale_after=1.0)
    assert dict(r.values(0.0)) == {'rate_detections': '0.0', 'rate_ptz/state': '0.0', 'stale_inputs': 'none'}
    for k in range(40):                       # 10 Hz for 4 s
        r.heard('ptz/state', k * 0.1)
    v = dict(r.values(3.95))
    assert v['rate_ptz/state'] == '10.0'      # the last 2 s only
    assert v['stale_inputs'] == 'detections'  # expected, never heard, for more than 1 s
    r.heard('detections', 4.0)
    r.heard('/gpa/assignments', 4.0)          # not expected: listed once heard
    v = dict(r.values(4.5))
    assert v['stale_inputs'] == 'none' and v['rate_/gpa/assignments'] == '0.5'
    assert dict(r.values(7.0))['stale_inputs'] == '/gpa/assignments detections ptz/state'
    with pytest.raises(ValueError):
        InputRates(window=0.0)
