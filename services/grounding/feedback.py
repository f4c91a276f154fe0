"""Text feedback for the geometric backend: a small, documented set of corrections.

Accepted phrases (case-insensitive; several joined by ``;``, ``.``, or ``and``):

* ``<keypoint> is 2 cm further left`` / ``<keypoint> should be 2 cm more left`` /
  ``move <keypoint> 2 cm left`` — shift that keypoint by the distance (mm, cm or m) in the
  direction: ``left`` (+y), ``right`` (−y), ``forward``/``front``/``away`` (+x, away from the
  robot), ``back``/``backward``/``toward the robot`` (−x), ``up``/``higher`` (+z),
  ``down``/``lower`` (−z) — robot base frame (the words and units of
  :mod:`common.lib.perception.phrases`);
* ``<keypoint> is 2 cm too far left`` (and every other direction) — shift the opposite way;
* ``use the other <object>`` — ground the keypoints on the object so named on the other
  visible object that the words also fit ("use the other nut" with a black and a silver
  nut; "use the other bolt" with "bolt" and "other bolt").

Shifts move points only (derived directions ``along``/``crossprod``/``-a`` are recomputed;
surface normals and edge tangents are kept). Anything else is an error listing these forms.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from common.contracts.errors import GroundingError
from common.lib.perception.phrases import (
    DIRECTION_PHRASE,
    amount_pattern,
    direction_vector,
    to_si_amount,
)

_AMOUNT = amount_pattern("length")
_DIRECTION = DIRECTION_PHRASE
_NAME = r"(?P<kp>[a-z0-9][a-z0-9_\-]*)"
_SHIFT = [
    re.compile(rf"^move\s+{_NAME}\s+(?:by\s+)?{_AMOUNT}\s+{_DIRECTION}$"),
    re.compile(
        rf"^{_NAME}\s+(?:is|should\s+be|must\s+be|needs\s+to\s+be)\s+{_AMOUNT}\s+{_DIRECTION}$"
    ),
]
_OTHER = re.compile(r"^use\s+the\s+other\s+(?P<phrase>[a-z0-9][a-z0-9 _\-]*)$")
FORMS = (
    "'<keypoint> is 2 cm further left|right|forward|back|up|down', "
    "'<keypoint> is 2 cm too far <direction>', 'move <keypoint> 2 cm <direction>', "
    "'use the other <object>'"
)


@dataclass(frozen=True)
class Shift:
    """Move one keypoint by ``offset_m`` (base frame)."""

    keypoint: str
    offset_m: tuple[float, float, float]
    text: str


@dataclass(frozen=True)
class UseOther:
    """Ground the keypoints on the object named ``phrase`` on the other matching object."""

    phrase: str
    text: str


Correction = Shift | UseOther


def _sentences(text: str) -> list[str]:
    parts = re.split(r";|\.(?=\s|$)|\s+and\s+|\n", text.strip().lower())
    return [re.sub(r"\s+", " ", p).strip(" ,") for p in parts if p.strip(" ,")]


def parse_feedback(text: str) -> list[Correction]:
    """The corrections in ``text``; an unrecognised sentence raises GroundingError."""
    corrections: list[Correction] = []
    for sentence in _sentences(text):
        other = _OTHER.match(sentence)
        if other:
            corrections.append(UseOther(other["phrase"].strip(), sentence))
            continue
        match = next((m for m in (p.match(sentence) for p in _SHIFT) if m), None)
        if match is None:
            raise GroundingError(
                f"cannot apply feedback {sentence!r} with the geometric grounder; it accepts: "
                + FORMS,
                hint="or give a structured edit: gta2 edit RUN --stage grounding <kp>=x,y,z",
            )
        amount = to_si_amount(match["n"], match["unit"], "length")
        offset = tuple(amount * c for c in direction_vector(match["dir"], too=bool(match["too"])))
        corrections.append(Shift(match["kp"].replace("-", "_"), offset, sentence))  # type: ignore[arg-type]
    if not corrections:
        raise GroundingError("empty feedback; it accepts: " + FORMS)
    return corrections


def shifted(position: tuple[float, float, float], shift: Shift) -> tuple[float, float, float]:
    """A position moved by a shift."""
    p = np.array(position) + np.array(shift.offset_m)
    return (float(p[0]), float(p[1]), float(p[2]))
