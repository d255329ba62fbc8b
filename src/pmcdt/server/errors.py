"""Errors as JSON bodies ``{"code": ..., "description": ...}`` with the right status.

Handlers raise :class:`ApiError`; the app turns it (and Starlette's own HTTP
errors, and any unexpected exception) into a JSON response, so that a request
can never take the server down and a client always gets a machine-readable
reason.
"""

from __future__ import annotations

import logging

from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import JSONResponse

log = logging.getLogger("pmcdt.server")

_CODES = {400: "InvalidParameterValue", 404: "NotFound", 405: "MethodNotAllowed",
          406: "NotAcceptable", 500: "ServerError", 503: "ServiceUnavailable"}


class ApiError(Exception):
    """An error a client caused (or a 5xx we chose), with its status and code.

    Examples
    --------
    >>> e = ApiError(400, "bbox must have 4 numbers")
    >>> e.status, e.code
    (400, 'InvalidParameterValue')
    """

    def __init__(self, status: int, description: str, code: str | None = None,
                 headers: dict[str, str] | None = None):
        super().__init__(description)
        self.status = status
        self.code = code or _CODES.get(status, "Error")
        self.description = description
        self.headers = headers or {}


def error_response(status: int, code: str, description: str,
                   headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"code": code, "description": description}, status_code=status,
                        headers=headers)


async def api_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ApiError)
    return error_response(exc.status, exc.code, exc.description, exc.headers)


async def http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, HTTPException)
    code = _CODES.get(exc.status_code, "Error")
    desc = exc.detail if exc.status_code != 404 else f"no resource at {request.url.path}"
    return error_response(exc.status_code, code, str(desc))


async def server_error(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unexpected error on %s %s", request.method, request.url)
    return error_response(500, "ServerError",
                          f"unexpected server error ({type(exc).__name__}); it has been logged")
