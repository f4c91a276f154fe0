"""Textual forms of features: one parser over every kind's syntax, and the field types.

Every definition has exactly one canonical textual form, which is what artifacts store and
what agents write; ``parse_feature`` turns text into a typed definition and
``str(definition)`` prints it back (the round trip is exact for canonical text). Case and
white space are forgiven. The forms are tried in this order: a prefix (``-a``), a function
(``name(…)``), a fixed spelling (``eef_x``), a name pattern (object keypoints).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from typing import Annotated, Any

from pydantic import PlainSerializer, PlainValidator, WithJsonSchema

from common.contracts.errors import SchemaError, did_you_mean
from common.lib.control.features.base import (
    AxisFeature,
    Feature,
    FeatureBase,
    Function,
    KeypointFeature,
    Pattern,
    Prefix,
    Spelled,
)
from common.lib.control.features.registry import KINDS, FeatureKind

_PREFIXED = [kind for kind in KINDS if isinstance(kind.syntax, Prefix)]
_FUNCTIONS = {kind.kind_name(): kind for kind in KINDS if isinstance(kind.syntax, Function)}
_SPELLED = {
    name: kind for kind in KINDS if isinstance(kind.syntax, Spelled) for name in kind.syntax.names
}
_PATTERNS = [kind for kind in KINDS if isinstance(kind.syntax, Pattern)]


def _family(text: str) -> str:
    return text.split("_", 1)[0] + "_"


_FAMILIES = {_family(name) for name in _SPELLED if "_" in name}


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


def _arguments(kind: FeatureKind, texts: list[str]) -> FeatureBase:
    parsers: dict[str, Callable[[str], FeatureBase]] = {
        "keypoint": parse_keypoint,
        "axis": parse_axis,
    }
    shapes = [shape for _, shape in kind.parameters()]
    return kind.from_arguments(
        [parsers[shape](text) for shape, text in zip(shapes, texts, strict=True)]
    )


def _parse_function(text: str, original: str) -> FeatureBase:
    name, _, rest = text.partition("(")
    if not rest.endswith(")"):
        raise SchemaError(f"feature {original!r} must end with ')'")
    if not name:
        raise SchemaError(f"cannot parse feature {original!r}: '(' without a function name")
    if name not in _FUNCTIONS:
        raise SchemaError(
            f"unknown feature function {name!r} in {original!r}" + did_you_mean(name, _FUNCTIONS)
        )
    kind = _FUNCTIONS[name]
    args = _split_arguments(rest[:-1], original)
    arity = len(kind.parameters())
    if len(args) != arity:
        raise SchemaError(f"{name} takes {arity} argument(s), got {len(args)} in {original!r}")
    return _arguments(kind, args)


def _parse_spelled(text: str, original: str) -> FeatureBase | None:
    kind = _SPELLED.get(text)
    if kind is not None:
        assert isinstance(kind.syntax, Spelled)
        return kind.syntax.build(text)
    if text.count("_") == 1 and _family(text) in _FAMILIES:
        family = [name for name in _SPELLED if name.startswith(_family(text))]
        raise SchemaError(f"unknown feature {original!r}" + did_you_mean(text, family))
    return None


def _expected() -> str:
    hints = [kind.parse_hint() for kind in KINDS]
    return ", ".join(hints[:-1]) + " or " + hints[-1]


def _parse(text: str, original: str) -> FeatureBase:
    for kind in _PREFIXED:
        assert isinstance(kind.syntax, Prefix)
        if text.startswith(kind.syntax.prefix):
            return _arguments(kind, [text[len(kind.syntax.prefix) :]])
    if "(" in text:
        return _parse_function(text, original)
    spelled = _parse_spelled(text, original)
    if spelled is not None:
        return spelled
    for kind in _PATTERNS:
        assert isinstance(kind.syntax, Pattern)
        if kind.syntax.regex.match(text):
            return kind.syntax.build(text)
    raise SchemaError(f"cannot parse feature {original!r}: expected {_expected()}")


@functools.lru_cache(maxsize=4096)
def _parse_normalised(text: str) -> FeatureBase:
    """:func:`_parse` of a normalised text, kept: features are immutable, and a program's
    compile and every re-grounding parse the same few hundred texts again."""
    return _parse(text, text)


def parse_feature(text: str) -> Feature:
    """Parse any feature's textual form (case and white space are forgiven)."""
    if not isinstance(text, str):
        raise SchemaError(f"a feature is written as text, got {type(text).__name__}")
    normalised = _normalise(text)
    try:
        return _parse_normalised(normalised)  # type: ignore[return-value]
    except SchemaError:
        return _parse(normalised, text)  # type: ignore[return-value]  # raises, naming `text`


def parse_keypoint(text: str) -> KeypointFeature:
    """Parse a keypoint's textual form; an axis here is an error that says so."""
    feature = parse_feature(text)
    if not isinstance(feature, KeypointFeature):
        raise SchemaError(f"{text!r} is an axis, but a keypoint is required here")
    return feature


def parse_axis(text: str) -> AxisFeature:
    """Parse an axis's textual form; a keypoint here is an error that says so."""
    feature = parse_feature(text)
    if isinstance(feature, KeypointFeature):
        raise SchemaError(
            f"{text!r} is a keypoint, but an axis is required here "
            f"(did you mean surface_normal({text}) or along(eef_tcp,{text})?)"
        )
    return feature


def is_keypoint(feature: FeatureBase) -> bool:
    """True for keypoint features (``eef_tcp`` or an object keypoint)."""
    return isinstance(feature, KeypointFeature)


# --- field types -----------------------------------------------------------------------------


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


def _grammar(shape: str) -> str:
    return " | ".join(kind.grammar() for kind in KINDS if kind.shape() == shape)


GRAMMAR = f"{_grammar('keypoint')} (keypoints); {_grammar('axis')} (axes)"
"""Every textual form, as the JSON Schema describes feature fields."""

KeypointText = Annotated[
    KeypointFeature,
    PlainValidator(_coerce(parse_keypoint)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"a keypoint feature: {GRAMMAR}"}),
]
"""A keypoint field: parsed from and printed to its textual form."""

AxisText = Annotated[
    AxisFeature,
    PlainValidator(_coerce(parse_axis)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"an axis feature: {GRAMMAR}"}),
]
"""An axis field: parsed from and printed to its textual form."""

FeatureText = Annotated[
    Feature,
    PlainValidator(_coerce(parse_feature)),
    PlainSerializer(str, return_type=str),
    WithJsonSchema({"type": "string", "description": f"a feature: {GRAMMAR}"}),
]
"""Any feature field, in textual form."""
