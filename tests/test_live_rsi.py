"""The RSI exchange: ROS-Industrial's documents parse, ours round-trip, bad datagrams name the field."""

from __future__ import annotations

import pytest

from live.rsi import RsiMessageError, format_rob, format_sen, parse_rob, parse_sen

# As kuka_rsi_simulator builds <Rob> (ElementTree.tostring, str() of floats) and kuka_rsi_hw_interface
# builds <Sen> (TinyXML stream printing, std::to_string: 6 decimals).
PEER_ROB = (b'<Rob TYPE="KUKA"><RIst A="0.0" B="0.0" C="0.0" X="0.0" Y="0.0" Z="0.0" />'
            b'<RSol A="0.0" B="0.0" C="0.0" X="0.0" Y="0.0" Z="0.0" />'
            b'<AIPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0" />'
            b'<ASPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0" />'
            b'<Delay D="2" /><IPOC>1244</IPOC></Rob>')
PEER_SEN = (b'<Sen Type="ImFree"><AK A1="0.000000" A2="-0.012500" A3="0.000000" A4="0.000000" '
            b'A5="1.500000" A6="0.000000"/><IPOC>1244</IPOC></Sen>')


def test_parses_the_peer_documents():
    m = parse_rob(PEER_ROB)
    assert (m.ipoc, m.delay) == (1244, 2)
    assert m.aipos == (0.0, -90.0, 90.0, 0.0, 90.0, 0.0) == m.aspos
    assert parse_sen(PEER_SEN) == ((0.0, -0.0125, 0.0, 0.0, 1.5, 0.0), 1244)


def test_round_trip_keeps_axes_to_1e_10_deg():
    q = (12.3456789012345, -21.37, -24.26, 0.0, 45.63, -179.999999999)
    ak, ipoc = parse_sen(format_sen(q, 2**40 + 7))
    assert ipoc == 2**40 + 7
    assert max(abs(a - b) for a, b in zip(ak, q, strict=True)) < 1e-10
    m = parse_rob(format_rob(q, q, 5, 96))
    assert (m.ipoc, m.delay) == (96, 5) and max(abs(a - b) for a, b in zip(m.aipos, q, strict=True)) < 1e-10


@pytest.mark.parametrize(("data", "field"), [
    (b"", "Rob"),
    (b"<Rob TYPE='KUKA'><AIPos A1='0'", "Rob"),
    (b"<Sen Type='ImFree'/>", "Rob"),
    (PEER_ROB.replace(b"<IPOC>1244</IPOC>", b""), "Rob.IPOC"),
    (PEER_ROB.replace(b"<IPOC>1244", b"<IPOC>12x4"), "Rob.IPOC"),
    (PEER_ROB.replace(b' A4="0.0" A5="90.0" A6="0.0" /><ASPos', b' /><ASPos'), "Rob.AIPos.A4"),
    (PEER_ROB.replace(b'A2="-90.0"', b'A2="nope"', 1), "Rob.AIPos"),
    (b"\xff\xfe<Rob/>", "Rob"),
])
def test_bad_datagrams_name_the_field(data, field):
    with pytest.raises(RsiMessageError) as err:
        parse_rob(data)
    assert err.value.field == field
