"""The VLM pointing backend through the real provider SDKs against a local HTTP server.

The server answers pixels (the projections of the simulator's true keypoints, read by the
test only); the backend lifts them to 3D with the mask-aware depth median. Pixels off the
object's mask are snapped within the snap radius and rejected beyond it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from common.contracts.artifact import Artifact, Feedback, Provenance, utc_now
from common.contracts.errors import GroundingError
from common.lib.perception.pointcloud import SceneCloud, project
from common.lib.providers.heuristic import HeuristicProvider
from common.lib.providers.images import png_size
from common.lib.providers.replay import ArtifactCallSource, ReplayProvider
from common.runtime.settings import GroundingSettings
from services.grounding.marks import draw_marks
from services.grounding.pointing import PointingAnswer, heuristic_pointing, lift
from services.grounding.vision import VisionModule
from tests.services.grounding.helpers import skill_for

SETTINGS = GroundingSettings(backend="vlm")


@pytest.fixture(scope="module")
def letters(renders):
    rendered = renders.get("fix_typo", 0)
    names = sorted(n for n in rendered.keypoints if n.endswith("_top_center"))
    return rendered, names


def pixels_of(rendered, names):
    uv = project(rendered.observation, np.array([rendered.keypoints[n] for n in names]))
    return {n: (float(u), float(v)) for n, (u, v) in zip(names, uv, strict=True)}


def answer(pixels):
    return {"points": [{"name": n, "u": u, "v": v} for n, (u, v) in pixels.items()]}


def off_mask_pixel(rendered, name, label, gap_px):
    """A pixel ``gap_px`` beyond the object's mask, straight right of the keypoint."""
    mask = rendered.observation.segmentation == next(
        sid for sid, lb in rendered.observation.labels.items() if lb == label
    )
    u, v = (round(c) for c in pixels_of(rendered, [name])[name])
    while mask[v, u]:
        u += 1
    return (float(u - 1 + gap_px), float(v))


def module(dialect, api):
    provider = dialect.provider("pointing", dialect.settings(api))
    return VisionModule(SETTINGS, provider)


def test_lifted_pixels_land_on_the_true_points(dialect, api, letters):
    rendered, names = letters
    api.enqueue(dialect.answer(answer(pixels_of(rendered, names)), "PointingAnswer"))
    vision = module(dialect, api)
    with vision.provider:
        result = vision.ground(skill_for(names), rendered.observation)
    for name in names:
        grounded = result.grounding.keypoints[name]
        error = np.linalg.norm(np.array(grounded.position) - rendered.keypoints[name])
        assert error < 0.015, f"{name}: {error * 100:.2f} cm"
        assert grounded.evidence.method == "vlm_pointing"
        assert grounded.evidence.pixel == pytest.approx(pixels_of(rendered, [name])[name])
        assert grounded.evidence.n_points > 0 and "median" in grounded.evidence.note
    assert result.provider == dialect.name and len(result.calls) == 1
    (received,) = api.received
    (user,) = dialect.turns(received.body)
    (png,) = dialect.images(user)
    assert png_size(png) == (640, 480)
    text = "\n".join(dialect.texts(user))
    assert all(name in text for name in names)
    assert "Numbered marks" in text
    assert dialect.schema(received.body) == PointingAnswer.model_json_schema()


def test_a_pixel_just_off_the_mask_is_snapped_onto_the_object(dialect, api, letters):
    rendered, names = letters
    name = names[0]
    label = "letter block " + name.split("_")[2].upper()
    pixels = pixels_of(rendered, names)
    pixels[name] = off_mask_pixel(rendered, name, label, gap_px=6)
    api.enqueue(dialect.answer(answer(pixels), "PointingAnswer"))
    result = module(dialect, api).ground(skill_for(names), rendered.observation)
    grounded = result.grounding.keypoints[name]
    assert "snapped" in grounded.evidence.note and label in grounded.evidence.note
    block = SceneCloud(rendered.observation).object(label).points
    nearest = np.linalg.norm(block - np.array(grounded.position), axis=1).min()
    assert nearest < 0.003  # on the block's surface, not the table behind it
    assert grounded.object == label


def test_a_pixel_far_off_the_mask_is_rejected(dialect, api, letters):
    rendered, names = letters
    name = names[-1]
    label = "letter block " + name.split("_")[2].upper()
    pixels = pixels_of(rendered, names)
    pixels[name] = off_mask_pixel(rendered, name, label, gap_px=40)
    api.enqueue(dialect.answer(answer(pixels), "PointingAnswer"))
    with pytest.raises(GroundingError) as info:
        module(dialect, api).ground(skill_for(names), rendered.observation)
    message = str(info.value)
    assert name in message and "rejected" in message and "px from the object's mask" in message
    assert "could not ground 1 feature(s)" in message


def test_text_feedback_goes_to_the_provider_with_the_previous_answer(dialect, api, letters):
    rendered, names = letters
    pixels = pixels_of(rendered, names)
    api.enqueue(dialect.answer(answer(pixels), "PointingAnswer"))
    api.enqueue(dialect.answer(answer(pixels), "PointingAnswer"))
    vision = module(dialect, api)
    first = vision.ground(skill_for(names), rendered.observation).grounding
    feedback = Feedback(run_id="r1", stage="grounding", text=f"{names[0]} is on the wrong block")
    vision.ground(skill_for(names), rendered.observation, feedback=feedback, previous=first)
    turns = dialect.turns(api.received[1].body)
    assert len(turns) == 3
    previous = json.loads(dialect.texts(turns[1])[0])
    assert {p["name"] for p in previous["points"]} == set(names)
    assert "is on the wrong block" in dialect.texts(turns[2])[0]


def test_heuristic_pointing_runs_offline(letters):
    rendered, names = letters
    provider = HeuristicProvider("pointing", heuristic_pointing)
    result = VisionModule(SETTINGS, provider).ground(skill_for(names), rendered.observation)
    for name in names:
        error = np.linalg.norm(
            np.array(result.grounding.keypoints[name].position) - rendered.keypoints[name]
        )
        assert error < 0.015
    assert result.provider == "heuristic"


def test_mask_aware_median_ignores_holes_and_the_background(letters):
    rendered, names = letters
    name = names[0]
    label = "letter block " + name.split("_")[2].upper()
    observation = rendered.observation
    mask = observation.segmentation == next(
        sid for sid, lb in observation.labels.items() if lb == label
    )
    u, v = (round(c) for c in pixels_of(rendered, [name])[name])
    holed = observation.model_copy(update={"depth_m": observation.depth_m.copy()})
    holed.depth_m[v - 1 : v + 2, u - 1 : u + 2] = 0.0  # a hole right under the pixel
    point, n, _, snapped = lift(holed, mask, u, v, window_px=3, snap_radius_px=12)
    assert snapped is None and n == int((mask[v - 3 : v + 4, u - 3 : u + 4]).sum()) - 9
    assert np.linalg.norm(point - rendered.keypoints[name]) < 0.01
    edge_u = u
    while mask[v, edge_u + 1]:
        edge_u += 1  # the last pixel of the block: half the window is the table behind it
    point, _, _, _ = lift(observation, mask, edge_u, v, window_px=3, snap_radius_px=12)
    block = SceneCloud(observation).object(label).points
    assert np.linalg.norm(block - point, axis=1).min() < 0.003


def test_marks_are_drawn_for_objects_only(letters):
    rendered, _ = letters
    image, shown = draw_marks(rendered.observation)
    assert set(shown.values()) == set(rendered.observation.labels.values()) - {"table", "robot"}
    assert image.shape == rendered.observation.rgb.shape
    changed = np.any(image != rendered.observation.rgb, axis=2)
    assert 0 < changed.sum() < 0.05 * changed.size


def test_replay_serves_the_recorded_pixels(letters):
    rendered, names = letters
    live = VisionModule(SETTINGS, HeuristicProvider("pointing", heuristic_pointing))
    first = live.ground(skill_for(names), rendered.observation)
    artifact = Artifact(
        run_id="r1",
        stage="grounding",
        version=1,
        created_at=utc_now(),
        provenance=Provenance(producer="test", calls=first.calls),
        content=first.grounding,
    )
    replay = ReplayProvider("pointing", "r1", ArtifactCallSource([artifact]))
    again = VisionModule(SETTINGS, replay).ground(skill_for(names), rendered.observation)
    assert again.grounding == first.grounding and again.provider == "replay"
