"""The VLM pointing backend: pixels from the configured provider, lifted to 3D with depth.

The provider (role ``pointing``, ``settings.grounding.pointing``) gets the RGB image (with
numbered segment marks unless switched off) and the keypoint names, and answers a
:class:`PointingAnswer` of pixels. Each pixel is lifted with a *mask-aware median*: the
median depth of the pixels in a small window around it that belong to the keypoint's object
(so holes and the background behind an object's edge do not count), on the ray through the
answered pixel.

A pixel off the object's mask is **snapped** to the nearest pixel of the mask when one lies
within ``snap_radius_px``, and lifted there (the evidence says so, with the distance);
farther away it is **rejected**: that keypoint fails with an error naming the pixel, the
object and the distance. Lifted points lie on the visible surface (the paper's method):
``ball_body_center`` from pointing is the point of the ball's surface under the pixel.

With the ``heuristic`` provider the pixels come from the geometric grounder's points
projected into the image, so the whole path runs offline.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, Field

from common.contracts.errors import GroundingError, Gta2Error
from common.contracts.features import ObjectKeypoint
from common.contracts.grounding import Evidence, GroundedKeypoint, Grounding
from common.contracts.observation import Observation
from common.lib.perception.pointcloud import lift_pixel
from common.lib.providers.base import CompletionRequest, ImagePart, Message, Provider, TextPart
from services.grounding.grounder import GeometricLocator, GroundingContext, Located
from services.grounding.marks import draw_marks

ROLE = "pointing"
PROMPT_FILE = Path(__file__).resolve().parent / "prompts" / "pointing.md"


class PointedKeypoint(BaseModel):
    """One keypoint's pixel in the image."""

    name: str = Field(description="the keypoint's name, exactly as asked")
    u: float = Field(description="pixel column, 0 at the left edge")
    v: float = Field(description="pixel row, 0 at the top edge")
    mark: int | None = Field(default=None, description="number of the marked object pointed at")


class PointingAnswer(BaseModel):
    """The pointing model's answer: a pixel for every keypoint asked for."""

    points: list[PointedKeypoint]


def lift(
    observation: Observation,
    mask: np.ndarray,
    u: float,
    v: float,
    *,
    window_px: int,
    snap_radius_px: float,
) -> tuple[np.ndarray, int, str, tuple[int, int] | None]:
    """Lift pixel (u, v) on the object of ``mask`` to a base-frame point.

    Returns (point, depth samples used, note, snapped pixel or None). A pixel on the mask
    with no depth around it (a hole), or off the mask, snaps to the nearest mask pixel with
    depth; GroundingError when none lies within ``snap_radius_px``.
    """
    depth = observation.depth_m
    usable = mask & (depth > 0)
    height, width = usable.shape
    ui, vi = round(u), round(v)
    snapped = None
    on_mask = 0 <= ui < width and 0 <= vi < height and bool(mask[vi, ui])
    if not on_mask or not _window(usable, ui, vi, window_px).any():
        vv, uu = np.nonzero(usable)
        if len(vv) == 0:
            raise GroundingError("the object has no pixel with depth in the image")
        distance = np.hypot(uu - u, vv - v)
        k = int(np.argmin(distance))
        if distance[k] > snap_radius_px:
            raise GroundingError(
                f"pixel ({u:.0f}, {v:.0f}) is {distance[k]:.0f} px from the object's mask "
                f"(snapping reaches {snap_radius_px:.0f} px)"
            )
        ui, vi, u, v = int(uu[k]), int(vv[k]), float(uu[k]), float(vv[k])
        snapped = (ui, vi)
    samples = _window(depth, ui, vi, window_px)[_window(usable, ui, vi, window_px)]
    median = float(np.median(samples))
    size = 2 * window_px + 1
    note = f"mask-aware median of {len(samples)} depths in a {size}×{size} window"
    return lift_pixel(observation, u, v, median), len(samples), note, snapped


def _window(image: np.ndarray, u: int, v: int, half: int) -> np.ndarray:
    """The (2·half+1)² window of ``image`` around (u, v), clipped at the borders."""
    height, width = image.shape[:2]
    return image[
        max(v - half, 0) : min(v + half + 1, height), max(u - half, 0) : min(u + half + 1, width)
    ]


def _describe(names: Sequence[str], labels: dict[str, str], marks: dict[int, str]) -> str:
    lines = ["Point at these keypoints (name: the object it lies on):"]
    lines += [f"- {name}: on the {labels[name]}" for name in names]
    if marks:
        lines.append(
            "Numbered marks on the image: "
            + ", ".join(f"{number} = {label}" for number, label in sorted(marks.items()))
        )
    return "\n".join(lines)


@dataclass
class PointingLocator:
    """Object keypoints from a pointing provider (a VLM, or the heuristic rules): with
    numbered ``marks`` on the image, lifted with the depth median of a (2·``window_px``+1)²
    window, snapped onto the object's mask within ``snap_radius_px``; ``feedback`` on the
    ``previous`` answer is sent with it."""

    provider: Provider
    _: KW_ONLY
    marks: bool = True
    window_px: int = 3
    snap_radius_px: float = 12.0
    feedback: str | None = None
    previous: Grounding | None = None

    def request(
        self, names: list[str], labels: dict[str, str], context: GroundingContext
    ) -> CompletionRequest[PointingAnswer]:
        """The completion request for these keypoints (with the feedback turn, if any)."""
        observation = context.observation
        image, marks = draw_marks(observation) if self.marks else (observation.rgb, {})
        height, width = image.shape[:2]
        user = Message(
            "user",
            (
                TextPart(f"The image is {width}×{height} pixels."),
                ImagePart(image),
                TextPart(_describe(names, labels, marks)),
            ),
        )
        messages: tuple[Message, ...] = (user,)
        if self.feedback:
            before = {"points": [p.model_dump() for p in self._previous_points(names)]}
            messages += (
                Message("assistant", (TextPart(json.dumps(before)),)),
                Message(
                    "user",
                    (
                        TextPart(
                            f"Feedback on that answer: {self.feedback}\nAnswer again with every "
                            "keypoint, correcting what the feedback is about."
                        ),
                    ),
                ),
            )
        return CompletionRequest(
            role=ROLE,
            system=PROMPT_FILE.read_text(),
            messages=messages,
            schema=PointingAnswer,
            context={"observation": observation, "keypoints": names, "labels": labels},
        )

    def _previous_points(self, names: list[str]) -> list[PointedKeypoint]:
        points = []
        for name in names:
            grounded = self.previous.keypoints.get(name) if self.previous else None
            if grounded is not None and grounded.evidence.pixel is not None:
                u, v = grounded.evidence.pixel
                points.append(PointedKeypoint(name=name, u=u, v=v))
        return points

    def locate(self, keypoints: Sequence[ObjectKeypoint], context: GroundingContext) -> Located:
        located = Located(provider=self.provider.name, model=self.provider.model)
        labels: dict[str, str] = {}
        for keypoint in keypoints:
            try:
                labels[keypoint.name] = context.split(keypoint).label
            except Gta2Error as exc:
                located.errors[keypoint.name] = str(exc)
        names = list(labels)
        if not names:
            return located
        completion = self.provider.complete(self.request(names, labels, context))
        located.calls = list(completion.calls)
        answers = {p.name.strip().lower(): p for p in completion.value.points}
        for name in names:
            answer = answers.get(name)
            if answer is None:
                located.errors[name] = "the pointing model gave no pixel for it"
                continue
            try:
                located.found[name] = self._lift(answer, labels[name], context)
            except Gta2Error as exc:
                located.errors[name] = f"{exc.message} ({labels[name]!r}; rejected)"
        return located

    def _lift(self, answer: PointedKeypoint, label: str, context: GroundingContext):
        mask = context.scene.mask(label)
        point, n, note, snapped = lift(
            context.observation,
            mask,
            answer.u,
            answer.v,
            window_px=self.window_px,
            snap_radius_px=self.snap_radius_px,
        )
        if snapped is not None:
            off = float(np.hypot(snapped[0] - answer.u, snapped[1] - answer.v))
            note += f"; snapped {off:.1f} px onto the {label} from ({answer.u:.0f}, {answer.v:.0f})"
        return GroundedKeypoint(
            position=tuple(float(c) for c in point),  # type: ignore[arg-type]
            object=label,
            evidence=Evidence(
                method="vlm_pointing",
                pixel=(float(answer.u), float(answer.v)),
                segment_id=context.view(label).cloud.segment_id,
                segment_label=label,
                n_points=n,
                note=note,
            ),
        )


def heuristic_pointing(request: CompletionRequest[Any]) -> PointingAnswer:
    """The ``heuristic`` provider's rules for the pointing role: the geometric grounder's
    keypoints projected into the image; where the projection misses the object (a point
    behind another object), the pixel of its visible point nearest the keypoint."""
    observation = request.context["observation"]
    context = GroundingContext(observation)
    names = list(request.context["keypoints"])
    located = GeometricLocator().locate([ObjectKeypoint(name=n) for n in names], context)
    if located.errors:
        name, reason = next(iter(located.errors.items()))
        raise GroundingError(f"heuristic pointing: {name}: {reason}")
    points = []
    for name in names:
        grounded = located.found[name]
        assert grounded.object is not None
        cloud = context.view(grounded.object).cloud
        u, v = grounded.evidence.pixel or (-1.0, -1.0)
        on_object = (cloud.pixels == (round(u), round(v))).all(axis=1).any()
        if not on_object:
            nearest = np.argmin(np.linalg.norm(cloud.points - np.array(grounded.position), axis=1))
            u, v = (float(c) for c in cloud.pixels[nearest])
        points.append(PointedKeypoint(name=name, u=u, v=v))
    return PointingAnswer(points=points)
