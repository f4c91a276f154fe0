"""Task-axis feature definitions (Table I of the paper) and their textual forms.

A feature definition names a point or a direction without its metric value. Every definition
has exactly one canonical textual form, which is what artifacts store and what agents write:

======================  =========================================================
text                    meaning
======================  =========================================================
``eef_tcp``             tool centre point of the end effector
``<object>_<part>_<location>``
                        a keypoint on an object, e.g. ``ball_body_center``,
                        ``red_scribble_middle_center``, ``basket_inside_bottom``;
                        lower case, words joined by ``_``, combined locations by ``-``
                        (``table_surface_front-left``). Which tokens name the object
                        is decided by the Vision Module against the visible labels.
``eef_x|eef_y|eef_z``   end-effector axes: orthogonal, pinch (finger closing), approach
``world_x|world_y|world_z``
                        robot base axes: x away from the robot (front), y to its
                        left, z up (right-handed)
``surface_normal(k)``   unit normal of the surface at keypoint k, pointing out of it
``edge_tangent(k)``     unit tangent of the object edge nearest keypoint k
``along(k1,k2)``        unit direction from keypoint k1 to keypoint k2
``crossprod(a1,a2)``    unit vector a1 × a2
``-a``                  the opposite direction of axis a
======================  =========================================================

``parse_feature`` turns text into a typed definition and ``str(definition)`` prints it back;
the round trip is exact for canonical text.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, PlainSerializer, WithJsonSchema

from common.contracts.base import Model
from common.contracts.errors import SchemaError, did_you_mean

_WORD = r"[a-z0-9]+(?:-[a-z0-9]+)*"
_KEYPOINT_NAME = re.compile(rf"^{_WORD}(?:_{_WORD})+$")
_AXIS_LETTERS = ("x", "y", "z")


class FeatureBase(Model):
    """Common behaviour: features are immutable values printed in their textual form."""

    model_config = Model.model_config | {"frozen": True}

    def __str__(self) -> str:  # pragma: no cover - every subclass overrides
        raise NotImplementedError

    def __hash__(self) -> int:
        return hash(str(self))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FeatureBase) and str(self) == str(other)

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        """Every keypoint this definition depends on (itself, for a keypoint)."""
        return ()


class EefTcp(FeatureBase):
    """The end effector's tool centre point (between the fingertips)."""

    kind: Literal["eef_tcp"] = "eef_tcp"

    def __str__(self) -> str:
        return "eef_tcp"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self,)


class ObjectKeypoint(FeatureBase):
    """A keypoint on a scene object, named ``<object>_<part>_<location>``."""

    kind: Literal["object_keypoint"] = "object_keypoint"
    name: str

    def __str__(self) -> str:
        return self.name

    @property
    def tokens(self) -> tuple[str, ...]:
        """The ``_``-separated words of the name."""
        return tuple(self.name.split("_"))

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self,)


class EefAxis(FeatureBase):
    """An end-effector axis: x orthogonal, y pinch (finger closing), z approach."""

    kind: Literal["eef_axis"] = "eef_axis"
    axis: Literal["x", "y", "z"]

    def __str__(self) -> str:
        return f"eef_{self.axis}"


class WorldAxis(FeatureBase):
    """A fixed robot-base axis: x front (away from the robot), y left, z up."""

    kind: Literal["world_axis"] = "world_axis"
    axis: Literal["x", "y", "z"]

    def __str__(self) -> str:
        return f"world_{self.axis}"


class SurfaceNormal(FeatureBase):
    """Unit normal of the surface at a keypoint, pointing out of the surface."""

    kind: Literal["surface_normal"] = "surface_normal"
    at: KeypointFeature

    def __str__(self) -> str:
        return f"surface_normal({self.at})"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self.at,)


class EdgeTangent(FeatureBase):
    """Unit tangent of the object edge nearest a keypoint."""

    kind: Literal["edge_tangent"] = "edge_tangent"
    at: KeypointFeature

    def __str__(self) -> str:
        return f"edge_tangent({self.at})"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self.at,)


class Along(FeatureBase):
    """Unit direction from keypoint ``start`` to keypoint ``end``."""

    kind: Literal["along"] = "along"
    start: KeypointFeature
    end: KeypointFeature

    def __str__(self) -> str:
        return f"along({self.start},{self.end})"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self.start, self.end)


class CrossProd(FeatureBase):
    """Unit vector ``first × second``."""

    kind: Literal["crossprod"] = "crossprod"
    first: AxisFeature
    second: AxisFeature

    def __str__(self) -> str:
        return f"crossprod({self.first},{self.second})"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return self.first.keypoints() + self.second.keypoints()


class Negated(FeatureBase):
    """The opposite direction of another axis."""

    kind: Literal["negated"] = "negated"
    axis: AxisFeature

    def __str__(self) -> str:
        return f"-{self.axis}"

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return self.axis.keypoints()


KeypointFeature = EefTcp | ObjectKeypoint
AxisFeature = EefAxis | WorldAxis | SurfaceNormal | EdgeTangent | Along | CrossProd | Negated
Feature = KeypointFeature | AxisFeature

for _cls in (SurfaceNormal, EdgeTangent, Along, CrossProd, Negated):
    _cls.model_rebuild()


# ---------------------------------------------------------------------------------------------
# Textual forms


def _normalise(text: str) -> str:
    text = re.sub(r"\s*([(),])\s*", r"\1", text.strip().lower())
    return re.sub(r"\s+", "_", text)


def _split_arguments(body: str, text: str) -> list[str]:
    depth, start, parts = 0, 0, []
    for i, char in enumerate(body):
        if char == "(":
            depth += 1
        elif char == ")":
            depth -= 1
            if depth < 0:
                raise SchemaError(f"unbalanced ')' in feature {text!r}")
        elif char == "," and depth == 0:
            parts.append(body[start:i])
            start = i + 1
    if depth != 0:
        raise SchemaError(f"unbalanced '(' in feature {text!r}")
    parts.append(body[start:])
    return parts


_ARITY = {"surface_normal": 1, "edge_tangent": 1, "along": 2, "crossprod": 2}


def _parse_function(text: str, original: str) -> AxisFeature:
    name, _, rest = text.partition("(")
    if not rest.endswith(")"):
        raise SchemaError(f"feature {original!r} must end with ')'")
    if not name:
        raise SchemaError(f"cannot parse feature {original!r}: '(' without a function name")
    if name not in _ARITY:
        raise SchemaError(
            f"unknown feature function {name!r} in {original!r}" + did_you_mean(name, _ARITY)
        )
    args = _split_arguments(rest[:-1], original)
    if len(args) != _ARITY[name]:
        raise SchemaError(
            f"{name} takes {_ARITY[name]} argument(s), got {len(args)} in {original!r}"
        )
    if name == "surface_normal":
        return SurfaceNormal(at=parse_keypoint(args[0]))
    if name == "edge_tangent":
        return EdgeTangent(at=parse_keypoint(args[0]))
    if name == "along":
        return Along(start=parse_keypoint(args[0]), end=parse_keypoint(args[1]))
    return CrossProd(first=parse_axis(args[0]), second=parse_axis(args[1]))


def _parse_frame_feature(text: str, original: str) -> Feature | None:
    if text == "eef_tcp":
        return EefTcp()
    for prefix, cls, valid in (
        ("eef_", EefAxis, ["eef_tcp", "eef_x", "eef_y", "eef_z"]),
        ("world_", WorldAxis, ["world_x", "world_y", "world_z"]),
    ):
        if text.startswith(prefix) and text.count("_") == 1:
            letter = text[len(prefix) :]
            if letter in _AXIS_LETTERS:
                return cls(axis=letter)
            raise SchemaError(f"unknown feature {original!r}" + did_you_mean(text, valid))
    return None


def _parse(text: str, original: str) -> Feature:
    if text.startswith("-"):
        return Negated(axis=parse_axis(text[1:]))
    if "(" in text:
        return _parse_function(text, original)
    frame_feature = _parse_frame_feature(text, original)
    if frame_feature is not None:
        return frame_feature
    if _KEYPOINT_NAME.match(text):
        return ObjectKeypoint(name=text)
    raise SchemaError(
        f"cannot parse feature {original!r}: expected eef_tcp, <object>_<part>_<location>, "
        "eef_x|y|z, world_x|y|z, surface_normal(k), edge_tangent(k), along(k1,k2), "
        "crossprod(a1,a2) or -<axis>"
    )


def parse_feature(text: str) -> Feature:
    """Parse any feature's textual form (case and white space are forgiven)."""
    if not isinstance(text, str):
        raise SchemaError(f"a feature is written as text, got {type(text).__name__}")
    return _parse(_normalise(text), text)


def parse_keypoint(text: str) -> KeypointFeature:
    """Parse a keypoint's textual form; an axis here is an error that says so."""
    feature = parse_feature(text)
    if not isinstance(feature, EefTcp | ObjectKeypoint):
        raise SchemaError(f"{text!r} is an axis, but a keypoint is required here")
    return feature


def parse_axis(text: str) -> AxisFeature:
    """Parse an axis's textual form; a keypoint here is an error that says so."""
    feature = parse_feature(text)
    if isinstance(feature, EefTcp | ObjectKeypoint):
        raise SchemaError(
            f"{text!r} is a keypoint, but an axis is required here "
            f"(did you mean surface_normal({text}) or along(eef_tcp,{text})?)"
        )
    return feature


def _coerce(parser: Any) -> Any:
    def validate(value: Any) -> Any:
        # pydantic turns ValueError into a ValidationError that names the field.
        if isinstance(value, FeatureBase):
            value = str(value)
        if not isinstance(value, str):
            raise ValueError("features are written in their textual form, e.g. 'world_z'")
        try:
            return parser(value)
        except SchemaError as exc:
            raise ValueError(str(exc)) from exc

    return validate


_GRAMMAR = (
    "eef_tcp | <object>_<part>_<location> (keypoints); eef_x|eef_y|eef_z | world_x|world_y|"
    "world_z | surface_normal(<keypoint>) | edge_tangent(<keypoint>) | along(<keypoint>,"
    "<keypoint>) | crossprod(<axis>,<axis>) | -<axis> (axes)"
)

KeypointText = Annotated[
    KeypointFeature,
    BeforeValidator(_coerce(parse_keypoint)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"a keypoint feature: {_GRAMMAR}"}),
]
"""A keypoint field: parsed from and printed to its textual form."""

AxisText = Annotated[
    AxisFeature,
    BeforeValidator(_coerce(parse_axis)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"an axis feature: {_GRAMMAR}"}),
]
"""An axis field: parsed from and printed to its textual form."""

FeatureText = Annotated[
    Feature,
    BeforeValidator(_coerce(parse_feature)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"a feature: {_GRAMMAR}"}),
]
"""Any feature field, in textual form."""


def is_keypoint(feature: Feature) -> bool:
    """True for keypoint features (``eef_tcp`` or an object keypoint)."""
    return isinstance(feature, EefTcp | ObjectKeypoint)
