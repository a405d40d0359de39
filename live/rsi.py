"""The KUKA Robot Sensor Interface exchange over UDP, as ROS-Industrial's ``kuka_rsi_hw_interface`` and
``kuka_rsi_simulator`` speak it (``ros-industrial/kuka_experimental``).

Every cycle (12 ms on a KR C2, 4 ms on a KR C4) the controller sends ``<Rob TYPE="KUKA">`` with
``RIst``/``RSol`` (actual / set-point Cartesian pose X Y Z A B C), ``AIPos``/``ASPos`` (actual /
set-point axis angles A1..A6 in degrees), ``Delay D`` (late or missing answers it counted) and ``IPOC``
(its cycle time stamp, ms).  The sensor PC answers with ``<Sen Type="ImFree">`` holding ``AK`` (axis
corrections A1..A6 in degrees, absolute offsets from the axes at RSI start) and the echoed ``IPOC``.

Messages are built from preformatted templates (one ``%`` per message) and parsed with the standard
library's expat-based ``xml.etree.ElementTree`` (~15-25 µs a message, measured in the tests' timing).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from mcas.errors import FieldError

CYCLES_S = (0.004, 0.012)
"""The controller's RSI cycles (s): 4 ms (KR C4) and 12 ms (KR C2).  A ride runs at one, an RSI export is
resampled to one (mcatune decision: any other value is refused rather than resampled to a rate no
controller reads)."""
AXES = ("A1", "A2", "A3", "A4", "A5", "A6")
CARTESIAN = ("X", "Y", "Z", "A", "B", "C")
AK_DECIMALS = 10
"""Decimals of the AK/AIPos values written (1e-10 deg): the axis values round-trip to well under
1e-9 deg.  ROS-Industrial's driver writes ``std::to_string`` (6 decimals); both parse alike."""

_AXES_FMT = " ".join(f'{a}="%.{AK_DECIMALS}f"' for a in AXES)
_SEN = f'<Sen Type="ImFree"><AK {_AXES_FMT} /><IPOC>%d</IPOC></Sen>'
_ROB = ('<Rob TYPE="KUKA"><RIst X="0.0" Y="0.0" Z="0.0" A="0.0" B="0.0" C="0.0" />'
        '<RSol X="0.0" Y="0.0" Z="0.0" A="0.0" B="0.0" C="0.0" />'
        f'<AIPos {_AXES_FMT} /><ASPos {_AXES_FMT} /><Delay D="%d" /><IPOC>%d</IPOC></Rob>')


def check_cycle(value: float, field: str) -> float:
    """``value`` (s) when it is one of :data:`CYCLES_S`; a FieldError on ``field`` otherwise."""
    if not any(abs(value - c) < 1e-12 for c in CYCLES_S):
        raise FieldError(field, f"the KUKA RSI cycle is 0.004 or 0.012 s, got {value:g}")
    return float(value)


class RsiMessageError(FieldError):
    """A datagram that is not the expected RSI document; ``field`` names the element or attribute."""


@dataclass(frozen=True)
class RobMessage:
    """One controller datagram: poses (mm, deg), axes (deg), Delay count and the IPOC stamp (ms)."""

    ipoc: int
    delay: int
    aipos: tuple[float, ...]
    aspos: tuple[float, ...]
    rist: tuple[float, ...]
    rsol: tuple[float, ...]


def _root(data: bytes, tag: str) -> ET.Element:
    try:
        root = ET.fromstring(data)
    except (ET.ParseError, ValueError, UnicodeDecodeError) as exc:
        raise RsiMessageError(tag, f"not an XML document ({exc})") from None
    if root.tag != tag:
        raise RsiMessageError(tag, f"expected root <{tag}>, got <{root.tag}>")
    return root


def _children(root: ET.Element) -> dict[str, ET.Element]:
    return {child.tag: child for child in root}


def _values(els: dict[str, ET.Element], where: str, element: str, names: tuple[str, ...],
            default: tuple[float, ...] | None = None) -> tuple[float, ...]:
    el = els.get(element)
    if el is None:
        if default is not None:
            return default
        raise RsiMessageError(f"{where}.{element}", "missing")
    attrib = el.attrib
    try:
        return tuple([float(attrib[n]) for n in names])
    except KeyError as exc:
        raise RsiMessageError(f"{where}.{element}.{exc.args[0]}", "missing") from None
    except ValueError:
        raise RsiMessageError(f"{where}.{element}", f"not a number in {attrib}") from None


def _ipoc(els: dict[str, ET.Element], where: str) -> int:
    el = els.get("IPOC")
    if el is None or el.text is None:
        raise RsiMessageError(f"{where}.IPOC", "missing")
    try:
        return int(el.text)
    except ValueError:
        raise RsiMessageError(f"{where}.IPOC", f"not an integer: {el.text!r}") from None


_ZERO_POSE = (0.0,) * 6


def parse_rob(data: bytes) -> RobMessage:
    """The controller's ``<Rob TYPE="KUKA">``; ``AIPos`` and ``IPOC`` are required, ``ASPos`` defaults
    to ``AIPos``, the Cartesian poses and ``Delay`` to 0."""
    els = _children(_root(data, "Rob"))
    delay_el = els.get("Delay")
    try:
        delay = int(delay_el.attrib.get("D", 0)) if delay_el is not None else 0
    except ValueError:
        raise RsiMessageError("Rob.Delay.D", f"not an integer: {delay_el.attrib.get('D')!r}") from None
    aipos = _values(els, "Rob", "AIPos", AXES)
    return RobMessage(ipoc=_ipoc(els, "Rob"), delay=delay, aipos=aipos,
                      aspos=_values(els, "Rob", "ASPos", AXES, aipos),
                      rist=_values(els, "Rob", "RIst", CARTESIAN, _ZERO_POSE),
                      rsol=_values(els, "Rob", "RSol", CARTESIAN, _ZERO_POSE))


def parse_sen(data: bytes) -> tuple[tuple[float, ...], int]:
    """The sensor PC's ``<Sen>``: (AK corrections A1..A6 in deg, echoed IPOC)."""
    els = _children(_root(data, "Sen"))
    return _values(els, "Sen", "AK", AXES), _ipoc(els, "Sen")


def format_sen(ak, ipoc: int) -> bytes:
    """``<Sen Type="ImFree">`` with AK = ``ak`` (6 values, deg) and the echoed IPOC."""
    return (_SEN % (ak[0], ak[1], ak[2], ak[3], ak[4], ak[5], ipoc)).encode()


def format_rob(aipos, aspos, delay: int, ipoc: int) -> bytes:
    """``<Rob TYPE="KUKA">`` as the controller (and ``kuka_rsi_simulator``) sends it; Cartesian poses 0."""
    return (_ROB % (*aipos, *aspos, delay, ipoc)).encode()
