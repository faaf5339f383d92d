"""Run ipycam (a third-party virtual ONVIF camera from PyPI) as a PTZ camera for the driver
tests, and write where its PTZ controller points to a JSON status file.

    python tests/drivers/tools/ipycam_camera.py --port 18080 --credentials-env VAR --status S.json

Only ipycam's ONVIF/HTTP service and its PTZ controller are used (no video source: no frame is
ever streamed). Run it inside a network namespace of its own (the tests do): besides its HTTP
port ipycam opens WS-Discovery on UDP 3702 and may announce itself by multicast, which must not
reach any real network. Prints "ipycam_camera: listening on 127.0.0.1:PORT"; SIGINT or SIGTERM
stops it (exit 0)."""
from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import threading
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--port', type=int, required=True, help='ONVIF HTTP port (all addresses of this namespace)')
    ap.add_argument('--credentials-env', default='', help='environment variable with user:password')
    ap.add_argument('--status', required=True, help='JSON status file (pan, tilt, zoom, velocities)')
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    from ipycam import CameraConfig, IPCamera
    user, _, password = os.environ.get(args.credentials_env, '').partition(':') if args.credentials_env else ('', '', '')
    cfg = CameraConfig(local_ip='127.0.0.1', onvif_port=args.port, web_port=args.port + 1,
                       username=user, password=password)
    cam = IPCamera(cfg)
    if cam.start() is False:
        print('ipycam_camera: ipycam did not start', flush=True)
        return 1
    print(f'ipycam_camera: listening on 127.0.0.1:{args.port} (ipycam {sys.modules["ipycam"].__version__})', flush=True)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    while not stop.wait(0.02):
        s, v = cam.ptz.state, cam.ptz.velocity
        tmp = args.status + '.tmp'
        with open(tmp, 'w') as f:
            json.dump({'time': time.monotonic(), 'pan': s.pan, 'tilt': s.tilt, 'zoom': s.zoom,
                       'vpan': v.pan_speed, 'vtilt': v.tilt_speed, 'vzoom': v.zoom_speed}, f)
        os.replace(tmp, args.status)
    cam.stop()
    return 0


if __name__ == '__main__':
    sys.exit(main())
