"""PNG encoding of camera images and the sha256 references that stand in for them in artifacts.

The encoder needs only numpy and zlib (no imaging library): 8-bit grey, RGB or RGBA, one IDAT
chunk, the PNG "Up" filter on every row (camera images compress ~2× better than unfiltered).
Artifacts never carry image bytes: :func:`redact_images` swaps each base64 payload of a
recorded request for ``{"image_sha256": …, "media_type": …, "bytes": …}``.
"""

from __future__ import annotations

import base64
import hashlib
import struct
import zlib
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from common.contracts.errors import SchemaError
from common.contracts.observation import Observation

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_MEDIA_TYPE = "image/png"
_COLOR_TYPE = {1: 0, 3: 2, 4: 6}  # channels → PNG colour type (grey, RGB, RGBA)
_UP_FILTER = 2


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def check_png_image(image: np.ndarray) -> np.ndarray:
    """``image`` as an array if PNG can encode it (uint8, (H, W), (H, W, 3) or (H, W, 4));
    a SchemaError naming the dtype or shape otherwise."""
    array = np.asarray(image)
    if array.dtype != np.uint8:
        raise SchemaError(f"PNG encoding needs a uint8 image, got {array.dtype.name}")
    channels = 1 if array.ndim == 2 else (array.shape[2] if array.ndim == 3 else 0)
    if channels not in _COLOR_TYPE or 0 in array.shape[:2]:
        raise SchemaError(
            f"PNG encoding needs shape (H, W), (H, W, 3) or (H, W, 4), got {np.shape(image)}"
        )
    return array


def encode_png(image: np.ndarray, *, level: int = 6) -> bytes:
    """Encode an 8-bit image as PNG.

    ``image`` is uint8 of shape (H, W) (grey), (H, W, 3) (RGB) or (H, W, 4) (RGBA), row 0 at
    the top (the camera convention of :class:`~common.contracts.observation.Observation`).
    """
    array = check_png_image(image)
    if array.ndim == 2:
        array = array[:, :, None]
    height, width, channels = array.shape
    rows = np.ascontiguousarray(array).reshape(height, width * channels)
    # "Up" filter: each byte minus the byte above it, modulo 256 (uint8 wraps).
    filtered = np.empty_like(rows)
    filtered[0] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=filtered[1:])
    scanlines = np.empty((height, width * channels + 1), dtype=np.uint8)
    scanlines[:, 0] = _UP_FILTER
    scanlines[:, 1:] = filtered
    header = struct.pack(">IIBBBBB", width, height, 8, _COLOR_TYPE[channels], 0, 0, 0)
    return b"".join(
        (
            PNG_SIGNATURE,
            _chunk(b"IHDR", header),
            _chunk(b"IDAT", zlib.compress(scanlines.tobytes(), level)),
            _chunk(b"IEND", b""),
        )
    )


def png_size(png: bytes) -> tuple[int, int]:
    """(width, height) in pixels from a PNG's header; anything else is a SchemaError."""
    if len(png) < 24 or not png.startswith(PNG_SIGNATURE) or png[12:16] != b"IHDR":
        raise SchemaError(f"not a PNG image ({len(png)} bytes, starts {png[:8]!r})")
    width, height = struct.unpack(">II", png[16:24])
    return int(width), int(height)


def observation_png(observation: Observation) -> bytes:
    """The RGB image of an observation as PNG bytes."""
    return encode_png(observation.rgb)


def sha256_hex(data: bytes) -> str:
    """Hex sha256 of ``data`` (how artifacts refer to images)."""
    return hashlib.sha256(data).hexdigest()


def image_reference(png: bytes) -> dict[str, Any]:
    """What a recorded request holds in place of the image bytes."""
    return {"image_sha256": sha256_hex(png), "media_type": PNG_MEDIA_TYPE, "bytes": len(png)}


def base64_text(png: bytes) -> str:
    """Base64 text of the image bytes (Anthropic image source ``data``)."""
    return base64.b64encode(png).decode("ascii")


def data_url(png: bytes) -> str:
    """``data:image/png;base64,…`` (OpenAI ``image_url``)."""
    return f"data:{PNG_MEDIA_TYPE};base64,{base64_text(png)}"


def image_payloads(images: Iterable[bytes]) -> dict[str, dict[str, Any]]:
    """Every textual form an image takes in a request (base64, data URL) → its reference."""
    payloads: dict[str, dict[str, Any]] = {}
    for png in images:
        reference = image_reference(png)
        payloads[base64_text(png)] = reference
        payloads[data_url(png)] = reference
    return payloads


def redact_images(value: Any, payloads: Mapping[str, dict[str, Any]]) -> Any:
    """A copy of a JSON-like request with every known image payload replaced by its reference.

    Only strings that are exactly one of ``payloads`` (see :func:`image_payloads`) are
    replaced, so prompt text is never touched.
    """
    if isinstance(value, str):
        reference = payloads.get(value)
        return dict(reference) if reference is not None else value
    if isinstance(value, Mapping):
        return {key: redact_images(item, payloads) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [redact_images(item, payloads) for item in value]
    return value
