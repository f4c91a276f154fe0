"""PNG encoding (decoded back with Pillow, an independent decoder) and image redaction."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from common.contracts.errors import SchemaError
from common.lib.providers.base import ImagePart
from common.lib.providers.images import (
    base64_text,
    data_url,
    encode_png,
    image_payloads,
    observation_png,
    png_size,
    redact_images,
    sha256_hex,
)
from tests.support.samples import observation_sample


def decode(png: bytes) -> np.ndarray:
    with Image.open(io.BytesIO(png)) as image:
        return np.asarray(image)


@pytest.mark.parametrize("shape", [(5, 7), (5, 7, 3), (6, 4, 4), (1, 1, 3), (480, 640, 3)])
def test_png_round_trips_through_an_independent_decoder(shape):
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, shape, dtype=np.uint8)
    png = encode_png(image)
    assert np.array_equal(decode(png), image)
    assert png_size(png) == (shape[1], shape[0])


def test_smooth_images_compress_well():
    ramp = np.tile(np.arange(640, dtype=np.uint16) % 256, (480, 1)).astype(np.uint8)
    image = np.stack([ramp, ramp.T[:480, :480].repeat(2, axis=1)[:, :640], ramp], axis=-1)
    png = encode_png(image)
    assert np.array_equal(decode(png), image)
    assert len(png) < image.nbytes / 20


def test_observation_rgb_is_encoded():
    observation = observation_sample()
    assert np.array_equal(decode(observation_png(observation)), observation.rgb)


@pytest.mark.parametrize(
    "image, problem",
    [
        (np.zeros((4, 4, 3), dtype=np.float32), "uint8"),
        (np.zeros((4, 4, 2), dtype=np.uint8), "shape"),
        (np.zeros((0, 4, 3), dtype=np.uint8), "shape"),
        (np.zeros((2, 2, 2, 3), dtype=np.uint8), "shape"),
    ],
)
def test_bad_images_are_refused_naming_the_problem(image, problem):
    with pytest.raises(SchemaError, match=problem):
        encode_png(image)


def test_png_size_refuses_other_bytes():
    with pytest.raises(SchemaError, match="not a PNG"):
        png_size(b"GIF89a" + bytes(30))


def test_redaction_replaces_exactly_the_image_payloads():
    png = encode_png(np.full((3, 3, 3), 200, dtype=np.uint8))
    body = {
        "messages": [
            {"content": [{"source": {"data": base64_text(png)}}, {"text": "a ball"}]},
            {"content": [{"image_url": {"url": data_url(png)}}]},
        ],
        "count": 3,
    }
    redacted = redact_images(body, image_payloads([png]))
    reference = {"image_sha256": sha256_hex(png), "media_type": "image/png", "bytes": len(png)}
    assert redacted["messages"][0]["content"][0]["source"]["data"] == reference
    assert redacted["messages"][0]["content"][1] == {"text": "a ball"}
    assert redacted["messages"][1]["content"][0]["image_url"]["url"] == reference
    assert redacted["count"] == 3
    assert body["messages"][0]["content"][0]["source"]["data"] == base64_text(png)  # untouched


def test_an_image_part_made_of_pixels_encodes_only_when_its_bytes_are_asked_for():
    rgb = observation_sample().rgb
    part = ImagePart(rgb)
    assert part.size == (rgb.shape[1], rgb.shape[0])
    assert "png" not in part.__dict__  # nothing encoded yet: the heuristic never asks
    assert part.png == encode_png(rgb) and np.array_equal(decode(part.png), rgb)
    assert part.png is part.png  # encoded once
    assert ImagePart(part.png).size == part.size and ImagePart(part.png).sha256 == part.sha256


@pytest.mark.parametrize(
    ("pixels", "message"),
    [(np.zeros((4, 4, 3), np.float32), "uint8"), (np.zeros((4, 4, 2), np.uint8), "shape")],
)
def test_an_image_part_of_pixels_png_cannot_hold_is_refused_at_once(pixels, message):
    with pytest.raises(SchemaError, match=message):
        ImagePart(pixels)
