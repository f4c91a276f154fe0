"""msgpack codec for the bus: pydantic models in, bytes + encoding out, and back.

Datetimes travel as msgpack timestamps; numpy arrays as typed binary, never as lists:

- an array under :data:`INLINE_ARRAY_MAX_BYTES` inline, as msgpack extension type 1
  (``[dtype, shape, raw bytes]``), decoded to a writable copy;
- a larger one (an image) out of band: extension type 2 (``[dtype, shape, offset]``) in the
  msgpack body, its bytes after the body. Such a payload is framed as

  ``0xC1 | body length (uint32, little-endian) | body | arrays, each at a 16-byte offset``

  (0xC1 is the one byte msgpack never uses, so a framed payload cannot be mistaken for plain
  msgpack), and its arrays decode as read-only views of the payload: encoding copies each
  array's bytes once, decoding not at all. A message without large arrays is plain msgpack.

The encoding string names the schema and its version: ``application/msgpack;gta2.<Name>/<version>``.
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import ValidationError

from common.contracts.base import Model
from common.contracts.errors import PayloadTooLargeError, SchemaError, UnexpectedSchemaError
from common.contracts.registry import model_named, schema_of

MIME = "application/msgpack"
SCHEMA_PREFIX = "gta2."
INLINE_ARRAY_MAX_BYTES = 4096
"""Arrays of fewer bytes travel inside the msgpack body; larger ones after it, uncopied."""
_INLINE_ARRAY_EXT = 1
_OUT_OF_BAND_ARRAY_EXT = 2
_FRAMED = 0xC1
_BODY_LENGTH_BYTES = 4
_ALIGNMENT = 16

M = TypeVar("M", bound=Model)


def _aligned(offset: int) -> int:
    return -(-offset // _ALIGNMENT) * _ALIGNMENT


class _Packer:
    """One payload's packing: the msgpack body and the large arrays that follow it."""

    def __init__(self) -> None:
        self.arrays: list[tuple[int, np.ndarray]] = []  # (offset in the array section, array)
        self.array_bytes = 0  # the array section's length so far

    def default(self, value: Any) -> Any:
        if isinstance(value, np.ndarray):
            array = np.ascontiguousarray(value)
            if array.dtype.hasobject:
                raise SchemaError("object arrays cannot be sent; use a numeric dtype")
            header = [array.dtype.str, list(array.shape)]
            if array.nbytes < INLINE_ARRAY_MAX_BYTES:
                return msgpack.ExtType(_INLINE_ARRAY_EXT, msgpack.packb([*header, array.tobytes()]))
            offset = _aligned(self.array_bytes)
            self.arrays.append((offset, array))
            self.array_bytes = offset + array.nbytes
            return msgpack.ExtType(_OUT_OF_BAND_ARRAY_EXT, msgpack.packb([*header, offset]))
        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, set | frozenset):
            return sorted(value)
        raise SchemaError(f"cannot encode a {type(value).__name__} on the bus")

    def pack(self, value: Any) -> bytes:
        body = msgpack.packb(value, default=self.default, datetime=True)
        if not self.arrays:
            return body
        prefix = bytes([_FRAMED]) + len(body).to_bytes(_BODY_LENGTH_BYTES, "little")
        head = len(prefix) + len(body)
        parts: list[Any] = [prefix, body, bytes(_aligned(head) - head)]
        end = 0
        for offset, array in self.arrays:
            parts += [bytes(offset - end), array.reshape(-1).view(np.uint8)]
            end = offset + array.nbytes
        return b"".join(parts)


class _Unpacker:
    """One payload's unpacking: out-of-band arrays become read-only views of ``payload``."""

    def __init__(self, payload: bytes | memoryview, section: int) -> None:
        self.payload = payload
        self.section = section

    def ext_hook(self, code: int, data: bytes) -> Any:
        if code == _INLINE_ARRAY_EXT:
            dtype, shape, raw = msgpack.unpackb(data, raw=False)
            return np.frombuffer(raw, dtype=_numeric(dtype)).reshape(shape).copy()
        if code == _OUT_OF_BAND_ARRAY_EXT:
            if not self.section:
                raise SchemaError(
                    "an array stored after the body (extension type 2) in a payload that has "
                    "no array section; such payloads start with 0xC1 and the body's length"
                )
            dtype_text, shape, offset = msgpack.unpackb(data, raw=False)
            dtype = _numeric(dtype_text)
            count = math.prod(shape)
            start = self.section + offset
            if offset < 0 or count < 0 or start + count * dtype.itemsize > len(self.payload):
                raise SchemaError("an array's bytes lie outside the payload")
            array = np.frombuffer(self.payload, dtype=dtype, count=count, offset=start)
            array = array.reshape(shape)
            array.flags.writeable = False
            return array
        raise SchemaError(f"unknown msgpack extension type {code}")


def _numeric(dtype_text: Any) -> np.dtype:
    dtype = np.dtype(dtype_text)
    if dtype.hasobject:
        raise SchemaError("object arrays cannot be received; send a numeric dtype")
    return dtype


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
    return _Packer().pack(value)


def encode(message: Model) -> tuple[bytes, str]:
    """Serialise a registered model; returns (payload, encoding)."""
    return pack(message), encoding_for(type(message))


def _body_of(payload: bytes | memoryview) -> tuple[memoryview, int]:
    """The msgpack body of a payload and where its array section starts (0: none)."""
    view = memoryview(payload)
    if not view or view[0] != _FRAMED:
        return view, 0
    start = 1 + _BODY_LENGTH_BYTES
    body_length = int.from_bytes(view[1:start], "little")
    if len(view) < start + body_length:
        raise SchemaError(
            f"payload is not valid msgpack (its body of {body_length} bytes runs past its "
            f"{len(view)} bytes)"
        )
    return view[start : start + body_length], _aligned(start + body_length)


def unpack(payload: bytes | memoryview) -> Any:
    """Decode msgpack bytes into plain Python values (arrays restored as numpy)."""
    try:
        body, section = _body_of(payload)
        return msgpack.unpackb(
            body,
            ext_hook=_Unpacker(payload, section).ext_hook,
            raw=False,
            strict_map_key=False,
            timestamp=3,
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
