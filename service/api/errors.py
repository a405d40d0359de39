"""Error responses of the REST API: every bad input a 4xx naming the field, never a bare 500.

* pydantic validation errors → 422, ``detail`` as FastAPI gives it plus a one-line
  ``message`` such as ``"body.budget: Input should be less than or equal to 100000"``;
* the bad-input family (:class:`~mcas.errors.McatuneError`: ``StudyConfigError``, ``make_params``,
  ``RatingError``, ``TrackCSVError`` ...) → 422 in the same shape, the field read from ``.field``
  (``body`` when the error names none); no other exception is ever taken for bad input;
* unknown study → 404; a body over the limit → 413 (:class:`BodySizeLimit`, pure ASGI);
* anything else → 500 ``internal error`` with an id, logged with its traceback.
"""

from __future__ import annotations

import json
import logging
import uuid
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from mcas.errors import FieldError, McatuneError
from service.encoding import jsonable
from studies.config import field_errors

log = logging.getLogger("mcatune.api")


class InputProblem(FieldError):
    """A bad input found by a route (not by pydantic), with its HTTP status (422, or 413 for a size)."""

    def __init__(self, field: str, message: str, status_code: int = 422) -> None:
        super().__init__(field, message)
        self.status_code = status_code


def problem(status: int, detail: Any, message: str, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"detail": jsonable(detail), "message": message}, status_code=status,
                        headers=headers)


def field_error_response(exc: McatuneError) -> JSONResponse:
    """A 4xx naming the field the error carries (``body`` when it names none)."""
    name = exc.field or "body"
    msg = f"{name}: {exc.message}"
    status = getattr(exc, "status_code", 422)
    return problem(status, [{"loc": ["body", *name.split(".")], "msg": msg, "type": "value_error"}], msg)


def json_error_message(doc: str | bytes, pos: int, what: str) -> str:
    """``body: not valid JSON at line 2, column 5 (character 13): Expecting value`` for a body that
    does not parse (FastAPI reports only the character offset)."""
    text = doc.decode("utf-8", "replace") if isinstance(doc, bytes) else str(doc)
    line = text.count("\n", 0, pos) + 1
    column = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return f"body: not valid JSON at line {line}, column {column} (character {pos}): {what}"


def _validation_message(exc: RequestValidationError) -> str:
    """``body.budget: Input should be ...`` of the first field (union members left out of the path)."""
    first = exc.errors()[0] if exc.errors() else {}
    if first.get("type") == "json_invalid" and isinstance(exc.body, (str, bytes)):
        return json_error_message(exc.body, int(first["loc"][-1]), (first.get("ctx") or {}).get("error", ""))
    errors = field_errors(exc)
    if not errors:
        return "body: invalid"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{errors[0]}{more}"


BODY_PARSE_ERROR = "There was an error parsing the body"
"""FastAPI's 400 detail for a body it cannot decode (e.g. not UTF-8); reworded to name the body."""


HTTP_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def allowed_methods(request: Request) -> list[str]:
    """Every method some route answers on this path (Starlette lists only the first route's in
    ``Allow``; asking each route, included routers too, whether it fully matches each method)."""
    return [method for method in HTTP_METHODS
            if any(route.matches({**request.scope, "method": method})[0] == Match.FULL
                   for route in request.app.routes)]


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [{k: v for k, v in e.items() if k in ("loc", "msg", "type")} for e in exc.errors()]
        return problem(422, errors, _validation_message(exc))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail if isinstance(exc.detail, str) else json.dumps(jsonable(exc.detail))
        headers = dict(getattr(exc, "headers", None) or {})
        if exc.status_code == 400 and detail == BODY_PARSE_ERROR:
            detail = "body: cannot be parsed (expected a UTF-8 JSON document)"
        if exc.status_code == 405:
            headers["Allow"] = ", ".join(allowed_methods(request))
        return problem(exc.status_code, detail, detail, headers=headers or None)

    @app.exception_handler(McatuneError)
    async def _bad_input(_request: Request, exc: McatuneError) -> JSONResponse:
        return field_error_response(exc)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        error_id = uuid.uuid4().hex[:12]
        log.exception("internal error %s on %s %s", error_id, request.method, request.url.path, exc_info=exc)
        message = f"internal error (id {error_id}; see the server log)"
        return JSONResponse({"detail": "internal error", "error_id": error_id, "message": message},
                            status_code=500)


class BodyTooLarge(Exception):
    pass


class BodySizeLimit:
    """Pure ASGI middleware: 413 for a request body over ``max_bytes`` (Content-Length or streamed)."""

    def __init__(self, app, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def _reject(self, send, status: int, message: str) -> None:
        body = json.dumps({"detail": message, "message": message}).encode()
        await send({"type": "http.response.start", "status": status,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode()), (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.max_bytes
        for name, value in scope.get("headers", ()):
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    await self._reject(send, 400, "Content-Length: not an integer")
                    return
                if declared > limit:
                    await self._reject(send, 413, f"body: {declared} bytes exceed the limit of {limit} bytes")
                    return
        received = 0
        state = {"over": False, "started": False}

        async def limited_receive():
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    state["over"] = True
                    raise BodyTooLarge
            return message

        async def guarded_send(message) -> None:
            if state["over"]:
                return  # the app's error response is replaced by the 413 below
            state["started"] = True
            await send(message)

        try:
            await self.app(scope, limited_receive, guarded_send)
        except Exception:
            if not state["over"]:
                raise  # BodyTooLarge, or what the app made of it, ends here; anything else goes on
        if state["over"] and not state["started"]:
            await self._reject(send, 413, f"body: more than {limit} bytes (the limit)")
