"""A fake ONVIF PTZ camera: a small SOAP 1.2 service on 127.0.0.1 that answers what onvif-zeep
sends (device GetCapabilities/GetServices/GetSystemDateAndTime, media GetProfiles, PTZ
GetConfigurationOptions/GetNode/ContinuousMove/AbsoluteMove/RelativeMove/Stop/GetStatus and the
preset calls), moves a simulated head in ONVIF's generic spaces, checks WS-Security
UsernameToken digests, and on request answers chosen operations with the faults real cameras
send (ter:ActionNotSupported, ter:SpaceNotSupported, ter:TimeoutNotSupported).

Used by the tests, and runnable by hand (``onvif_emulator``) to demo onvif_driver_node without a
camera. It only ever binds to 127.0.0.1."""
from __future__ import annotations

import argparse
import base64
import hashlib
import json
import math
import os
import re
import signal
import socket
import sys
import threading
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from xml.sax.saxutils import escape

from ptz_common import defaults as D
from ptz_common.kinematics import Axis

NS = {
    'env': 'http://www.w3.org/2003/05/soap-envelope',
    'tds': 'http://www.onvif.org/ver10/device/wsdl',
    'trt': 'http://www.onvif.org/ver10/media/wsdl',
    'tptz': 'http://www.onvif.org/ver20/ptz/wsdl',
    'tt': 'http://www.onvif.org/ver10/schema',
    'ter': 'http://www.onvif.org/ver10/error',
    'wsse': 'http://docs.oasis-open.org/wss/2004/01/oasis-200401-wss-wssecurity-secext-1.0.xsd',
    'wsu': 'http://docs.oasis-open.org/wss/2004/01/oasis-200401-wss-wssecurity-utility-1.0.xsd',
}
GENERIC = 'http://www.onvif.org/ver10/tptz/'
SPACE_URIS = {
    'AbsolutePanTiltPositionSpace': GENERIC + 'PanTiltSpaces/PositionGenericSpace',
    'AbsoluteZoomPositionSpace': GENERIC + 'ZoomSpaces/PositionGenericSpace',
    'RelativePanTiltTranslationSpace': GENERIC + 'PanTiltSpaces/TranslationGenericSpace',
    'RelativeZoomTranslationSpace': GENERIC + 'ZoomSpaces/TranslationGenericSpace',
    'ContinuousPanTiltVelocitySpace': GENERIC + 'PanTiltSpaces/VelocityGenericSpace',
    'ContinuousZoomVelocitySpace': GENERIC + 'ZoomSpaces/VelocityGenericSpace',
    'PanTiltSpeedSpace': GENERIC + 'PanTiltSpaces/GenericSpeedSpace',
    'ZoomSpeedSpace': GENERIC + 'ZoomSpaces/ZoomGenericSpeedSpace',
}
PROFILE, PTZ_CONFIG, PTZ_NODE = 'profile_1', 'ptz_config_1', 'ptz_node_1'


@dataclass(frozen=True)
class FakeCameraConfig:
    # The paper's camera (ptz_common.defaults) in the generic spaces: x = +-1 is +-180 deg of
    # pan, y = +-1 is +-90 deg of tilt, z = 0..1 is the whole zoom range.
    pan_range: tuple[float, float] = (D.PAN_LIMITS[0] / math.pi, D.PAN_LIMITS[1] / math.pi)   # x hard stops (+-175 deg)
    tilt_range: tuple[float, float] = (D.TILT_LIMITS[0] / (math.pi / 2), D.TILT_LIMITS[1] / (math.pi / 2))  # y (+-35 deg)
    pan_speed: float = D.MAX_PAN_RATE / math.pi            # x per second at velocity 1 (10 deg/s)
    tilt_speed: float = D.MAX_TILT_RATE / (math.pi / 2)    # y per second at velocity 1 (10 deg/s)
    zoom_speed: float = 1.0 / D.ZOOM_TIME                  # z per second at velocity 1 (wide to tele)
    default_timeout: float = 10.0     # s a ContinuousMove without Timeout lasts
    username: str = ''                # '' = no authentication
    password: str = field(default='', repr=False)
    unsupported: tuple[str, ...] = ()     # operations answered with ter:ActionNotSupported
    reject_spaces: bool = False       # explicit space URIs -> ter:SpaceNotSupported
    reject_timeout: bool = False      # ContinuousMove Timeout -> ter:TimeoutNotSupported
    ignore_timeout: bool = False      # accept ContinuousMove's Timeout and move on until a Stop
    max_presets: int = 32
    start_x: float = 0.0
    start_y: float = 0.0
    control_file: str = ''            # JSON {"mode": ...} read at every request (FAULT_MODES)


def _local(tag: str) -> str:
    return tag.rsplit('}', 1)[-1]


def _child(el, name: str):
    if el is None:
        return None
    for c in el:
        if _local(c.tag) == name:
            return c
    return None


def _text(el, name: str, default=None):
    c = _child(el, name)
    return c.text.strip() if c is not None and c.text else default


def parse_duration(text: str) -> float:
    m = re.fullmatch(r'P(?:(\d+(?:\.\d+)?)D)?(?:T(?:(\d+(?:\.\d+)?)H)?(?:(\d+(?:\.\d+)?)M)?(?:(\d+(?:\.\d+)?)S)?)?',
                     text.strip())
    if not m or not any(m.groups()):
        raise ValueError(f'bad xs:duration {text!r}')
    d, h, mi, s = (float(g) if g else 0.0 for g in m.groups())
    return ((d * 24 + h) * 60 + mi) * 60 + s


class SoapFault(Exception):
    def __init__(self, code: str, subcode: str, reason: str, http: int = 400):
        super().__init__(reason)
        self.code, self.subcode, self.reason, self.http = code, subcode, reason, http


class FakeCamera:
    """The camera's state and SOAP operations; thread-safe."""

    def __init__(self, cfg: FakeCameraConfig, base_url: str = 'http://127.0.0.1:0'):
        self.cfg = cfg
        self.base_url = base_url
        self.pan = Axis(*cfg.pan_range, position=cfg.start_x)
        self.tilt = Axis(*cfg.tilt_range, position=cfg.start_y)
        self.zoom = Axis(0.0, 1.0, position=0.0)
        self._last = time.monotonic()
        self.presets: dict[str, tuple[str, float, float, float]] = {}   # token -> (name, x, y, z)
        self._next_token = 1
        self.requests: dict[str, int] = {}
        self.faults = 0
        self.misbehaved: dict[str, int] = {}   # requests answered per --control mode
        self.auth_failures = 0
        self.last_timeout: float | None = None
        self.lock = threading.Lock()

    # ---- mechanics -------------------------------------------------------------------------
    def step(self, now: float) -> None:
        # A ContinuousMove's Timeout is each axis's jog duration: the integrator stops the axis
        # exactly when it runs out, whatever the step size.
        for axis in (self.pan, self.tilt, self.zoom):
            axis.step(now - self._last)
        self._last = now

    @property
    def moving(self) -> bool:
        return self.pan.moving or self.tilt.moving or self.zoom.moving

    def status(self) -> dict:
        with self.lock:
            self.step(time.monotonic())
            return {'time': time.monotonic(), 'x': self.pan.position, 'y': self.tilt.position,
                    'z': self.zoom.position, 'vx': self.pan.velocity, 'vy': self.tilt.velocity,
                    'moving': self.moving, 'requests': dict(self.requests), 'faults': self.faults,
                    'auth_failures': self.auth_failures, 'last_timeout': self.last_timeout,
                    'modes': dict(self.misbehaved),
                    'presets': {t: list(v) for t, v in self.presets.items()}}

    # ---- SOAP -------------------------------------------------------------------------------
    def handle(self, body: bytes) -> tuple[int, str]:
        try:
            root = ET.fromstring(body)
        except ET.ParseError as err:
            return self._fault(SoapFault('env:Sender', 'ter:WellFormed', f'XML parse error: {err}'))
        header = _child(root, 'Header')
        soap_body = _child(root, 'Body')
        if soap_body is None or len(soap_body) == 0:
            return self._fault(SoapFault('env:Sender', 'ter:InvalidArgs', 'no SOAP body'))
        request = soap_body[0]
        op = _local(request.tag)
        with self.lock:
            self.requests[op] = self.requests.get(op, 0) + 1
            try:
                self._authenticate(header)
                if op in self.cfg.unsupported:
                    raise SoapFault('env:Receiver', 'ter:ActionNotSupported',
                                    f'Optional action {op} not implemented', 500)
                handler = getattr(self, f'op_{op}', None)
                if handler is None:
                    raise SoapFault('env:Receiver', 'ter:ActionNotSupported',
                                    f'Optional action {op} not implemented', 500)
                self.step(time.monotonic())
                return 200, self._envelope(handler(request))
            except SoapFault as fault:
                return self._fault(fault)
            except (ValueError, TypeError) as err:
                return self._fault(SoapFault('env:Sender', 'ter:InvalidArgVal', str(err)))

    def _authenticate(self, header) -> None:
        if not self.cfg.username:
            return
        token = _child(_child(header, 'Security'), 'UsernameToken')
        ok = False
        if token is not None and _text(token, 'Username') == self.cfg.username:
            pw_el = _child(token, 'Password')
            given = pw_el.text.strip() if pw_el is not None and pw_el.text else ''
            if pw_el is not None and pw_el.get('Type', '').endswith('#PasswordDigest'):
                nonce = base64.b64decode(_text(token, 'Nonce', ''))
                created = _text(token, 'Created', '')
                digest = base64.b64encode(hashlib.sha1(
                    nonce + created.encode() + self.cfg.password.encode()).digest()).decode()
                ok = digest == given
            else:
                ok = given == self.cfg.password
        if not ok:
            self.auth_failures += 1
            raise SoapFault('env:Sender', 'ter:NotAuthorized', 'Sender not Authorized')

    def _envelope(self, inner: str) -> str:
        ns = ' '.join(f'xmlns:{k}="{v}"' for k, v in NS.items() if k not in ('wsse', 'wsu'))
        return f'<?xml version="1.0" encoding="UTF-8"?><env:Envelope {ns}><env:Body>{inner}</env:Body></env:Envelope>'

    def _fault(self, f: SoapFault) -> tuple[int, str]:
        self.faults += 1
        inner = (f'<env:Fault><env:Code><env:Value>{f.code}</env:Value><env:Subcode>'
                 f'<env:Value>{f.subcode}</env:Value></env:Subcode></env:Code>'
                 f'<env:Reason><env:Text xml:lang="en">{escape(f.reason)}</env:Text></env:Reason></env:Fault>')
        return f.http, self._envelope(inner)

    def _check_space(self, el) -> None:
        if self.cfg.reject_spaces and el is not None and el.get('space'):
            raise SoapFault('env:Sender', 'ter:SpaceNotSupported',
                            f'space not supported: {el.get("space")}')

    @staticmethod
    def _xy(el):
        return float(el.get('x', '0')), float(el.get('y', '0'))

    # device ---------------------------------------------------------------------------------
    def op_GetCapabilities(self, req) -> str:
        u = self.base_url
        return ('<tds:GetCapabilitiesResponse><tds:Capabilities>'
                f'<tt:Device><tt:XAddr>{u}/onvif/device_service</tt:XAddr></tt:Device>'
                f'<tt:Media><tt:XAddr>{u}/onvif/media_service</tt:XAddr><tt:StreamingCapabilities>'
                '<tt:RTPMulticast>false</tt:RTPMulticast><tt:RTP_TCP>true</tt:RTP_TCP>'
                '<tt:RTP_RTSP_TCP>true</tt:RTP_RTSP_TCP></tt:StreamingCapabilities></tt:Media>'
                f'<tt:PTZ><tt:XAddr>{u}/onvif/ptz_service</tt:XAddr></tt:PTZ>'
                '</tds:Capabilities></tds:GetCapabilitiesResponse>')

    def op_GetServices(self, req) -> str:
        u = self.base_url
        items = ''.join(f'<tds:Service><tds:Namespace>{NS[k]}</tds:Namespace><tds:XAddr>{u}/onvif/{s}</tds:XAddr>'
                        '<tds:Version><tt:Major>2</tt:Major><tt:Minor>0</tt:Minor></tds:Version></tds:Service>'
                        for k, s in (('tds', 'device_service'), ('trt', 'media_service'), ('tptz', 'ptz_service')))
        return f'<tds:GetServicesResponse>{items}</tds:GetServicesResponse>'

    def op_GetSystemDateAndTime(self, req) -> str:
        t = time.gmtime()
        return ('<tds:GetSystemDateAndTimeResponse><tds:SystemDateAndTime>'
                '<tt:DateTimeType>Manual</tt:DateTimeType><tt:DaylightSavings>false</tt:DaylightSavings>'
                f'<tt:UTCDateTime><tt:Time><tt:Hour>{t.tm_hour}</tt:Hour><tt:Minute>{t.tm_min}</tt:Minute>'
                f'<tt:Second>{t.tm_sec}</tt:Second></tt:Time><tt:Date><tt:Year>{t.tm_year}</tt:Year>'
                f'<tt:Month>{t.tm_mon}</tt:Month><tt:Day>{t.tm_mday}</tt:Day></tt:Date></tt:UTCDateTime>'
                '</tds:SystemDateAndTime></tds:GetSystemDateAndTimeResponse>')

    # media ----------------------------------------------------------------------------------
    def op_GetProfiles(self, req) -> str:
        return ('<trt:GetProfilesResponse>'
                f'<trt:Profiles token="{PROFILE}" fixed="true"><tt:Name>main</tt:Name>'
                f'<tt:PTZConfiguration token="{PTZ_CONFIG}"><tt:Name>ptz</tt:Name><tt:UseCount>1</tt:UseCount>'
                f'<tt:NodeToken>{PTZ_NODE}</tt:NodeToken><tt:DefaultPTZTimeout>PT{self.cfg.default_timeout:g}S'
                '</tt:DefaultPTZTimeout></tt:PTZConfiguration></trt:Profiles>'
                '<trt:Profiles token="profile_2" fixed="true"><tt:Name>no ptz</tt:Name></trt:Profiles>'
                '</trt:GetProfilesResponse>')

    # ptz --------------------------------------------------------------------------------------
    def _spaces(self) -> str:
        def rng(tag, lo, hi):
            return f'<tt:{tag}><tt:Min>{lo}</tt:Min><tt:Max>{hi}</tt:Max></tt:{tag}>'
        out = []
        for name, uri in SPACE_URIS.items():
            # A camera without a kind of move lists none of its spaces (what drivers probe).
            if (name.startswith('Absolute') and 'AbsoluteMove' in self.cfg.unsupported) or \
                    (name.startswith('Relative') and 'RelativeMove' in self.cfg.unsupported):
                continue
            xr = rng('XRange', 0, 1) if 'Zoom' in name and 'Position' in name or 'Speed' in name else rng('XRange', -1, 1)
            yr = rng('YRange', -1, 1) if 'PanTilt' in name and 'Speed' not in name else ''
            out.append(f'<tt:{name}><tt:URI>{uri}</tt:URI>{xr}{yr}</tt:{name}>')
        return ''.join(out)

    def op_GetConfigurationOptions(self, req) -> str:
        return ('<tptz:GetConfigurationOptionsResponse><tptz:PTZConfigurationOptions>'
                f'<tt:Spaces>{self._spaces()}</tt:Spaces>'
                '<tt:PTZTimeout><tt:Min>PT0.1S</tt:Min><tt:Max>PT60S</tt:Max></tt:PTZTimeout>'
                '</tptz:PTZConfigurationOptions></tptz:GetConfigurationOptionsResponse>')

    def op_GetNode(self, req) -> str:
        return (f'<tptz:GetNodeResponse><tptz:PTZNode token="{PTZ_NODE}" FixedHomePosition="false">'
                f'<tt:Name>head</tt:Name><tt:SupportedPTZSpaces>{self._spaces()}</tt:SupportedPTZSpaces>'
                f'<tt:MaximumNumberOfPresets>{self.cfg.max_presets}</tt:MaximumNumberOfPresets>'
                '<tt:HomeSupported>false</tt:HomeSupported></tptz:PTZNode></tptz:GetNodeResponse>')

    def op_ContinuousMove(self, req) -> str:
        vel = _child(req, 'Velocity')
        pt, zm = _child(vel, 'PanTilt'), _child(vel, 'Zoom')
        for el in (pt, zm):
            self._check_space(el)
        timeout_text = _text(req, 'Timeout')
        if timeout_text and self.cfg.reject_timeout:
            raise SoapFault('env:Sender', 'ter:TimeoutNotSupported', 'Timeout not supported')
        timeout = parse_duration(timeout_text) if timeout_text else self.cfg.default_timeout
        self.last_timeout = timeout
        if self.cfg.ignore_timeout:      # as ipycam 1.3.0: the move lasts until a Stop
            timeout = 3600.0
        vx, vy = self._xy(pt) if pt is not None else (0.0, 0.0)
        vz = float(zm.get('x', '0')) if zm is not None else 0.0
        for v in (vx, vy, vz):
            if not -1.0 <= v <= 1.0:
                raise SoapFault('env:Sender', 'ter:InvalidVelocity', f'velocity {v} outside [-1, 1]')
        self.pan.jog(vx * self.cfg.pan_speed, timeout)
        self.tilt.jog(vy * self.cfg.tilt_speed, timeout)
        self.zoom.jog(vz * self.cfg.zoom_speed, timeout)
        return '<tptz:ContinuousMoveResponse/>'

    def _slew(self, x, y, z, sx=1.0, sy=1.0) -> None:
        if x is not None:
            self.pan.slew(x, max(sx, 1e-3) * self.cfg.pan_speed)
        if y is not None:
            self.tilt.slew(y, max(sy, 1e-3) * self.cfg.tilt_speed)
        if z is not None:
            self.zoom.slew(z, self.cfg.zoom_speed)

    def _speed(self, req):
        sp = _child(_child(req, 'Speed'), 'PanTilt')
        if sp is None:
            return 1.0, 1.0
        self._check_space(sp)
        return self._xy(sp)

    def op_AbsoluteMove(self, req) -> str:
        pos = _child(req, 'Position')
        pt, zm = _child(pos, 'PanTilt'), _child(pos, 'Zoom')
        for el in (pt, zm):
            self._check_space(el)
        x, y = self._xy(pt) if pt is not None else (None, None)
        for v in (x, y):
            if v is not None and not -1.0 <= v <= 1.0:
                raise SoapFault('env:Sender', 'ter:InvalidPosition', f'position {v} outside [-1, 1]')
        z = float(zm.get('x', '0')) if zm is not None else None
        self._slew(x, y, z, *self._speed(req))
        return '<tptz:AbsoluteMoveResponse/>'

    def op_RelativeMove(self, req) -> str:
        tr = _child(req, 'Translation')
        pt, zm = _child(tr, 'PanTilt'), _child(tr, 'Zoom')
        for el in (pt, zm):
            self._check_space(el)
        dx, dy = self._xy(pt) if pt is not None else (0.0, 0.0)
        dz = float(zm.get('x', '0')) if zm is not None else None
        self._slew(self.pan.position + dx, self.tilt.position + dy,
                   None if dz is None else min(max(self.zoom.position + dz, 0.0), 1.0), *self._speed(req))
        return '<tptz:RelativeMoveResponse/>'

    def op_Stop(self, req) -> str:
        stop_pt = (_text(req, 'PanTilt', 'true') or 'true').lower() == 'true'
        stop_z = (_text(req, 'Zoom', 'true') or 'true').lower() == 'true'
        if stop_pt:
            self.pan.stop()
            self.tilt.stop()
        if stop_z:
            self.zoom.stop()
        return '<tptz:StopResponse/>'

    def op_GetStatus(self, req) -> str:
        pt_state = 'MOVING' if self.pan.moving or self.tilt.moving else 'IDLE'
        z_state = 'MOVING' if self.zoom.moving else 'IDLE'
        now = time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())
        return ('<tptz:GetStatusResponse><tptz:PTZStatus><tt:Position>'
                f'<tt:PanTilt x="{self.pan.position:.6f}" y="{self.tilt.position:.6f}" '
                f'space="{SPACE_URIS["AbsolutePanTiltPositionSpace"]}"/>'
                f'<tt:Zoom x="{self.zoom.position:.6f}" space="{SPACE_URIS["AbsoluteZoomPositionSpace"]}"/>'
                f'</tt:Position><tt:MoveStatus><tt:PanTilt>{pt_state}</tt:PanTilt><tt:Zoom>{z_state}</tt:Zoom>'
                f'</tt:MoveStatus><tt:UtcTime>{now}</tt:UtcTime></tptz:PTZStatus></tptz:GetStatusResponse>')

    def _preset_xml(self, token, name, x, y, z) -> str:
        return (f'<tptz:Preset token="{escape(token)}"><tt:Name>{escape(name)}</tt:Name><tt:PTZPosition>'
                f'<tt:PanTilt x="{x:.6f}" y="{y:.6f}"/><tt:Zoom x="{z:.6f}"/></tt:PTZPosition></tptz:Preset>')

    def op_GetPresets(self, req) -> str:
        items = ''.join(self._preset_xml(t, *v) for t, v in self.presets.items())
        return f'<tptz:GetPresetsResponse>{items}</tptz:GetPresetsResponse>'

    def op_SetPreset(self, req) -> str:
        name = _text(req, 'PresetName') or ''
        token = _text(req, 'PresetToken')
        if token is None:
            if len(self.presets) >= self.cfg.max_presets:
                raise SoapFault('env:Receiver', 'ter:TooManyPresets', 'preset memory full', 500)
            token = f'preset_{self._next_token}'
            self._next_token += 1
        elif token not in self.presets:
            raise SoapFault('env:Sender', 'ter:NoToken', f'no preset {token}')
        self.presets[token] = (name or token, self.pan.position, self.tilt.position, self.zoom.position)
        return f'<tptz:SetPresetResponse><tptz:PresetToken>{escape(token)}</tptz:PresetToken></tptz:SetPresetResponse>'

    def op_GotoPreset(self, req) -> str:
        token = _text(req, 'PresetToken')
        if token not in self.presets:
            raise SoapFault('env:Sender', 'ter:NoToken', f'no preset {token}')
        _, x, y, z = self.presets[token]
        self._slew(x, y, z)
        return '<tptz:GotoPresetResponse/>'

    def op_RemovePreset(self, req) -> str:
        token = _text(req, 'PresetToken')
        if self.presets.pop(token, None) is None:
            raise SoapFault('env:Sender', 'ter:NoToken', f'no preset {token}')
        return '<tptz:RemovePresetResponse/>'


# How the camera misbehaves, switched at run time through --control FILE ({"mode": "..."}):
FAULT_MODES = {
    'ok': 'answers as a camera should',
    'silent': 'reads each request and answers nothing (a hung camera) until the mode changes',
    'fault': 'answers every request with a SOAP fault (env:Receiver, ter:HardwareFailure)',
    'garbage': 'answers every request with HTTP 200 and bytes that are not XML',
}
GARBAGE = b'\x00\xffnot xml <<<\x07' * 8


class _Control:
    """The --control file's mode, re-read when the file changes; a bad file means "ok"."""

    def __init__(self, path: str):
        self.path, self._mtime, self._mode = path, None, 'ok'

    def mode(self) -> str:
        if not self.path:
            return 'ok'
        try:
            mtime = os.stat(self.path).st_mtime_ns
            if mtime != self._mtime:
                self._mtime = mtime
                with open(self.path) as f:
                    mode = json.load(f).get('mode', 'ok')
                self._mode = mode if mode in FAULT_MODES else 'ok'
        except (OSError, ValueError, AttributeError):
            self._mode = 'ok'
        return self._mode


class _Handler(BaseHTTPRequestHandler):
    camera: FakeCamera = None
    control: _Control = None
    protocol_version = 'HTTP/1.1'

    def do_POST(self):
        length = int(self.headers.get('Content-Length') or 0)
        body = self.rfile.read(length)
        mode = self.control.mode()
        self.camera.misbehaved[mode] = self.camera.misbehaved.get(mode, 0) + 1
        deadline = time.monotonic() + 60.0
        while mode == 'silent' and time.monotonic() < deadline:   # the client gave up long ago
            time.sleep(0.05)
            mode = self.control.mode()
        if mode == 'garbage':
            code, data = 200, GARBAGE
        elif mode == 'fault':
            code, text = self.camera._fault(SoapFault('env:Receiver', 'ter:HardwareFailure',
                                                      'PTZ hardware failure', http=500))
            data = text.encode()
        else:
            code, text = self.camera.handle(body)
            data = text.encode()
        self.send_response(code)
        self.send_header('Content-Type', 'application/soap+xml; charset=utf-8')
        self.send_header('Content-Length', str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def setup(self):
        super().setup()
        self.server.open_connections.add(self.connection)

    def finish(self):
        self.server.open_connections.discard(self.connection)
        super().finish()

    def log_message(self, fmt, *args):   # quiet: the tests read the status file instead
        pass


class FakeCameraServer:
    """The HTTP side: ``start()`` serves from a thread on 127.0.0.1 (port 0 = any free one)."""

    def __init__(self, cfg: FakeCameraConfig, port: int = 0):
        self.camera = FakeCamera(cfg)
        handler = type('Handler', (_Handler,), {'camera': self.camera,
                                                'control': _Control(cfg.control_file)})
        self.httpd = ThreadingHTTPServer(('127.0.0.1', port), handler)
        self.httpd.daemon_threads = True
        self.httpd.open_connections = set()
        self.port = self.httpd.server_address[1]
        self.camera.base_url = f'http://127.0.0.1:{self.port}'
        self._thread = None

    def start(self) -> 'FakeCameraServer':
        self._thread = threading.Thread(target=self.httpd.serve_forever, name='fake-onvif', daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop serving and drop kept-alive connections too, as a camera that loses power."""
        self.httpd.shutdown()
        self.httpd.server_close()
        for conn in list(self.httpd.open_connections):
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass


STATUS_FRAME = (
    "The status file is in ONVIF's generic spaces, not ROS's (REP 103): x and y are the pan and "
    "tilt positions in [-1, 1], z the zoom in [0, 1], vx and vy the generic velocities. The "
    "driver's calibration maps them to REP 103 (by default x = -1..1 is pan +180..-180 deg, "
    "y = -1..1 is tilt -90..+90 deg, z = 0..1 is zoom 1..30x); its ptz/state gives the pose in "
    "REP 103 units.")


def main(argv=None) -> int:
    from .credentials import CredentialsError, load_credentials
    p = argparse.ArgumentParser(prog='onvif_emulator',
                                description='Fake ONVIF PTZ camera on 127.0.0.1 for demos and tests.',
                                epilog=STATUS_FRAME)
    p.add_argument('--port', type=int, default=8080, help='TCP port on 127.0.0.1 (0 = any free port)')
    p.add_argument('--credentials-file', default='', help='accept only these credentials (username:password)')
    p.add_argument('--credentials-env', default='', help='... or take them from this environment variable')
    p.add_argument('--unsupported', default='', help='comma-separated operations to answer with ActionNotSupported')
    p.add_argument('--reject-spaces', action='store_true', help='fault requests that name a space URI')
    p.add_argument('--reject-timeout', action='store_true', help='fault ContinuousMove with a Timeout')
    p.add_argument('--ignore-timeout', action='store_true',
                   help="accept ContinuousMove's Timeout but move on until a Stop (as some cameras do)")
    p.add_argument('--status', default='',
                   help="write a JSON status file here (ONVIF's generic spaces, see below)")
    p.add_argument('--status-rate', type=float, default=50.0)
    p.add_argument('--pan', type=float, default=0.0, help='start pan, generic x')
    p.add_argument('--tilt', type=float, default=0.0, help='start tilt, generic y')
    p.add_argument('--control', default='',
                   help='JSON file {"mode": M} read at every request, to make the camera misbehave: '
                        + '; '.join(f'{k}: {v}' for k, v in FAULT_MODES.items()))
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    args = p.parse_args(argv)
    try:
        cred, warnings = load_credentials(args.credentials_file, args.credentials_env)
        cfg = FakeCameraConfig(username=cred.username, password=cred.password,
                               unsupported=tuple(s for s in args.unsupported.split(',') if s),
                               reject_spaces=args.reject_spaces, reject_timeout=args.reject_timeout,
                               ignore_timeout=args.ignore_timeout,
                               start_x=args.pan, start_y=args.tilt, control_file=args.control)
        server = FakeCameraServer(cfg, args.port).start()
    except (CredentialsError, ValueError, OSError) as err:
        print(f'onvif_emulator: error: {err}', file=sys.stderr)
        return 2
    for w in warnings:
        print(f'onvif_emulator: warning: {w}', file=sys.stderr)
    print(f'onvif_emulator: listening on http://127.0.0.1:{server.port} (auth '
          f'{"on" if cred.username else "off"})', flush=True)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *a: stop.set())
    signal.signal(signal.SIGINT, lambda *a: stop.set())
    period = 1.0 / args.status_rate if args.status_rate > 0 else 0.1
    while not stop.wait(period):
        if args.status:
            tmp = args.status + '.tmp'
            with open(tmp, 'w') as f:
                json.dump(server.camera.status(), f)
            os.replace(tmp, args.status)
    server.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
