"""Blocking ONVIF PTZ calls through onvif-zeep, with the faults real cameras send turned into
a few kinds the driver can act on.

* ``unsupported``: ter:ActionNotSupported / "not implemented": the operation is remembered as
  missing (``unsupported`` set) and the controller falls back (RelativeMove -> AbsoluteMove).
* ``space``: ter:SpaceNotSupported / "space not supported": the call is retried once without
  explicit space URIs (the camera's default spaces) and spaces stay off from then on; a
  ContinuousMove Timeout the camera refuses (ter:TimeoutNotSupported) and a refused Speed are
  dropped the same way.
* ``auth``: ter:NotAuthorized / HTTP 401 and friends.
* link errors (connection refused, timeouts) raise ``OnvifLinkError``.

Credentials go to zeep's WS-Security UsernameToken (PasswordDigest unless ``password_digest``
is off) and nowhere else: errors are rebuilt from fault codes and reasons, and the zeep loggers
that can print whole envelopes are held at WARNING."""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass

from .credentials import Credentials
from .onvif_xml import lenient_transport

GENERIC = 'http://www.onvif.org/ver10/tptz/'
SPACES = {
    'abs_pt': GENERIC + 'PanTiltSpaces/PositionGenericSpace',
    'abs_z': GENERIC + 'ZoomSpaces/PositionGenericSpace',
    'rel_pt': GENERIC + 'PanTiltSpaces/TranslationGenericSpace',
    'rel_z': GENERIC + 'ZoomSpaces/TranslationGenericSpace',
    'vel_pt': GENERIC + 'PanTiltSpaces/VelocityGenericSpace',
    'vel_z': GENERIC + 'ZoomSpaces/VelocityGenericSpace',
    'speed_pt': GENERIC + 'PanTiltSpaces/GenericSpeedSpace',
    'speed_z': GENERIC + 'ZoomSpaces/ZoomGenericSpeedSpace',
}


class OnvifLinkError(RuntimeError):
    """The camera cannot be reached (refused, timed out, unreachable)."""


class OnvifFault(RuntimeError):
    def __init__(self, op: str, kind: str, message: str):
        super().__init__(f'{op}: {message}')
        self.op, self.kind, self.message = op, kind, message


def _quiet_zeep() -> None:
    # zeep.transports logs full SOAP envelopes at DEBUG; with PasswordText they hold the password.
    for name in ('zeep', 'zeep.transports', 'zeep.wsdl', 'zeep.xsd', 'urllib3', 'onvif'):
        logging.getLogger(name).setLevel(logging.WARNING)
    # A reply value zeep cannot translate (ipycam's UtcTime is no xs:dateTime) is logged with a
    # traceback and read as None; the driver reads no such field, so nothing is lost.
    logging.getLogger('zeep.xsd.types.simple').setLevel(logging.CRITICAL)


def classify(err: Exception) -> tuple[str, str]:
    """(kind, message) of an exception from zeep/requests/onvif-zeep."""
    import requests
    import zeep.exceptions
    if isinstance(err, (requests.ConnectionError, requests.Timeout)):
        return 'link', type(err).__name__
    if isinstance(err, zeep.exceptions.Fault):
        subcodes = [getattr(q, 'localname', str(q)) for q in (err.subcodes or [])]
        text = ' '.join(subcodes + [err.message or '']).lower()
        reason = err.message or (subcodes[-1] if subcodes else 'SOAP fault')
        detail = f'{"/".join(subcodes)}: {reason}' if subcodes else reason
    elif isinstance(err, zeep.exceptions.TransportError):
        text = f'http {err.status_code}'
        detail = f'HTTP status {err.status_code}'
        if err.status_code in (401, 403):
            return 'auth', f'{detail} (not authorized)'
    else:
        text = str(err).lower()
        detail = str(err).replace('Unknown error: ', '')
        if any(s in text for s in ('connection refused', 'max retries', 'timed out', 'newconnectionerror',
                                   'connection aborted', 'remote end closed')):
            return 'link', detail
    if 'notauthorized' in text or 'not authorized' in text or 'authority' in text:
        return 'auth', detail
    if 'spacenotsupported' in text or 'space not supported' in text or 'nosuchspace' in text:
        return 'space', detail
    if 'timeoutnotsupported' in text:
        return 'timeout', detail
    if 'invalidspeed' in text or 'speed' in text and 'not supported' in text:
        return 'speed', detail
    if 'actionnotsupported' in text or 'not implemented' in text or 'notimplemented' in text \
            or 'not supported' in text:
        return 'unsupported', detail
    return 'other', detail


def _duration(seconds: float) -> str:
    return f'PT{max(seconds, 0.001):.3f}S'


@dataclass
class PtzStatus:
    x: float | None
    y: float | None
    z: float | None
    moving: bool | None


class OnvifClient:
    def __init__(self, host: str, port: int, credentials: Credentials, wsdl_dir: str = '',
                 timeout: float = 2.0, profile_token: str = '', password_digest: bool = True):
        self.host, self.port = host, port
        self._cred = credentials
        self.wsdl_dir = wsdl_dir
        self.timeout = timeout
        self.profile_token = profile_token
        self.password_digest = password_digest
        self.use_spaces = True
        self.use_timeout = True
        self.use_speed = True
        self.unsupported: set[str] = set()
        self.timeout_range: tuple[float, float] | None = None
        self.max_presets: int | None = None
        self._ptz = None
        self._transport = None
        self._presets: dict[str, str] = {}      # name -> token

    # ---- connection ------------------------------------------------------------------------
    def connect(self) -> str:
        """Open the device, pick the PTZ profile, read options; returns a one-line summary."""
        _quiet_zeep()
        import onvif
        wsdl = self.wsdl_dir or os.path.join(os.path.dirname(os.path.dirname(onvif.__file__)), 'wsdl')
        if not os.path.isfile(os.path.join(wsdl, 'ptz.wsdl')):
            raise OnvifFault('connect', 'other', f'no ptz.wsdl in wsdl_dir {wsdl}')
        transport = lenient_transport(timeout=self.timeout, operation_timeout=self.timeout)
        self._transport = transport
        try:
            cam = onvif.ONVIFCamera(self.host, self.port, self._cred.username, self._cred.password,
                                    wsdl_dir=wsdl, encrypt=self.password_digest, no_cache=True,
                                    transport=transport)
            media = cam.create_media_service()
            self._ptz = cam.create_ptz_service().ws_client
            profiles = media.ws_client.GetProfiles()
        except Exception as err:
            self._raise('connect', err)
        ptz_profiles = [p for p in profiles if getattr(p, 'PTZConfiguration', None) is not None]
        if self.profile_token:
            chosen = [p for p in profiles if p.token == self.profile_token]
            if not chosen:
                raise OnvifFault('connect', 'other', f'no media profile with token {self.profile_token!r} '
                                 f'(have {[p.token for p in profiles]})')
        elif not ptz_profiles:
            raise OnvifFault('connect', 'other', 'no media profile has a PTZ configuration')
        else:
            chosen = ptz_profiles
        profile = chosen[0]
        self.profile_token = profile.token
        notes = [f'profile {profile.token}']
        cfg = getattr(profile, 'PTZConfiguration', None)
        if cfg is not None:
            self._read_options(cfg, notes)
        self.refresh_presets()
        return ', '.join(notes)

    @property
    def lenient(self) -> set:
        """Namespace prefixes the camera's replies use without declaring them, mended so far
        (``onvif_xml``)."""
        return set(self._transport.mended) if self._transport is not None else set()

    def _read_options(self, cfg, notes: list) -> None:
        try:
            opts = self._ptz.GetConfigurationOptions(ConfigurationToken=cfg.token)
            spaces = getattr(opts, 'Spaces', None)
            uris, listed = set(), set()
            if spaces is not None:
                for group in ('AbsolutePanTiltPositionSpace', 'ContinuousPanTiltVelocitySpace',
                              'RelativePanTiltTranslationSpace', 'AbsoluteZoomPositionSpace',
                              'ContinuousZoomVelocitySpace', 'RelativeZoomTranslationSpace'):
                    found = [s.URI for s in (getattr(spaces, group, None) or [])]
                    uris.update(found)
                    listed.update([group] if found else [])
            if uris and not uris & set(SPACES.values()):
                self.use_spaces = False
                notes.append('no generic spaces listed: using the camera defaults')
            # Capability probing: a camera lists a space for each kind of move it can make.
            for group, op in (('AbsolutePanTiltPositionSpace', 'AbsoluteMove'),
                              ('RelativePanTiltTranslationSpace', 'RelativeMove')):
                if listed and group not in listed:
                    self.unsupported.add(op)
                    notes.append(f'no {op} (no {group} listed)')
            timeout = getattr(opts, 'PTZTimeout', None)
            if timeout is not None and timeout.Min is not None and timeout.Max is not None:
                self.timeout_range = (timeout.Min.total_seconds(), timeout.Max.total_seconds())
        except Exception as err:
            kind, msg = classify(err)
            if kind == 'link':
                raise OnvifLinkError(f'GetConfigurationOptions: {msg}') from None
            notes.append(f'GetConfigurationOptions unavailable ({msg})')
        node_token = getattr(cfg, 'NodeToken', None)
        if node_token:
            try:
                node = self._ptz.GetNode(NodeToken=node_token)
                self.max_presets = getattr(node, 'MaximumNumberOfPresets', None)
                if self.max_presets is not None:
                    notes.append(f'{self.max_presets} presets')
            except Exception as err:
                kind, msg = classify(err)
                if kind == 'link':
                    raise OnvifLinkError(f'GetNode: {msg}') from None
                notes.append(f'GetNode unavailable ({msg})')

    def _raise(self, op: str, err: Exception):
        kind, msg = classify(err)
        if kind == 'link':
            raise OnvifLinkError(f'{op}: {msg}') from None
        if kind == 'unsupported':
            self.unsupported.add(op)
        raise OnvifFault(op, kind, msg) from None

    def _call(self, op: str, build):
        """``build()`` gives the kwargs under the current space/timeout/speed settings; a
        space, timeout or speed fault switches that feature off and retries."""
        if self._ptz is None:
            raise OnvifLinkError(f'{op}: not connected')
        for _ in range(4):
            try:
                return getattr(self._ptz, op)(**build())
            except Exception as err:
                kind, _msg = classify(err)
                if kind == 'space' and self.use_spaces:
                    self.use_spaces = False
                    continue
                if kind == 'timeout' and self.use_timeout and op == 'ContinuousMove':
                    self.use_timeout = False
                    continue
                if kind in ('speed', 'space') and self.use_speed and op in ('AbsoluteMove', 'RelativeMove', 'GotoPreset'):
                    self.use_speed = False
                    continue
                self._raise(op, err)
        raise OnvifFault(op, 'other', 'retries exhausted')

    def _vec(self, key: str, **values) -> dict:
        if self.use_spaces:
            values['space'] = SPACES[key]
        return values

    # ---- operations ------------------------------------------------------------------------
    def continuous_move(self, vx: float, vy: float, vz: float, timeout: float) -> None:
        if self.timeout_range is not None:
            timeout = min(max(timeout, self.timeout_range[0]), self.timeout_range[1])

        def build():
            kw = {'ProfileToken': self.profile_token,
                  'Velocity': {'PanTilt': self._vec('vel_pt', x=vx, y=vy), 'Zoom': self._vec('vel_z', x=vz)}}
            if self.use_timeout:
                kw['Timeout'] = _duration(timeout)
            return kw
        self._call('ContinuousMove', build)

    def absolute_move(self, x: float, y: float, z: float | None, speed_x: float, speed_y: float) -> None:
        def build():
            pos = {'PanTilt': self._vec('abs_pt', x=x, y=y)}
            if z is not None:
                pos['Zoom'] = self._vec('abs_z', x=z)
            kw = {'ProfileToken': self.profile_token, 'Position': pos}
            if self.use_speed and (speed_x > 0 or speed_y > 0):
                kw['Speed'] = {'PanTilt': self._vec('speed_pt', x=speed_x or 1.0, y=speed_y or 1.0)}
            return kw
        self._call('AbsoluteMove', build)

    def relative_move(self, dx: float, dy: float, dz: float | None) -> None:
        def build():
            tr = {'PanTilt': self._vec('rel_pt', x=dx, y=dy)}
            if dz is not None:
                tr['Zoom'] = self._vec('rel_z', x=dz)
            return {'ProfileToken': self.profile_token, 'Translation': tr}
        self._call('RelativeMove', build)

    def stop(self) -> None:
        self._call('Stop', lambda: {'ProfileToken': self.profile_token, 'PanTilt': True, 'Zoom': True})

    def get_status(self) -> PtzStatus:
        st = self._call('GetStatus', lambda: {'ProfileToken': self.profile_token})
        pos = getattr(st, 'Position', None)
        pt = getattr(pos, 'PanTilt', None) if pos is not None else None
        zm = getattr(pos, 'Zoom', None) if pos is not None else None
        ms = getattr(st, 'MoveStatus', None)
        moving = None
        if ms is not None:
            states = [str(getattr(ms, a, '') or '').upper() for a in ('PanTilt', 'Zoom')]
            if any(states):
                moving = any(s == 'MOVING' for s in states)
        return PtzStatus(getattr(pt, 'x', None), getattr(pt, 'y', None), getattr(zm, 'x', None), moving)

    def refresh_presets(self) -> None:
        try:
            presets = self._call('GetPresets', lambda: {'ProfileToken': self.profile_token}) or []
        except OnvifFault:
            return
        self._presets = {}
        for p in presets:
            name = getattr(p, 'Name', None) or p.token
            self._presets[str(name)] = p.token

    def set_preset(self, n: int) -> None:
        kw = {'ProfileToken': self.profile_token, 'PresetName': str(n)}
        if str(n) in self._presets:
            kw['PresetToken'] = self._presets[str(n)]
        token = self._call('SetPreset', lambda: kw)
        self._presets[str(n)] = token if isinstance(token, str) else kw.get('PresetToken', str(n))

    def _token(self, op: str, n: int) -> str:
        if str(n) not in self._presets:
            self.refresh_presets()
        if str(n) not in self._presets:
            raise OnvifFault(op, 'other', f'no preset named {n} on the camera')
        return self._presets[str(n)]

    def goto_preset(self, n: int) -> None:
        token = self._token('GotoPreset', n)
        self._call('GotoPreset', lambda: {'ProfileToken': self.profile_token, 'PresetToken': token})

    def remove_preset(self, n: int) -> None:
        token = self._token('RemovePreset', n)
        self._call('RemovePreset', lambda: {'ProfileToken': self.profile_token, 'PresetToken': token})
        self._presets.pop(str(n), None)
