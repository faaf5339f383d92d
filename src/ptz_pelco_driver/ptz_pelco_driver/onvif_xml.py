"""A lenient reading of ONVIF replies that are not namespace-well-formed.

Some cameras answer with element names whose prefix they never declare: ipycam 1.3.0 sends
``<ptz:PTZStatus>`` in an envelope that declares ``s``, ``tds``, ``tt`` and ``trt`` only. libxml2
parses that (a namespace error is not fatal) but keeps ``ptz:PTZStatus`` as a literal local name,
and zeep then fails with "Invalid tag name 'ptz:PTZStatus'", so every GetStatus of such a camera
fails and its state stays STALE.

``mend`` repairs exactly that case: when a reply parses as XML and its only fault is element
names with undeclared prefixes that are ONVIF's usual ones (``KNOWN``), it declares them on the
root element and returns the mended bytes with the prefixes it declared. Anything else (a
well-formed reply, a reply that is not XML at all, an unknown prefix) is returned unchanged, so
the strict path and its errors stay as they were. ``LenientTransport`` is zeep's Transport with
every reply passed through ``mend``; ``mended`` collects the prefixes, for the driver to log
once per camera.
"""
from __future__ import annotations

import re

# The prefixes ONVIF documents and cameras use, with their namespaces.
KNOWN = {
    'tt': 'http://www.onvif.org/ver10/schema',
    'tds': 'http://www.onvif.org/ver10/device/wsdl',
    'trt': 'http://www.onvif.org/ver10/media/wsdl',
    'tptz': 'http://www.onvif.org/ver20/ptz/wsdl',
    'ptz': 'http://www.onvif.org/ver20/ptz/wsdl',
    'ter': 'http://www.onvif.org/ver10/error',
    's': 'http://www.w3.org/2003/05/soap-envelope',
    'env': 'http://www.w3.org/2003/05/soap-envelope',
    'SOAP-ENV': 'http://www.w3.org/2003/05/soap-envelope',
    'soap': 'http://www.w3.org/2003/05/soap-envelope',
}
_ROOT_TAG = re.compile(rb'<(?![?!])[^\s>/]+')


def _parse(content: bytes, recover: bool):
    from lxml import etree
    return etree.fromstring(content, etree.XMLParser(recover=recover, resolve_entities=False,
                                                     no_network=True))


def undeclared_prefixes(content: bytes) -> set[str] | None:
    """Prefixes of element names that no namespace declaration covers (empty for well-formed
    XML); None if it is not XML at all."""
    from lxml import etree
    try:
        _parse(content, recover=False)
        return set()
    except (etree.XMLSyntaxError, ValueError):
        pass
    try:      # as zeep parses: libxml2 keeps an undeclared "ptz:Name" as a literal name
        root = _parse(content, recover=True)
    except (etree.XMLSyntaxError, ValueError):
        return None
    if root is None:
        return None
    out = set()
    for el in root.iter():
        tag = el.tag
        if isinstance(tag, str) and not tag.startswith('{') and ':' in tag:
            out.add(tag.split(':', 1)[0])
    return out


def mend(content: bytes) -> tuple[bytes, set[str]]:
    """``content`` with its undeclared ONVIF prefixes declared on the root, and those prefixes;
    unchanged (and an empty set) when there is nothing this can mend."""
    prefixes = undeclared_prefixes(content)
    if not prefixes or not prefixes <= set(KNOWN):
        return content, set()
    decl = b''.join(b' xmlns:%s="%s"' % (p.encode(), KNOWN[p].encode()) for p in sorted(prefixes))
    m = _ROOT_TAG.search(content)
    if m is None:
        return content, set()
    fixed = content[:m.end()] + decl + content[m.end():]
    from lxml import etree
    try:
        _parse(fixed, recover=False)
    except (etree.XMLSyntaxError, ValueError):   # something else is wrong too: not ours to mend
        return content, set()
    return fixed, prefixes


def lenient_transport(**kwargs):
    """A zeep Transport whose replies go through ``mend`` (its ``mended`` set grows with the
    prefixes it had to declare)."""
    from zeep.transports import Transport

    class LenientTransport(Transport):
        mended: set = set()

        def post(self, address, message, headers):
            response = super().post(address, message, headers)
            fixed, prefixes = mend(response.content)
            if prefixes:
                response._content = fixed
                self.mended |= prefixes
            return response

    t = LenientTransport(**kwargs)
    t.mended = set()
    return t
