"""onvif_xml: a reply whose element names use ONVIF prefixes it never declares (ipycam 1.3.0's
GetStatus) is mended by declaring them on the root, and then reads as the same document a
well-formed camera sends; well-formed replies, replies that are not XML, and unknown prefixes
are left exactly as they came."""
from lxml import etree

from ptz_pelco_driver.onvif_xml import KNOWN, mend, undeclared_prefixes

S = 'http://www.w3.org/2003/05/soap-envelope'
BODY = (b'<s:Body><ptz:GetStatusResponse><ptz:PTZStatus><tt:Position>'
        b'<tt:PanTilt x="0.25" y="-0.5"/></tt:Position></ptz:PTZStatus></ptz:GetStatusResponse></s:Body>')
# ipycam's envelope declares s, tds, tt and trt only.
IPYCAM = (b'<?xml version="1.0" encoding="UTF-8"?>\n<s:Envelope xmlns:s="' + S.encode() + b'" '
          b'xmlns:tt="http://www.onvif.org/ver10/schema">' + BODY + b'</s:Envelope>')
WELL_FORMED = IPYCAM.replace(b'xmlns:tt=', b'xmlns:ptz="http://www.onvif.org/ver20/ptz/wsdl" xmlns:tt=')


def test_undeclared_onvif_prefixes_are_declared_on_the_root():
    assert undeclared_prefixes(IPYCAM) == {'ptz'}
    fixed, prefixes = mend(IPYCAM)
    assert prefixes == {'ptz'} and undeclared_prefixes(fixed) == set()
    assert fixed.startswith(b'<?xml version="1.0" encoding="UTF-8"?>\n<s:Envelope xmlns:ptz="')
    root = etree.fromstring(fixed)
    status = root.find(f'.//{{{KNOWN["ptz"]}}}PTZStatus')
    assert status is not None
    assert etree.tostring(etree.fromstring(fixed), method='c14n') == \
        etree.tostring(etree.fromstring(WELL_FORMED), method='c14n')


def test_what_is_not_this_fault_is_left_alone():
    for content in (WELL_FORMED, b'\x00\xffnot xml <<<', b'', b'<a><foo:b/></a>',
                    IPYCAM.replace(b'</s:Envelope>', b'')):
        assert mend(content) == (content, set()), content[:40]
    assert undeclared_prefixes(WELL_FORMED) == set()
    assert undeclared_prefixes(b'\x00garbage') is None


def test_several_prefixes_and_a_root_without_declaration():
    doc = b'<s:Envelope><s:Body><tptz:StopResponse/><ter:Note/></s:Body></s:Envelope>'
    fixed, prefixes = mend(doc)
    assert prefixes == {'s', 'tptz', 'ter'}
    assert etree.fromstring(fixed).tag == f'{{{S}}}Envelope'
