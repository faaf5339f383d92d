"""foxglove_server: starts on 127.0.0.1 with an ephemeral port, advertises /viz/markers
(foxglove.SceneUpdate) and /viz/mosaic (foxglove.CompressedImage), and a subscribed client
receives the mosaic (a JPEG of the mosaic's size) and the map entities. The client is aiohttp's
WebSocket client (installed with torch-geometric); traffic stays on the loopback."""
from __future__ import annotations

import asyncio
import json
import os
import re
import select
import struct
import subprocess
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

aiohttp = pytest.importorskip('aiohttp')   # a dependency of torch-geometric, always installed here

BAG = Path(__file__).resolve().parents[1] / 'graph' / 'data' / 'replay' / 'bag'
PROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')


def listening_on(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp writes them) with a listening socket on ``port``."""
    out = []
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(':')
            if int(p, 16) == port and state == '0A':
                out.append(addr)
    return out


async def session(port: int, on_advertise=None, want: int = 2, timeout: float = 20.0) -> dict:
    """Connects, subscribes to every advertised channel, returns {'channels': {topic: channel},
    'messages': {topic: [payload, ...]}} once ``want`` messages of each came (or at timeout)."""
    got = {'channels': {}, 'messages': {}}
    by_sub = {}
    async with aiohttp.ClientSession() as s:
        async with s.ws_connect(f'ws://127.0.0.1:{port}', protocols=PROTOCOLS,
                                timeout=aiohttp.ClientWSTimeout(ws_close=10.0)) as ws:
            assert ws.protocol in PROTOCOLS
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                try:
                    msg = await asyncio.wait_for(ws.receive(), max(0.1, deadline - time.monotonic()))
                except asyncio.TimeoutError:
                    break
                if msg.type == aiohttp.WSMsgType.TEXT:
                    op = json.loads(msg.data)
                    if op.get('op') == 'advertise':
                        subs = []
                        for ch in op['channels']:
                            got['channels'][ch['topic']] = ch
                            by_sub[len(by_sub)] = ch['topic']
                            subs.append({'id': len(by_sub) - 1, 'channelId': ch['id']})
                        await ws.send_str(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
                        if on_advertise is not None:
                            on_advertise()
                elif msg.type == aiohttp.WSMsgType.BINARY and msg.data[0] == 1:
                    sub, = struct.unpack_from('<I', msg.data, 1)
                    got['messages'].setdefault(by_sub[sub], []).append(bytes(msg.data[13:]))
                    if len(got['messages']) == len(by_sub) and all(len(v) >= want for v in got['messages'].values()):
                        break
                elif msg.type in (aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                    break
    return got


def jpeg_of(payload: bytes) -> np.ndarray:
    start, end = payload.find(b'\xff\xd8\xff'), payload.rfind(b'\xff\xd9')
    assert start >= 0 and end > start, 'no JPEG in the CompressedImage'
    img = cv2.imdecode(np.frombuffer(payload[start:end + 2], np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    return img


def check_channels(got: dict) -> None:
    ch = got['channels']
    assert ch['/viz/markers']['schemaName'] == 'foxglove.SceneUpdate'
    assert ch['/viz/mosaic']['schemaName'] == 'foxglove.CompressedImage'


def test_server_on_loopback_with_ephemeral_port(bag_episode):
    from ptz_viz.foxglove_server import FoxgloveServer
    from ptz_viz.map_layers import layers
    from ptz_viz.mosaic import scene_mosaic
    from ptz_viz.scene import Scene
    server = FoxgloveServer(port=0)
    try:
        assert server.port > 0 and server.host == '127.0.0.1'
        assert listening_on(server.port) == ['0100007F'], 'bound to something else than 127.0.0.1'
        frame = bag_episode.frames[-1]
        mos = scene_mosaic(frame, Scene(bag_episode.scenario))

        def send():
            for _ in range(2):
                server.publish(layers(frame), mos)
        got = asyncio.run(session(server.port, on_advertise=lambda: asyncio.get_event_loop().call_later(0.3, send)))
    finally:
        server.close()
    check_channels(got)
    img = jpeg_of(got['messages']['/viz/mosaic'][0])
    assert img.shape == mos.shape
    assert np.abs(img.astype(int) - mos[:, :, ::-1]).mean() < 6, 'the JPEG is not the mosaic'
    scene = got['messages']['/viz/markers'][0]
    for cam in ('cam0', 'cam1', 'cam2'):
        assert f'fov/{cam}'.encode() in scene and f'assignment/{cam}'.encode() in scene
    assert b'truth/0' in scene and b'truth/1' in scene


@pytest.mark.slow
def test_cli_serves_a_bag():
    exe = Path(os.environ.get('PTZ_ROOT', Path(__file__).resolve().parents[2])) / 'install/ptz_viz/lib/ptz_viz/foxglove_server'
    proc = subprocess.Popen([str(exe), '--bag', str(BAG), '--port', '0', '--rate', '10', '--loop'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60.0)
        line = proc.stdout.readline() if ready else ''
        m = re.search(r'ws://127\.0\.0\.1:(\d+)', line)
        assert m, f'no server line: {line!r}'
        got = asyncio.run(session(int(m[1]), want=1))
    finally:
        proc.terminate()
        proc.wait(10)
    check_channels(got)
    assert jpeg_of(got['messages']['/viz/mosaic'][0]).shape[1] > 1000


def test_cli_errors():
    from ptz_viz.foxglove_server import main
    assert main(['--bag', '/nonexistent/bag', '--port', '0']) == 2
