"""PelcoBus against the emulator on a real pseudo-terminal (emulator in a thread): pacing, order,
several addresses, echo, noise, coalescing, unplug/replug."""
import time

import pytest

from ptz_pelco_driver import pelco_d as pd
from ptz_pelco_driver.pelco_emulator import EmulatorConfig, HeadConfig, PelcoEmulator
from ptz_pelco_driver.pty_device import PtyDevice
from ptz_pelco_driver.serial_bus import BusConfig, PelcoBus


@pytest.fixture
def rig(tmp_path):
    made = []

    def make(baud=9600, addresses=(1,), link=True, bus_kw=None, **emu_kw):
        heads = tuple(HeadConfig(address=a, pan_deg=10.0 * a, tilt_deg=-a) for a in addresses)
        emu = PelcoEmulator(EmulatorConfig(heads=heads, baudrate=baud, **emu_kw))
        dev = PtyDevice(emu, baudrate=baud, link=str(tmp_path / 'ttyPELCO') if link else None,
                        status_rate=0).start()
        events = []
        bus = PelcoBus(BusConfig(dev.link or dev.path, baudrate=baud, reconnect_min=0.05,
                                 reconnect_max=0.2, **(bus_kw or {})),
                       on_link=lambda up, msg: events.append((up, msg))).start()
        made.append((bus, dev))
        assert wait_for(lambda: bus.connected, 3.0), events
        return bus, dev, emu, events
    yield make
    for bus, dev in made:
        bus.close()
        dev.close()


def wait_for(pred, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


def ask(bus, address, kind):
    t = bus.query(address, kind)
    assert t.wait(2.0)
    return t


def test_queries_for_several_addresses_are_answered_in_order_despite_echo(rig):
    bus, dev, emu, _ = rig(addresses=(1, 2, 3), echo=True)
    got = []
    tickets = [bus.query(a, k, callback=lambda t: got.append((t.query, t.value)))
               for a in (3, 1, 2) for k in ('pan', 'tilt')]
    assert all(t.wait(2.0) for t in tickets)
    assert [t.outcome for t in tickets] == ['answered'] * 6
    assert got == [((3, 'pan'), 3000), ((3, 'tilt'), 35700), ((1, 'pan'), 1000),
                   ((1, 'tilt'), 35900), ((2, 'pan'), 2000), ((2, 'tilt'), 35800)]
    st = bus.snapshot()
    assert st['echoes'] == st['frames_sent'] == 6 and st['stray_replies'] == 0


def test_commands_reach_the_addressed_head_only(rig):
    bus, dev, emu, _ = rig(addresses=(1, 2))
    bus.send(pd.move(2, 63, 0)).wait(1.0)
    assert wait_for(lambda: emu.heads[2].pan.moving, 1.0)
    assert not emu.heads[1].moving
    bus.send(pd.stop(2)).wait(1.0)
    assert wait_for(lambda: not emu.heads[2].moving, 1.0)


def test_frames_are_paced_at_the_wire_rate(rig):
    bus, dev, emu, _ = rig(baud=9600)
    tickets = [bus.send(pd.move(1, 1 + i % 63, 0)) for i in range(60)]
    assert tickets[-1].wait(5.0)
    starts = [t.started_at for t in tickets]
    frame_time = 70 / 9600
    gaps = [b - a for a, b in zip(starts, starts[1:])]
    assert min(gaps) >= frame_time - 1e-9          # never faster than the wire
    assert wait_for(lambda: emu.frames == 60, 2.0)


def test_a_query_reply_holds_the_line_until_it_is_in(rig):
    bus, dev, emu, _ = rig(baud=2400)
    emu.frame_log = []
    q = bus.query(1, 'pan')
    # Sent once the query is on the wire, so that it cannot jump the queue as a stop may.
    assert wait_for(lambda: q.started_at is not None, 1.0)
    later = bus.send(pd.stop(1))
    assert q.wait(2.0) and later.wait(2.0)
    assert q.outcome == 'answered' and later.outcome == 'written'
    assert wait_for(lambda: len(emu.frame_log) == 2, 1.0)
    (asked, query), (stopped, stop) = emu.frame_log
    assert query == q.frame and stop == later.frame
    # The emulator's reply leaves the wire turnaround + 7 x 10 bits after the query came in;
    # the stop may only go out once the bus has read it. (Not "the query start + two wire
    # times": a pty hands the host's bytes over at once, so the query's own wire time is not
    # spent where the emulator sees it; that bound failed once on a loaded machine.)
    assert stopped >= asked + emu.cfg.turnaround_s + 70 / 2400 - 1e-6
    assert later.started_at >= q.started_at + 70 / 2400 - 1e-9    # and never faster than the wire


def test_latest_motion_wins_and_stop_cancels_queued_positioning(rig):
    bus, dev, emu, _ = rig(baud=2400)
    # keep the worker busy so the following frames queue up behind it
    busy = [bus.send(pd.query_pan(9)) for _ in range(1)] + [bus.send(pd.stop(9)) for _ in range(5)]
    a = bus.send(pd.move(1, 10, 0), key=('motion', 1))
    pos = bus.send(pd.set_pan_position(1, 100), key=('pan_pos', 1))
    b = bus.send(pd.move(1, 20, 0), key=('motion', 1))
    s = bus.send(pd.stop(1), key=('motion', 1), cancels=(('pan_pos', 1),))
    for t in busy + [b, s]:
        assert t.wait(3.0)
    assert a.outcome == 'superseded' and b.outcome == 'superseded'
    assert pos.outcome == 'cancelled' and s.outcome == 'written'
    assert wait_for(lambda: emu.heads[1].commands == 1, 1.0)   # only the stop reached head 1


def test_noise_and_corrupt_replies_never_give_wrong_values(rig):
    bus, dev, emu, _ = rig(noise_rate=0.5, corrupt_rate=0.2, seed=3, bus_kw=dict(reply_timeout=0.05))
    outcomes = [ask(bus, 1, 'pan') for _ in range(60)]
    answered = [t for t in outcomes if t.outcome == 'answered']
    assert all(t.value == 1000 for t in answered)
    assert 25 <= len(answered) < 60
    st = bus.snapshot()
    assert st['timeouts'] == 60 - len(answered)
    assert st['skipped_bytes'] > 0


def test_general_acks_are_tolerated(rig):
    bus, dev, emu, _ = rig(general_ack=True)
    for i in range(5):
        bus.send(pd.move(1, 5, 5)).wait(1.0)
    assert ask(bus, 1, 'tilt').outcome == 'answered'
    # the last ack is released when the line goes idle
    assert wait_for(lambda: bus.snapshot().get('acks', 0) == 5, 1.0), bus.snapshot()


def test_unplug_fails_fast_and_replug_reconnects(rig):
    bus, dev, emu, events = rig()
    assert ask(bus, 1, 'pan').outcome == 'answered'
    dev.unplug()
    assert wait_for(lambda: not bus.connected, 2.0), events
    t = bus.send(pd.stop(1))
    assert t.wait(0.5) and t.outcome == 'failed'           # nothing is kept for later
    dev.replug()
    assert wait_for(lambda: bus.connected, 3.0), events
    assert ask(bus, 1, 'pan').value == 1000
    assert bus.snapshot()['reconnects'] == 1
    assert [up for up, _ in events][-2:] == [False, True]
    assert any('link lost' in m or 'cannot open' in m for up, m in events if not up)


def test_missing_port_reports_and_keeps_retrying(tmp_path):
    events = []
    bus = PelcoBus(BusConfig(str(tmp_path / 'nothing'), reconnect_min=0.05, reconnect_max=0.1),
                   on_link=lambda up, msg: events.append((up, msg))).start()
    try:
        assert wait_for(lambda: events, 2.0)
        assert events[0][0] is False and 'cannot open' in events[0][1]
        time.sleep(0.3)
        assert len(events) == 1          # the same failure is reported once, not per retry
    finally:
        bus.close()


def test_loop_url_hears_only_its_own_echo():
    bus = PelcoBus(BusConfig('loop://', baudrate=9600, reply_timeout=0.05)).start()
    try:
        assert wait_for(lambda: bus.connected, 2.0)
        bus.send(pd.stop(1)).wait(1.0)
        assert ask(bus, 1, 'pan').outcome == 'timeout'
        assert wait_for(lambda: bus.snapshot().get('echoes', 0) == 2, 1.0)
    finally:
        bus.close()


def test_close_sends_final_frames_first(rig):
    bus, dev, emu, _ = rig()
    bus.send(pd.move(1, 30, 0)).wait(1.0)
    assert wait_for(lambda: emu.heads[1].moving, 1.0)
    bus.close(final_frames=[pd.stop(1)])
    assert wait_for(lambda: not emu.heads[1].moving, 1.0)


def test_bad_bus_config_is_named():
    with pytest.raises(ValueError, match="rs485 must be 'auto', 'on' or 'off'"):
        BusConfig('/dev/null', rs485='maybe')
    with pytest.raises(ValueError, match='port must name'):
        BusConfig('')
    with pytest.raises(ValueError, match='reply_timeout must be > 0'):
        BusConfig('x', reply_timeout=0)
