"""onvif_speed: measure an ONVIF camera's pan and tilt speed at generic velocity 1, the driver's
``pan_speed_at_1`` / ``tilt_speed_at_1``.

ONVIF's generic velocity space runs from -1 to 1 with no unit: what 1 means is the camera's own
(our emulator and the paper's camera: 10 deg/s; ipycam 1.3.0 and many real heads: something
else). The driver turns a REP 103 rate into a generic velocity with these two parameters, so a
wrong value makes every velocity move too fast or too slow, and the LEA's durations wrong.

    onvif_speed --host 192.168.1.64 --port 80 --credentials-env PTZ_ONVIF_CREDENTIALS
                [--velocity 0.2] [--seconds 2] [--pan-at-x-minus1 RAD --pan-at-x-plus1 RAD ...]

For each axis it reads GetStatus, moves at ``--velocity`` for ``--seconds`` (a ContinuousMove
with that Timeout, then an explicit Stop, for cameras that ignore the Timeout), waits until the
reading settles, reads again, and moves back the same way. The generic distance is converted to
radians with the calibration's ends (the driver's ``pan_at_x_*`` / ``tilt_at_y_*`` parameters,
defaults the driver's), and divided by velocity x seconds. It prints JSON with the measurement
and the two parameter lines to put in the driver's file. The camera moves: point it somewhere
it may turn ``velocity x seconds x its speed`` either way, away from its end stops.
Exit status 0 measured, 1 the camera failed, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from .credentials import CredentialsError, load_credentials
from .onvif_calibration import OnvifCalibration
from .onvif_client import OnvifClient, OnvifFault, OnvifLinkError


def settled(client, timeout: float = 5.0, still: float = 0.3):
    """A GetStatus reading once x and y have not changed for ``still`` s."""
    last, since = None, time.monotonic()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        st = client.get_status()
        now = (st.x, st.y)
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= still:
            return st
        time.sleep(0.05)
    return client.get_status()


def move(client, vx: float, vy: float, seconds: float) -> None:
    client.continuous_move(vx, vy, 0.0, seconds)
    time.sleep(seconds)
    client.stop()


def measure(client, cal: OnvifCalibration, velocity: float, seconds: float) -> dict:
    out = {}
    for axis, vec, conv in (('pan', (velocity, 0.0), cal.pan_from_x), ('tilt', (0.0, velocity), cal.tilt_from_y)):
        a = settled(client)
        move(client, *vec, seconds)
        b = settled(client)
        move(client, -vec[0], -vec[1], seconds)     # back towards where it was
        start, end = (a.x, b.x) if axis == 'pan' else (a.y, b.y)
        if start is None or end is None:
            raise OnvifFault('GetStatus', 'other', f'the camera reports no {axis} position')
        rad = abs(conv(end) - conv(start))
        out[axis] = {'generic_start': start, 'generic_end': end, 'radians': rad,
                     'speed_at_1': rad / (velocity * seconds)}
    settled(client)
    return out


def main(argv=None) -> int:
    cal0 = OnvifCalibration()
    p = argparse.ArgumentParser(prog='onvif_speed', description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split('\n\n', 1)[1])
    p.add_argument('--host', required=True)
    p.add_argument('--port', type=int, default=80)
    p.add_argument('--credentials-file', default='')
    p.add_argument('--credentials-env', default='PTZ_ONVIF_CREDENTIALS')
    p.add_argument('--velocity', type=float, default=0.2, help='generic velocity of the test moves (0, 1]')
    p.add_argument('--seconds', type=float, default=2.0, help='duration of each test move, s')
    p.add_argument('--timeout', type=float, default=2.0, help='s, HTTP timeout of each SOAP call')
    for name in ('pan_at_x_minus1', 'pan_at_x_plus1', 'tilt_at_y_minus1', 'tilt_at_y_plus1'):
        p.add_argument('--' + name.replace('_', '-'), type=float, default=getattr(cal0, name),
                       help=f'rad, the driver\'s {name} (default %(default).6f)')
    args = p.parse_args(argv)
    if not (0 < args.velocity <= 1 and args.seconds > 0):
        p.error('--velocity must be in (0, 1] and --seconds > 0')
    try:
        cred, _ = load_credentials(args.credentials_file, args.credentials_env)
        cal = OnvifCalibration(pan_at_x_minus1=args.pan_at_x_minus1, pan_at_x_plus1=args.pan_at_x_plus1,
                               tilt_at_y_minus1=args.tilt_at_y_minus1, tilt_at_y_plus1=args.tilt_at_y_plus1)
    except (CredentialsError, ValueError) as err:
        print(f'onvif_speed: error: {err}', file=sys.stderr)
        return 2
    client = OnvifClient(args.host, args.port, cred, timeout=args.timeout)
    try:
        client.connect()
        result = measure(client, cal, args.velocity, args.seconds)
    except (OnvifLinkError, OnvifFault) as err:
        print(f'onvif_speed: error: {err}', file=sys.stderr)
        return 1
    result['parameters'] = {'pan_speed_at_1': round(result['pan']['speed_at_1'], 6),
                            'tilt_speed_at_1': round(result['tilt']['speed_at_1'], 6)}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
