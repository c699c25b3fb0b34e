"""HTTP bodies derived from the workflows' request dataclasses, so a default exists once.

:func:`request_model` turns a frozen request dataclass (see
:mod:`backend.workflows.requests`, :mod:`models.request`) into a strict pydantic model:
the same field names, types (a ``tuple[X, ...]`` is a JSON list) and defaults, the help
text as the description. Validating a body checks the JSON types first (422 on a wrong
type, no coercion, unknown fields refused), then builds the request, whose own checks
give the 422's message; :meth:`to_request` returns it.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from pathlib import Path
from typing import Any, get_args, get_origin

from pydantic import Field, PrivateAttr, create_model, model_validator

from backend.api.schemas.common import RequestBody


class RequestModel(RequestBody):
    """Base of the derived bodies; ``request_cls`` is the dataclass it builds."""

    request_cls: typing.ClassVar[type]
    _request: Any = PrivateAttr(None)

    @model_validator(mode="after")
    def _build(self) -> RequestModel:
        values = {}
        for f in dataclasses.fields(self.request_cls):
            if f.name in type(self).model_fields:
                value = getattr(self, f.name)
                values[f.name] = tuple(value) if isinstance(value, list) else value
        self._request = self.request_cls(**values)  # ConfigError (a ValueError): a 422
        return self

    def to_request(self) -> Any:
        return self._request


def _json_type(tp: Any) -> Any:
    """The JSON-side type of a field: tuples are lists, paths are strings."""
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return typing.Union[tuple(_json_type(a) for a in get_args(tp))]  # noqa: UP007
    if origin is tuple:
        inner = next(a for a in get_args(tp) if a is not Ellipsis)
        return list[inner]  # type: ignore[valid-type]
    if tp is Path:
        return str
    return tp


def _json_default(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def http_fields(cls: type) -> list[dataclasses.Field]:
    """The fields of request ``cls`` a body offers (metadata ``http=False`` leaves one out)."""
    return [
        f for f in dataclasses.fields(cls) if f.init and f.metadata.get("http", True) is not False
    ]


@functools.cache
def request_model(cls: Any) -> type[RequestModel]:
    """The strict pydantic body of request dataclass ``cls`` (cached per class)."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in http_fields(cls):
        if f.default is not dataclasses.MISSING:
            default: Any = _json_default(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            default = _json_default(f.default_factory())
        else:
            default = ...
        fields[f.name] = (
            _json_type(hints[f.name]),
            Field(default, description=f.metadata.get("help")),
        )
    model = create_model(
        cls.__name__ + "Body",
        __base__=RequestModel,
        __doc__=cls.__doc__,
        **fields,
    )
    model.request_cls = cls
    return model
