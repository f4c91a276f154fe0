"""The Vision Module's measured scene facts: what depth tells of every visible object.

One ``scene_facts`` artifact per observation, made before any agent needs it: the sizes,
places and support surfaces the agents work from, whatever their provider. The rule-based
agents read their object extents from it; a language model reads it rendered as text
(:meth:`MeasuredScene.lines`). Metres in the robot base frame (z up); angles in radians about
world z from world x, counter-clockwise seen from above.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from common.contracts.base import Model


class Footprint(Model):
    """The minimum-area rectangle of an object's points seen from above (base frame xy, m).

    ``axes`` are its two unit edge directions (the second is the first turned +90° about z);
    ``half`` its half side lengths along them."""

    center: tuple[float, float]
    axes: tuple[tuple[float, float], tuple[float, float]]
    half: tuple[float, float]


class MeasuredObject(Model):
    """One object as the view measures it (see :mod:`common.lib.perception.extents`).

    ``top_z``/``bottom_z`` are its highest and lowest visible points, ``support_z`` the
    surface around and below it, ``underside_z`` where its underside is and ``center`` the
    footprint's centre halfway between underside and top; ``width_m`` is its narrowest width,
    across the direction ``width_yaw`` (the way a parallel gripper pinches it), ``length_m``
    its widest; ``hidden_by`` lists objects lying on it whose hidden part the footprint
    includes; ``held``: it is in the gripper."""

    label: str
    top_z: float
    bottom_z: float
    support_z: float
    underside_z: float
    center: tuple[float, float, float]
    footprint: Footprint
    width_m: float = Field(ge=0.0)
    width_yaw: float
    length_m: float = Field(ge=0.0)
    n_points: int = Field(ge=0)
    hidden_by: list[str] = Field(default_factory=list)
    held: bool = False

    @property
    def height_m(self) -> float:
        """Height of the top above the support (m)."""
        return self.top_z - self.support_z

    def line(self) -> str:
        """One line of text: centre, footprint, top and what it stands on (or that it is held)."""
        x, y, z = self.center
        long_side = math.degrees(self.width_yaw + math.pi / 2) % 180.0
        if self.held:
            place = f"held in the gripper, its lowest point {self.bottom_z:.3f} m up"
        else:
            place = (
                f"{self.height_m * 100:.1f} cm above the surface it stands on "
                f"(z {self.support_z:.3f} m)"
            )
        return (
            f"- {self.label}: centre ({x:.3f}, {y:.3f}, {z:.3f}) m; footprint "
            f"{self.length_m * 100:.1f} × {self.width_m * 100:.1f} cm, its long side "
            f"{long_side:.0f}° from world_x towards world_y; top {self.top_z:.3f} m, {place}"
        )


class MeasuredScene(Model):
    """Every visible object's measurements (``objects``, by label order), the objects that
    could not be measured with the reason (``unmeasured``), and the label of the object in
    the gripper (``held``, None when the gripper holds nothing the camera sees)."""

    kind: Literal["scene_facts"] = "scene_facts"
    objects: list[MeasuredObject] = Field(default_factory=list)
    unmeasured: dict[str, str] = Field(default_factory=dict)
    held: str | None = None

    def object(self, label: str) -> MeasuredObject | None:
        """The measurements of ``label``, None when it was not measured."""
        return next((o for o in self.objects if o.label == label), None)

    def lines(self) -> str:
        """One line per object, in label order, as the agents' prompts show them."""
        rows = {o.label: o.line() for o in self.objects}
        for label, why in self.unmeasured.items():
            rows[label] = f"- {label}: not measured ({why})"
        return "\n".join(rows[label] for label in sorted(rows)) or "(no objects measured)"

    def summary(self, detail: bool = False) -> str:
        """Counts and the held object; ``detail``: every object's line."""
        if detail:
            return self.lines()
        held = f", holding {self.held}" if self.held else ""
        missed = f" ({len(self.unmeasured)} not measured)" if self.unmeasured else ""
        return f"{len(self.objects)} objects measured{missed}{held}"
