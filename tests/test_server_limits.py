"""The server under hostile or heavy use: out-of-range parameters, conditional requests,
slow clients (slowloris), a full encode queue, and encodes in worker processes."""

from __future__ import annotations

import asyncio
import socket
import time

import httpx
import pytest
from live import running

from pmcdt.cli import demo_map_path

CID = "gm_features"


@pytest.fixture(scope="module")
def app():
    from pmcdt.server import create_app

    return create_app([demo_map_path()], precompute=False)


@pytest.fixture(scope="module")
def live(app):
    with running(app, header_timeout=0.5) as url:
        yield url


@pytest.fixture(scope="module")
def http(live):
    with httpx.Client(base_url=live, timeout=60) as c:
        yield c


@pytest.mark.parametrize("path, bbox", [
    (f"/collections/{CID}/map", "-1e308,30,1e308,40"),
    (f"/collections/{CID}/items", "1e308,30,1e308,40"),
    (f"/collections/{CID}/items", "-181,30,0,40"),
])
def test_bbox_outside_the_crs_range_is_400(http, path, bbox):
    r = http.get(path, params={"bbox": bbox})
    assert r.status_code == 400, r.text
    assert r.json()["code"] == "InvalidParameterValue" and "longitudes" in r.json()["description"]


@pytest.mark.parametrize("name", ["limit", "offset"])
def test_limit_and_offset_of_5000_digits_are_400(http, name):
    r = http.get(f"/collections/{CID}/items", params={name: "9" * 5000})
    assert r.status_code == 400, r.text
    assert "too large" in r.json()["description"] and len(r.json()["description"]) < 200


@pytest.mark.parametrize("path", ["/collections", f"/collections/{CID}/items",
                                  f"/collections/{CID}/map?bbox=5,52,5.2,52.2"])
def test_if_none_match_star_is_304(http, path):
    r = http.get(path)
    assert r.status_code == 200 and r.headers["etag"]
    r2 = http.get(path, headers={"If-None-Match": "*"})
    assert r2.status_code == 304 and r2.content == b""
    r3 = http.get(path, headers={"If-None-Match": r.headers["etag"]})
    assert r3.status_code == 304 and r3.headers["etag"] == r.headers["etag"]
    assert http.get(path, headers={"If-None-Match": '"other"'}).status_code == 200


def _closed_within(sock: socket.socket, seconds: float) -> bytes:
    """What the server sent before closing, or fail if it kept the connection open."""
    sock.settimeout(seconds)
    got = b""
    try:
        while chunk := sock.recv(4096):
            got += chunk
    except TimeoutError:
        pytest.fail(f"the connection is still open after {seconds} s (got {got[:80]!r})")
    return got


@pytest.mark.parametrize("start", [b"GET / HTTP/1.1\r\nHost: x\r\n", b"\x00\xff garbage"])
def test_slowloris_connection_is_closed_after_the_header_timeout(live, http, start):
    host, port = live.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port))) as s:
        s.sendall(start)
        t0 = time.monotonic()
        try:
            for _ in range(20):  # one byte every 0.1 s, never a blank line
                s.sendall(b"X")
                time.sleep(0.1)
        except OSError:
            pass  # closed on us: what we want
        got = _closed_within(s, 5)
        assert time.monotonic() - t0 < 5
    assert got == b"" or got.startswith((b"HTTP/1.1 408", b"HTTP/1.1 400")), got[:80]
    assert http.get("/conformance").status_code == 200  # the server itself is fine


def test_a_full_encode_queue_answers_503_with_retry_after(app, live):
    maps = app.state.maps
    maps.max_builds, maps.max_queue, maps._slots = 1, 0, None

    async def burst():
        async with httpx.AsyncClient(base_url=live, timeout=120) as c:
            boxes = [f"{4 + k / 10},{51 + k / 20},{5 + k / 10},{52 + k / 20}" for k in range(6)]
            return await asyncio.gather(*(c.get(f"/collections/{CID}/map", params={"bbox": b})
                                          for b in boxes))

    try:
        answers = asyncio.run(burst())
    finally:
        maps.max_builds, maps.max_queue, maps._slots = 2, 8, None
    codes = [r.status_code for r in answers]
    assert 503 in codes and any(c in (200, 204) for c in codes), codes
    busy = next(r for r in answers if r.status_code == 503)
    assert int(busy.headers["retry-after"]) > 0
    assert busy.json()["code"] == "ServiceUnavailable"


def test_encodes_in_worker_processes_give_the_same_stream(http):
    from pmcdt.server import create_app

    bbox = {"bbox": "5.5,52,6,52.5"}
    want = http.get(f"/collections/{CID}/map", params=bbox)
    assert want.status_code == 200
    pooled = create_app([demo_map_path()], precompute=False, workers=1)
    with running(pooled) as url, httpx.Client(base_url=url, timeout=120) as c:
        got = c.get(f"/collections/{CID}/map", params=bbox)
        assert got.status_code == 200 and got.content == want.content
        assert pooled.state.maps.executor is not None
        # The event loop answers cheap requests while a worker encodes.
        assert c.get("/collections").status_code == 200
