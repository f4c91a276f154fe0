"""What every feature kind (Table I) is made of: the schema base, its role and its syntax.

A feature is a point (:class:`KeypointFeature`, m) or a unit direction (:class:`AxisFeature`),
both in the robot base frame. Each kind declares its **role**, which fixes where its value
comes from at compile time and at run time, and how the program listing shows it:

=========  =====================================  =========================================
role       value                                  kinds
=========  =====================================  =========================================
robot      the measured robot state, every tick   ``eef_tcp``, ``eef_x|y|z``
fixed      a constant of the base frame           ``world_x|y|z``
grounded   measured once by the Vision Module;    object keypoints, ``surface_normal(k)``,
           moves with the TCP while held          ``edge_tangent(k)``
derived    computed from its inputs when read     ``along``, ``crossprod``, ``-a``
=========  =====================================  =========================================

A kind's **syntax** says how it is written (:mod:`.text` parses every kind through it): fixed
spellings (:class:`Spelled`), a function of other features (:class:`Function`: the name is
the kind's ``kind`` literal, the arguments its feature fields in order), a prefix
(:class:`Prefix`) or a name pattern (:class:`Pattern`).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from pydantic import SerializeAsAny

from common.contracts.base import Model, Vec3
from common.lib.control.notation import triple

if TYPE_CHECKING:
    from common.lib.control.features.state import FeatureState

FeatureRole = Literal["robot", "fixed", "grounded", "derived"]
Shape = Literal["keypoint", "axis"]

_ROLE_LISTING: dict[str, str] = {"robot": "from the robot state", "fixed": "fixed base axis"}


# --- syntax --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Spelled:
    """Fixed spellings, e.g. ``eef_x|eef_y|eef_z``; ``build`` turns one into the feature.

    A text of the same family (the word before its one ``_``) that is none of them is an
    error listing the family's spellings.
    """

    names: tuple[str, ...]
    build: Callable[[str], FeatureBase]


@dataclass(frozen=True)
class Function:
    """``<kind>(arg, …)``: the arguments are the kind's feature fields, in field order."""


@dataclass(frozen=True)
class Prefix:
    """``<prefix><feature>``, e.g. ``-world_z``: the feature is the kind's one feature field."""

    prefix: str


@dataclass(frozen=True)
class Pattern:
    """Any text matching ``regex`` (tried last), e.g. object keypoint names."""

    regex: re.Pattern[str]
    grammar: str
    build: Callable[[str], FeatureBase]


Syntax = Spelled | Function | Prefix | Pattern


@dataclass(frozen=True)
class PromptRow:
    """A row of the prompt's feature table: the textual form(s) and what it means."""

    text: str
    meaning: str


# --- the schema base --------------------------------------------------------------------------


class FeatureBase(Model):
    """Common behaviour: features are immutable values printed in their textual form.

    A kind (one of Table I) declares, besides its ``kind`` literal and its fields, its
    ``role``, its ``syntax``, its ``prompt`` row, its ``order`` and, where a parse error lists
    it otherwise than by its written form, its ``hint``.
    """

    model_config = Model.model_config | {"frozen": True}

    role: ClassVar[FeatureRole]
    """Where the value comes from (see the module table)."""
    syntax: ClassVar[Syntax]
    """How it is written (see the module docstring)."""
    prompt: ClassVar[PromptRow]
    """Its row of the prompt's feature table."""
    order: ClassVar[int]
    """Its row in the prompt table, the grammar and the parse errors."""
    hint: ClassVar[str | None] = None
    """How a parse error lists it (``"eef_x|y|z"``); None: its written form without the
    prompt row's backticks (``"along(k1,k2)"``)."""

    @classmethod
    def kind_name(cls) -> str:
        """The ``kind`` literal, e.g. ``"along"`` (also a function kind's written name)."""
        return str(cls.model_fields["kind"].default)

    @classmethod
    def parse_hint(cls) -> str:
        """How a parse error lists this kind (:attr:`hint`)."""
        return cls.hint if cls.hint is not None else cls.prompt.text.strip("`")

    @classmethod
    def shape(cls) -> Shape:
        """``"keypoint"`` or ``"axis"``."""
        return "keypoint" if issubclass(cls, KeypointFeature) else "axis"

    @classmethod
    def parameters(cls) -> list[tuple[str, Shape]]:
        """The feature fields (name, shape) a function or prefix kind is written with."""
        out: list[tuple[str, Shape]] = []
        for name, info in cls.model_fields.items():
            annotation: Any = info.annotation
            if isinstance(annotation, type) and issubclass(annotation, FeatureBase):
                out.append((name, annotation.shape()))
        return out

    @classmethod
    def from_arguments(cls, arguments: list[FeatureBase]) -> FeatureBase:
        """A function or prefix kind from its parsed arguments, in field order."""
        names = [name for name, _ in cls.parameters()]
        return cls(**dict(zip(names, arguments, strict=True)))

    @classmethod
    def grammar(cls) -> str:
        """Its form in the JSON Schema's grammar, e.g. ``along(<keypoint>,<keypoint>)``."""
        syntax = cls.syntax
        if isinstance(syntax, Spelled):
            return "|".join(syntax.names)
        if isinstance(syntax, Pattern):
            return syntax.grammar
        shapes = [f"<{shape}>" for _, shape in cls.parameters()]
        if isinstance(syntax, Prefix):
            return syntax.prefix + shapes[0]
        return f"{cls.kind_name()}({','.join(shapes)})"

    def __str__(self) -> str:  # pragma: no cover - every kind overrides
        raise NotImplementedError

    def __hash__(self) -> int:
        return hash(str(self))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FeatureBase) and str(self) == str(other)

    def arguments(self) -> tuple[FeatureBase, ...]:
        """The features this one is written with (its feature fields), in field order."""
        return feature_values(self)

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        """Every keypoint this definition depends on (itself, for a keypoint)."""
        return tuple(k for argument in self.arguments() for k in argument.keypoints())

    def inputs(self) -> tuple[FeatureBase, ...]:
        """What a derived feature is computed from (none for the other roles)."""
        return self.arguments() if self.role == "derived" else ()

    def anchor(self) -> KeypointFeature | None:
        """The keypoint whose object owns this feature when the grounding names none."""
        return None

    def constant(self) -> np.ndarray | None:
        """The value of a fixed feature (unit vector, base frame); None for the other roles."""
        return None

    def current(self, state: FeatureState) -> np.ndarray:
        """The value now (m or unit vector, base frame), read from ``state``.

        A grounded feature reads its stored value (which moves with the TCP while held); the
        other roles override this.
        """
        return state.stored(self)

    def derive(self, *inputs: np.ndarray) -> np.ndarray:
        """At compile time, a derived feature's value (m, or a unit vector) from its inputs'.

        Strict: a degenerate input (coinciding points, parallel axes) is a
        ValidationFailedError. Only derived kinds implement it.
        """
        raise NotImplementedError(f"{self} is not derived")

    def listing(self, value: Vec3 | None) -> str:
        """How the program listing shows this feature's table value (a point in m)."""
        if self.role in _ROLE_LISTING:
            return _ROLE_LISTING[self.role]
        if value is None:
            return "derived every tick"
        return triple(value) + (" m" if isinstance(self, KeypointFeature) else "")


def feature_values(model: Model) -> tuple[FeatureBase, ...]:
    """The values of a model's feature-valued fields, in field order."""
    return tuple(
        value
        for name in type(model).model_fields
        if isinstance(value := getattr(model, name), FeatureBase)
    )


class KeypointFeature(FeatureBase):
    """A point (m, base frame)."""

    def keypoints(self) -> tuple[KeypointFeature, ...]:
        return (self,)


class AxisFeature(FeatureBase):
    """A unit direction (base frame)."""


KeypointArg = SerializeAsAny[KeypointFeature]
"""A keypoint field inside a feature (dumped as the concrete kind)."""

AxisArg = SerializeAsAny[AxisFeature]
"""An axis field inside a feature (dumped as the concrete kind)."""

Feature = KeypointFeature | AxisFeature
"""Any feature."""


class AxisAtKeypoint(AxisFeature):
    """An object-fixed axis at a keypoint ``at``, written ``<kind>(at)`` and measured by the
    Vision Module; it belongs to the keypoint's object unless the grounding names another.

    Subclasses declare ``kind`` and then ``at: KeypointArg`` (field order is dump order).
    """

    role: ClassVar[FeatureRole] = "grounded"
    syntax: ClassVar[Syntax] = Function()
    if TYPE_CHECKING:  # declared by each subclass, after its ``kind``
        at: KeypointFeature

    def __str__(self) -> str:
        return f"{self.kind}({self.at})"  # type: ignore[attr-defined]

    def anchor(self) -> KeypointFeature | None:
        return self.at
