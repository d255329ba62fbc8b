"""The HTTP connection's own limits: a deadline for each request's head (slowloris).

uvicorn closes idle keep-alive connections, but a client that sends one header byte at a time,
or garbage without a line end, holds its connection (and a file descriptor) for as long as it
likes.  `GuardedH11Protocol` gives every request head `header_timeout` seconds from its first
byte, then answers 408 and closes; `server_config` puts it, a cap on concurrent connections and
the keep-alive timeout into one uvicorn configuration.
"""

from __future__ import annotations

import asyncio
from typing import Any

from uvicorn.protocols.http.h11_impl import H11Protocol

#: Seconds a client has to send a request's whole head (request line and headers).
HEADER_TIMEOUT = 10.0
#: Connections and requests in progress beyond which uvicorn answers 503 at once.
LIMIT_CONCURRENCY = 1000

_BODY = b'{"code":"RequestTimeout","description":"the request head took too long to arrive"}'
_TIMED_OUT = (b"HTTP/1.1 408 Request Timeout\r\ncontent-type: application/json\r\n"
              b"connection: close\r\ncontent-length: %d\r\n\r\n" % len(_BODY) + _BODY)


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with a deadline for each request head."""

    header_timeout = HEADER_TIMEOUT

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        self._head_timer: asyncio.TimerHandle | None = None
        self._in_head, self._tail = True, b""
        super().connection_made(transport)

    def data_received(self, data: bytes) -> None:
        if self._in_head:
            if self._head_timer is None:
                self._head_timer = self.loop.call_later(self.header_timeout, self._head_late)
            seen = self._tail + data
            if b"\r\n\r\n" in seen:
                self._end_head()
            else:
                self._tail = seen[-3:]
        super().data_received(data)

    def _end_head(self) -> None:
        self._in_head, self._tail = False, b""
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None

    def _head_late(self) -> None:
        self._head_timer = None
        if self._in_head and not self.transport.is_closing():
            self.transport.write(_TIMED_OUT)
            self.transport.close()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        self._in_head, self._tail = True, b""  # the next request's head

    def connection_lost(self, exc: Exception | None) -> None:
        self._end_head()
        super().connection_lost(exc)


def server_config(app: Any, host: str, port: int, header_timeout: float = HEADER_TIMEOUT,
                  **options: Any):
    """A uvicorn configuration with the guarded protocol (`header_timeout` seconds per request
    head), at most `LIMIT_CONCURRENCY` connections, idle keep-alive connections closed after
    5 s; `options` go to ``uvicorn.Config``."""
    import uvicorn

    protocol = type("Guarded", (GuardedH11Protocol,), {"header_timeout": header_timeout})
    options = {"limit_concurrency": LIMIT_CONCURRENCY, "timeout_keep_alive": 5, **options}
    return uvicorn.Config(app, host=host, port=port, http=protocol, **options)
