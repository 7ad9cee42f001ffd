"""One place that renders every error as RFC 9457 ``application/problem+json``."""

from __future__ import annotations

import logging
import re

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DBAPIError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.db.engine import database_unavailable
from app.problems import ProblemError
from app.spec import field_path, problem_loc, problem_message

log = logging.getLogger("profcon.api")

PROBLEM_MEDIA_TYPE = "application/problem+json"
UNAVAILABLE_RETRY_AFTER_S = 5
"""``Retry-After`` of a 503 answered because the database cannot be reached [s]."""


class ProblemResponse(JSONResponse):
    """A JSON response with the problem media type."""

    media_type = PROBLEM_MEDIA_TYPE


def problem_response(problem: ProblemError, request: Request | None = None) -> ProblemResponse:
    """Render a :class:`ProblemError`."""
    instance = request.url.path if request is not None else None
    return ProblemResponse(
        problem.document(instance), status_code=problem.status, headers=problem.headers
    )


_TITLES = {
    400: "Bad request",
    401: "Unauthorized",
    403: "Forbidden",
    404: "Not found",
    405: "Method not allowed",
    406: "Not acceptable",
    409: "Conflict",
    412: "Precondition failed",
    413: "Content too large",
    415: "Unsupported media type",
    429: "Too many requests",
    501: "Not implemented",
    503: "Service unavailable",
}


def _allowed_methods(request: Request) -> list[str]:
    """Every method the OpenAPI document lists for this path (Starlette lists one route's)."""
    table = getattr(request.app.state, "allow_table", None)
    if table is None:
        table = []
        for template, item in request.app.openapi().get("paths", {}).items():
            pattern = re.escape(template)
            pattern = re.sub(r"\\\{[^}]+\\\}", "[^/:]+", pattern)
            methods = {m.upper() for m in item if m.lower() in _HTTP_METHODS}
            table.append((re.compile(f"^{pattern}$"), methods))
        request.app.state.allow_table = table
    allowed: set[str] = set()
    for pattern, methods in table:
        if pattern.match(request.url.path):
            allowed |= methods
    return sorted(allowed)


_HTTP_METHODS = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}


def install_handlers(app: FastAPI) -> None:
    """Register the problem handlers on ``app``."""

    @app.exception_handler(ProblemError)
    async def _problem(request: Request, error: ProblemError) -> ProblemResponse:
        return problem_response(error, request)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, error: RequestValidationError) -> ProblemResponse:
        errors = [
            {"field": field_path(problem_loc(e)), "message": problem_message(e)}
            for e in error.errors()
        ]
        detail = "; ".join(f"{e['field']}: {e['message']}" for e in errors[:5])
        problem = ProblemError(
            422, "Validation error", detail, type_="/problems/validation-error", errors=errors
        )
        return problem_response(problem, request)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, error: StarletteHTTPException) -> ProblemResponse:
        status = error.status_code
        title = _TITLES.get(status, "Error")
        detail = str(error.detail) if error.detail else title
        headers = dict(error.headers or {})
        if status == 405:
            headers["Allow"] = ", ".join(_allowed_methods(request))
        problem = ProblemError(
            status, title, detail, type_=f"/problems/http-{status}", headers=headers
        )
        return problem_response(problem, request)

    @app.exception_handler(DBAPIError)
    async def _database(request: Request, error: DBAPIError) -> ProblemResponse:
        if database_unavailable(error):
            return _unavailable(request, error)
        return await _unexpected(request, error)

    @app.exception_handler(PoolTimeoutError)
    async def _pool_timeout(request: Request, error: PoolTimeoutError) -> ProblemResponse:
        return _unavailable(request, error)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, error: Exception) -> ProblemResponse:
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        problem = ProblemError(
            500,
            "Internal server error",
            "the server failed to handle this request; it has been logged",
            type_="/problems/internal-error",
        )
        return problem_response(problem, request)


def _unavailable(request: Request, error: Exception) -> ProblemResponse:
    reason = getattr(error, "orig", None) or error
    log.warning(
        "database unavailable on %s %s: %s: %s",
        request.method,
        request.url.path,
        type(reason).__name__,
        str(reason).strip().splitlines()[0] if str(reason).strip() else "",
    )
    problem = ProblemError(
        503,
        "Service unavailable",
        "the database cannot be reached; retry later (GET /readyz says what is down)",
        type_="/problems/service-unavailable",
        headers={"Retry-After": str(UNAVAILABLE_RETRY_AFTER_S)},
    )
    return problem_response(problem, request)
