"""A live server for the tests that need real HTTP: uvicorn in a thread on a free port."""

from __future__ import annotations

import contextlib
import socket
import threading
import time


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running(app, port: int | None = None, **options):
    """Run an ASGI app with uvicorn in a thread, configured as `pmcdt serve` does (options:
    those of `pmcdt.server.guard.server_config`); yield its base URL."""
    import uvicorn

    from pmcdt.server.guard import server_config

    port = port or free_port()
    server = uvicorn.Server(server_config(app, "127.0.0.1", port, log_level="warning",
                                          access_log=False, lifespan="on", **options))
    th = threading.Thread(target=server.run, daemon=True)
    th.start()
    t0 = time.monotonic()
    while not server.started:
        if not th.is_alive() or time.monotonic() - t0 > 60:
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.02)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        th.join(timeout=10)
