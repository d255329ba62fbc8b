"""The map viewer: an HTML page at ``/`` for browsers and its files at ``/static``.

The page (``static/index.html``, ``viewer.js``, ``viewer.css``) lists the
collections, asks ``/collections/{id}/map?bbox=...`` for the current view,
decodes the pmcdt stream in the browser with the ES-module decoder
(``static/pmcdt.js``, its ``src/`` modules and the vendored
``robust-predicates``) and draws it on a canvas.

The files are ``web/``: the build installs them into the package (CMakeLists.txt),
so an installed package serves the viewer without node; a source checkout or an
editable install serves ``web/`` itself.
API clients keep the JSON landing page: the page is only the answer for
clients that prefer ``text/html`` (or ask ``f=html``), through the server's
landing-page hook: :func:`viewer_options`.
"""

from __future__ import annotations

import mimetypes
from pathlib import Path
from typing import Any

from starlette.requests import Request
from starlette.responses import Response

#: The directory served at ``/static``: the installed copy, else the source tree's web/.
_INSTALLED = Path(__file__).resolve().parent / "static"
STATIC_DIR = _INSTALLED if _INSTALLED.is_dir() else Path(__file__).resolve().parents[3] / "web"

# Browsers run a module script only when it comes with a JavaScript media
# type; the system's MIME table (which Starlette's static files consult) may
# lack ``.js`` or map it to something else, so register the standard one.
mimetypes.add_type("text/javascript", ".js")


def viewer_page(request: Request) -> Response:
    """The viewer's HTML page (the landing-page hook for ``Accept: text/html``).

    Its links are relative (``static/viewer.js``), so the page works under any
    mount prefix. ``no-cache`` makes browsers revalidate it after an upgrade.
    """
    html = (STATIC_DIR / "index.html").read_bytes()
    return Response(html, media_type="text/html; charset=utf-8",
                    headers={"Cache-Control": "no-cache", "Vary": "Accept"})


def viewer_options() -> dict[str, Any]:
    """The :func:`pmcdt.server.create_app` options that add the viewer.

    ``landing_html`` answers ``/`` with :func:`viewer_page` for browsers
    (``Accept: text/html`` or ``f=html``; API clients keep the JSON landing
    page), ``static_dir`` serves :data:`STATIC_DIR` at ``/static``.
    :func:`pmcdt.server.serve` (``pmcdt serve``, ``pmcdt demo``) uses them.

    Returns
    -------
    dict
        ``{"landing_html": viewer_page, "static_dir": STATIC_DIR}``

    Examples
    --------
    >>> from starlette.testclient import TestClient
    >>> from pmcdt.cli import demo_map_path
    >>> from pmcdt.server import create_app
    >>> app = create_app([demo_map_path()], precompute=False, **viewer_options())
    >>> with TestClient(app) as client:
    ...     page = client.get("/", headers={"Accept": "text/html"})
    ...     api = client.get("/", headers={"Accept": "application/json"})
    ...     js = client.get("/static/pmcdt.js")
    >>> page.headers["content-type"], api.headers["content-type"]
    ('text/html; charset=utf-8', 'application/json')
    >>> js.headers["content-type"]
    'text/javascript; charset=utf-8'
    """
    return {"landing_html": viewer_page, "static_dir": STATIC_DIR}
