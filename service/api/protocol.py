"""uvicorn's httptools protocol with a request deadline and a head limit.

A complete request within ``timeout_s`` or close; a request line and headers over
``max_header_bytes`` answer 431 and close.

uvicorn times out only idle keep-alive connections; a client that connects and sends nothing,
or half a header, or a body byte by byte, holds its connection for ever, and a few hundred of
them exhaust ``limit_concurrency`` for everyone.  Here every request (request line, headers and
body) must have arrived ``timeout_s`` after the connection opened or the previous response
ended; otherwise the connection is closed.  The deadline is absolute (not reset by each byte),
so trickling does not extend it; a response that takes long (an event stream) is not affected.

uvicorn sets no size on a request's head with httptools (its ``h11_max_incomplete_event_size`` is
h11's only), so an 8 MB header reached the app.  Here the head is counted twice: as parsed (the URL
and each ``name: value`` as httptools hands them over), which answers 431 at the limit, and as
received while the head is incomplete, which bounds what httptools buffers for one header still
being sent (the limit plus the read in which the head began).

httptools (uvicorn's C parser, ``uvicorn[standard]``) rather than h11: h11 parses and validates
every request and response header in Python, most of the server's CPU time on a small answer.
"""

from __future__ import annotations

import asyncio
import json

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from service.api.guards import header_too_large

LINGER_S = 1.0
"""After a 431 the connection reads and drops what the client still sends for this long before it
closes: closing with unread bytes would reset the connection, and the client could lose the answer."""


class HeadTooLarge(Exception):
    """Raised in a parser callback to stop parsing a head over the limit (answered 431)."""


class DeadlineHttpToolsProtocol(HttpToolsProtocol):
    timeout_s: float = 10.0
    max_header_bytes: int = 32768
    _head: int = 0
    """Head bytes of the current request as parsed (URL, ``name: value`` lines)."""
    _received: int = 0
    """Bytes received in the reads after the one in which the current head began, while it is
    incomplete (all of them head bytes)."""
    _in_head: bool = False
    _fresh: bool = False
    """The current head began in the read being parsed (whose earlier bytes may be another request's)."""
    _too_large: bool = False
    _timer: asyncio.TimerHandle | None = None
    _complete: int = 0
    """Requests received in full and not yet answered (pipelined ones included): no deadline then."""

    def _arm(self) -> None:
        self._disarm()
        self._timer = self.loop.call_later(self.timeout_s, self._expire)

    def _disarm(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _expire(self) -> None:
        self._timer = None
        if self._complete == 0 and not self.transport.is_closing():
            self.transport.close()

    def connection_made(self, transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def on_message_complete(self) -> None:
        super().on_message_complete()
        self._complete += 1
        self._disarm()

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._head, self._in_head = 16, True  # the method and " HTTP/1.1\r\n" around the URL
        self._received, self._fresh = 0, True

    def _count(self, n: int) -> None:
        self._head += n
        if self._head > self.max_header_bytes:
            self._too_large = True
            raise HeadTooLarge

    def on_url(self, url: bytes) -> None:
        self._count(len(url))
        super().on_url(url)

    def on_header(self, name: bytes, value: bytes) -> None:
        self._count(len(name) + len(value) + 4)
        super().on_header(name, value)

    def on_headers_complete(self) -> None:
        self._in_head, self._received = False, 0
        super().on_headers_complete()

    def data_received(self, data: bytes) -> None:
        if self._too_large:
            return  # answered 431; the rest of the head is dropped until the connection closes
        super().data_received(data)
        if not self._in_head or self.transport.is_closing():
            return
        if self._fresh:
            self._fresh = False
            return
        self._received += len(data)
        if self._received > self.max_header_bytes:  # one header still arriving, larger than the limit
            self._too_large = True
            self.send_400_response("")  # answered 431, below

    def send_400_response(self, msg: str) -> None:
        """uvicorn's answer to a request it cannot parse; a head over the limit is a 431 instead."""
        if not self._too_large:
            super().send_400_response(msg)
            return
        detail, message = header_too_large(self.max_header_bytes)
        body = json.dumps({"detail": detail, "message": message}).encode()
        self.transport.write(b"HTTP/1.1 431 Request Header Fields Too Large\r\ncontent-type: application/json"
                             b"\r\ncontent-length: %d\r\nconnection: close\r\n\r\n%s" % (len(body), body))
        if self.transport.can_write_eof():
            self.transport.write_eof()
        self.loop.call_later(LINGER_S, self.transport.close)

    def on_response_complete(self) -> None:
        self._complete = max(0, self._complete - 1)
        super().on_response_complete()
        if self._complete == 0 and not self.transport.is_closing():
            self._arm()  # the next request on this keep-alive connection has its own deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)


def deadline_protocol(timeout_s: float, max_header_bytes: int = 32768) -> type[DeadlineHttpToolsProtocol]:
    """The protocol class for ``uvicorn.run(http=...)`` with this request deadline and head limit."""
    return type("DeadlineHttpToolsProtocol", (DeadlineHttpToolsProtocol,),
                {"timeout_s": float(timeout_s), "max_header_bytes": int(max_header_bytes)})
