"""The map server: OGC API - Features collections and the pmcdt stream (``pmcdt serve``).

:func:`create_app` builds the Starlette (ASGI) application from GIS files;
:func:`serve` runs it with uvicorn.
"""

from ..extras import need

need("starlette", "server", "pmcdt.server")
need("uvicorn", "server", "pmcdt.server")

from .app import create_app, serve  # noqa: E402
from .collections import Collection, load_collections  # noqa: E402

__all__ = ["Collection", "create_app", "load_collections", "serve"]
