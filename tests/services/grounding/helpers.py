"""Small builders shared by the grounding tests."""

from __future__ import annotations

from common.contracts.controllers import AxisAlign, PosAlign
from common.contracts.features import is_keypoint, parse_feature
from common.contracts.skill import LiftedSkill, LiftedStep


def skill_for(features: list[str]) -> LiftedSkill:
    """A one-step lifted skill whose controllers read exactly ``features``."""
    controllers = []
    for text in features:
        if is_keypoint(parse_feature(text)):
            controllers.append(PosAlign(control="eef_tcp", reference=text))
        else:
            controllers.append(AxisAlign(control="eef_z", reference=text))
    return LiftedSkill(steps=[LiftedStep(subtask="ground", controllers=controllers)])
