"""msgpack codec for the bus: pydantic models in, bytes + encoding out, and back.

numpy arrays travel as typed binary (msgpack extension type 1: dtype, shape, raw bytes),
never as lists; datetimes as msgpack timestamps. The encoding string names the schema and
its version: ``application/msgpack;gta2.<Name>/<version>``.
"""

from __future__ import annotations

from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import ValidationError

from common.contracts.base import Model
from common.contracts.errors import PayloadTooLargeError, SchemaError, UnexpectedSchemaError
from common.contracts.registry import model_named, schema_of

MIME = "application/msgpack"
SCHEMA_PREFIX = "gta2."
_NDARRAY_EXT = 1

M = TypeVar("M", bound=Model)


def _default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        if array.dtype.hasobject:
            raise SchemaError("object arrays cannot be sent; use a numeric dtype")
        return msgpack.ExtType(
            _NDARRAY_EXT,
            msgpack.packb([array.dtype.str, list(array.shape), array.tobytes()]),
        )
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, set | frozenset):
        return sorted(value)
    raise SchemaError(f"cannot encode a {type(value).__name__} on the bus")


def _ext_hook(code: int, data: bytes) -> Any:
    if code != _NDARRAY_EXT:
        raise SchemaError(f"unknown msgpack extension type {code}")
    dtype, shape, raw = msgpack.unpackb(data, raw=False)
    return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape).copy()


def encoding_for(model: type[Model]) -> str:
    """The encoding string of a model's schema."""
    name, version = schema_of(model)
    return f"{MIME};{SCHEMA_PREFIX}{name}/{version}"


def parse_encoding(encoding: str) -> tuple[str, int]:
    """``application/msgpack;gta2.Name/1`` → ``("Name", 1)``; anything else is a SchemaError."""
    mime, _, schema = str(encoding).partition(";")
    if mime != MIME or not schema.startswith(SCHEMA_PREFIX) or "/" not in schema:
        raise SchemaError(
            f"unsupported encoding {encoding!r}; gta2 peers send "
            f"'{MIME};{SCHEMA_PREFIX}<Schema>/<version>'"
        )
    name, _, version = schema[len(SCHEMA_PREFIX) :].rpartition("/")
    try:
        return name, int(version)
    except ValueError:
        raise SchemaError(f"schema version in {encoding!r} is not an integer") from None


def pack(message: Model) -> bytes:
    """Serialise any model to msgpack (no schema check; for storage of nested models)."""
    return pack_value(message.model_dump(mode="python"))


def pack_value(value: Any) -> bytes:
    """Plain values (dicts, lists, numbers, text, numpy arrays, datetimes) as msgpack, the
    inverse of :func:`unpack`."""
    return msgpack.packb(value, default=_default, datetime=True)


def encode(message: Model) -> tuple[bytes, str]:
    """Serialise a registered model; returns (payload, encoding)."""
    return pack(message), encoding_for(type(message))


def unpack(payload: bytes) -> Any:
    """Decode msgpack bytes into plain Python values (arrays restored as numpy)."""
    try:
        return msgpack.unpackb(
            payload, ext_hook=_ext_hook, raw=False, strict_map_key=False, timestamp=3
        )
    except SchemaError:
        raise
    except Exception as exc:
        raise SchemaError(f"payload is not valid msgpack ({type(exc).__name__}: {exc})") from exc


def decode(
    payload: bytes,
    encoding: str,
    expected: type[M] | tuple[type[Model], ...] | None = None,
    max_bytes: int | None = None,
) -> M:
    """Check size, encoding and schema, then validate the payload into its model.

    ``expected`` limits which schemas are acceptable; a mismatch names both.
    """
    if max_bytes is not None and len(payload) > max_bytes:
        raise PayloadTooLargeError(
            f"payload of {len(payload)} bytes exceeds the limit of {max_bytes} bytes",
            hint="raise bus.max_payload_bytes in the settings, or send less",
        )
    name, version = parse_encoding(encoding)
    model = model_named(name, version)
    if expected is not None:
        allowed = expected if isinstance(expected, tuple) else (expected,)
        if model not in allowed:
            wanted = ", ".join(m.__name__ for m in allowed)
            raise UnexpectedSchemaError(f"expected a {wanted} payload, got {name}")
    try:
        return model.model_validate(unpack(payload))  # type: ignore[return-value]
    except ValidationError as exc:
        raise SchemaError(f"invalid {name} payload: {exc}") from exc
