"""The map server: OGC API - Features collections and the pmcdt stream (``pmcdt serve``).

:func:`create_app` builds the Starlette (ASGI) application from GIS files;
:func:`serve` runs it with uvicorn.
"""

from .app import create_app, serve
from .collections import Collection, load_collections

__all__ = ["Collection", "create_app", "load_collections", "serve"]
