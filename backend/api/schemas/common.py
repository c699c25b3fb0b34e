"""Shared pieces of the schemas: strict request bodies, finite vectors, pages."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = Annotated[list[Finite], Field(min_length=3, max_length=3, description="x, y, z (m)")]
Quat = Annotated[
    list[Finite], Field(min_length=4, max_length=4, description="unit quaternion w, x, y, z")
]
Delta6 = Annotated[
    list[Finite],
    Field(min_length=6, max_length=6, description="tool-frame dx, dy, dz (m), rx, ry, rz (rad)"),
]
Joints7 = Annotated[list[Finite], Field(min_length=7, max_length=7, description="rad")]
Label = Annotated[str, Field(min_length=1, max_length=64)]
RowId = Annotated[int, Field(ge=1, le=2**62, description="a row id")]
Seed = Annotated[int, Field(ge=0, le=2**31 - 1)]
Text = Annotated[str, Field(max_length=10_000)]
Reason = Annotated[str, Field(min_length=1, max_length=500)]


class RequestBody(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid")


class Message(BaseModel):
    detail: str
    error: str | None = None
