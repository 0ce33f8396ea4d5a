"""Shared state for the routers, reached through FastAPI dependencies."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException, Request

from app.live.runtime import Runtime


def get_runtime(request: Request) -> Runtime:
    return request.app.state.runtime


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]


def field_error(field: str, message: str, status: int = 422) -> HTTPException:
    """422 in FastAPI's own shape, naming the field."""
    return HTTPException(
        status, detail=[{"loc": ["body", field], "msg": message, "type": "value_error"}]
    )


def config_error(exc: ValueError) -> HTTPException:
    """CraneConfig errors read 'field: message'."""
    text = str(exc)
    field, sep, msg = text.partition(": ")
    if not sep or " " in field:
        return field_error("config", text)
    return field_error(field, msg)
