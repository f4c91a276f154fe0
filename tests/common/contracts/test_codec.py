"""The codec's array layout: large arrays after the msgpack body, decoded without a copy."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from common.contracts import codec
from common.contracts.errors import SchemaError
from common.contracts.observation import Observation
from tests.support import samples


def _inside(array: np.ndarray, payload: bytes) -> bool:
    start = np.frombuffer(payload, np.uint8).ctypes.data
    return start <= array.ctypes.data and array.ctypes.data + array.nbytes <= start + len(payload)


def test_large_arrays_decode_as_read_only_views_of_the_payload():
    observation = samples.observation_sample(120, 160)
    payload, encoding = codec.encode(observation)
    assert payload[0] == 0xC1  # framed: the images follow the body
    decoded = codec.decode(payload, encoding, Observation)
    for name in ("rgb", "depth_m", "segmentation"):
        array = getattr(decoded, name)
        assert np.array_equal(array, getattr(observation, name))
        assert _inside(array, payload), f"{name} was copied out of the payload"
        assert array.ctypes.data % 16 == np.frombuffer(payload, np.uint8).ctypes.data % 16
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0


def test_small_arrays_stay_inline_and_writable():
    joints = np.linspace(0.0, 1.0, 7)
    payload = codec.pack_value({"q": joints})
    assert payload[0] != 0xC1  # plain msgpack, readable by any msgpack peer
    decoded = codec.unpack(payload)["q"]
    assert np.array_equal(decoded, joints)
    decoded[0] = 1.0  # a copy of its own


def test_strided_and_byte_swapped_arrays_keep_their_values():
    base = np.arange(64 * 64, dtype=">f8").reshape(64, 64)
    values = {"transposed": base.T, "every_other": base[::2, ::2], "scalar": np.float64(2.5)}
    decoded = codec.unpack(codec.pack_value(values))
    assert np.array_equal(decoded["transposed"], base.T)
    assert np.array_equal(decoded["every_other"], base[::2, ::2])
    assert decoded["transposed"].dtype == np.dtype(">f8")
    assert decoded["scalar"] == 2.5


def test_payloads_written_before_the_layout_still_decode():
    # stored artifacts of earlier versions carry every array inline (extension type 1)
    image = np.arange(200 * 100, dtype=np.float32).reshape(200, 100)
    header = [image.dtype.str, list(image.shape)]
    inline = msgpack.ExtType(1, msgpack.packb([*header, image.tobytes()]))
    decoded = codec.unpack(msgpack.packb({"depth": inline}))
    assert np.array_equal(decoded["depth"], image)


def _framed(body: dict, arrays: bytes = b"") -> bytes:
    packed = msgpack.packb(body)
    head = bytes([0xC1]) + len(packed).to_bytes(4, "little") + packed
    return head + bytes(-len(head) % 16) + arrays


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        (bytes([0xC1]) + (1000).to_bytes(4, "little") + b"\x80", "runs past"),
        (
            _framed({"a": msgpack.ExtType(2, msgpack.packb(["<f4", [1000, 1000], 0]))}, bytes(64)),
            "outside the payload",
        ),
        (
            _framed({"a": msgpack.ExtType(2, msgpack.packb(["<f4", [4], -16]))}, bytes(64)),
            "outside the payload",
        ),
        (
            _framed({"a": msgpack.ExtType(2, msgpack.packb(["|O", [2], 0]))}, bytes(64)),
            "object arrays",
        ),
        (
            msgpack.packb({"a": msgpack.ExtType(2, msgpack.packb(["<f4", [4], 0]))}),
            "no array section",
        ),
        (msgpack.packb({"a": msgpack.ExtType(9, b"")}), "unknown msgpack extension type 9"),
    ],
    ids=["body past end", "array past end", "negative offset", "object dtype", "unframed", "ext 9"],
)
def test_malformed_frames_are_schema_errors_that_say_what_is_wrong(payload, message):
    with pytest.raises(SchemaError, match=message):
        codec.unpack(payload)
