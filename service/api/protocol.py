"""uvicorn's httptools protocol with a request deadline: a complete request within ``timeout_s`` or close.

uvicorn times out only idle keep-alive connections; a client that connects and sends nothing,
or half a header, or a body byte by byte, holds its connection for ever, and a few hundred of
them exhaust ``limit_concurrency`` for everyone.  Here every request (request line, headers and
body) must have arrived ``timeout_s`` after the connection opened or the previous response
ended; otherwise the connection is closed.  The deadline is absolute (not reset by each byte),
so trickling does not extend it; a response that takes long (an event stream) is not affected.

httptools (uvicorn's C parser, ``uvicorn[standard]``) rather than h11: h11 parses and validates
every request and response header in Python, most of the server's CPU time on a small answer.
"""

from __future__ import annotations

import asyncio

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol


class DeadlineHttpToolsProtocol(HttpToolsProtocol):
    timeout_s: float = 10.0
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

    def on_response_complete(self) -> None:
        self._complete = max(0, self._complete - 1)
        super().on_response_complete()
        if self._complete == 0 and not self.transport.is_closing():
            self._arm()  # the next request on this keep-alive connection has its own deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)


def deadline_protocol(timeout_s: float) -> type[DeadlineHttpToolsProtocol]:
    """The protocol class for ``uvicorn.run(http=...)`` with this request deadline."""
    return type("DeadlineHttpToolsProtocol", (DeadlineHttpToolsProtocol,), {"timeout_s": float(timeout_s)})
