"""One vocabulary: the keypoint words the prompts teach are exactly those the Vision Module
accepts.

Every keypoint a prompt names (in its prose or its JSON examples) must be one the grounder
parses, and every word the grounder accepts must be in the prompts. A prompt that suggests
a part word the grounder would reject (``cup_lid_center``) fails here, before a model
writes it into a skill.
"""

from __future__ import annotations

import re

import pytest

from common.contracts.errors import GroundingError
from common.lib.perception.keypoint_names import all_words, parse_part, split_keypoint
from services.agents.prompting import CONVENTIONS, AgentInputs, build_request, library_sections
from services.agents.roles import ROLES
from tests.support.samples import decomposition, lifted_skill, observation_sample

EXAMPLE_LABELS = (
    "ball", "basket", "white bowl", "red scribble", "table", "drawer", "tie",
    "iron", "knife", "brush",
)  # fmt: skip
"""The objects the prompts' examples are about (an example naming another object adds it)."""

_PROSE = re.compile(r"`([a-z][a-z0-9-]*(?:_[a-z0-9-]+)+)`")
_FEATURE_FIELD = re.compile(r'"(?:control|reference|center|origin|axis|about)":\s*"([^"$]+)"')
_INNER = re.compile(r"[a-z][a-z0-9-]*(?:_[a-z0-9-]+)+")
_FIXED = ("eef_", "world_")
_FORMS = ("surface_normal", "edge_tangent")


def named_keypoints(text: str) -> set[str]:
    """The keypoint names in ``text``: ``a_b…`` words in backticks and the keypoints inside
    the feature fields of its JSON examples, except the fixed frames (``eef_tcp``,
    ``world_x``) and the feature forms' own names."""
    found = set(_PROSE.findall(text))
    for feature in _FEATURE_FIELD.findall(text):
        found.update(_INNER.findall(feature))
    return {name for name in found if not name.startswith(_FIXED) and name not in _FORMS}


def rejected_keypoints(text: str) -> dict[str, str]:
    """Each keypoint named in ``text`` that the grounder would reject → why."""
    rejected = {}
    for name in sorted(named_keypoints(text)):
        try:
            split = split_keypoint(name, EXAMPLE_LABELS, all_words())
            parse_part(split.part_words, keypoint=name)
        except GroundingError as exc:
            rejected[name] = exc.message
    return rejected


def sample_inputs() -> AgentInputs:
    return AgentInputs(
        instruction="Put the ball into the basket",
        observation=observation_sample(),
        decomposition=decomposition(),
        lifted_skill=lifted_skill(),
    )


TEACHING = ("skill_generator", "parameter_setter")
"""The roles whose prompts write features (the Task Decomposer's names subtasks only; it
reads the same library, checked on its own)."""


def prompt_texts() -> dict[str, str]:
    """The shared library, and the system prompt of each role that writes features, as a
    provider would send it (the user message carries the run's inputs)."""
    inputs = sample_inputs()
    library = library_sections()
    texts = {"library": library["feature_vocabulary"] + "\n" + library["controller_library"]}
    for role in TEACHING:
        texts[role] = build_request(role, inputs).system
    return texts


@pytest.mark.parametrize("role", ["library", *TEACHING])
def test_every_keypoint_a_prompt_names_is_one_the_grounder_accepts(role):
    text = prompt_texts()[role]
    assert len(named_keypoints(text)) >= 6, "the check must see the prompt's examples"
    assert rejected_keypoints(text) == {}


def test_a_part_word_the_grounder_rejects_is_caught():
    text = library_sections()["feature_vocabulary"]
    spoiled = text + "\nUseful parts include the lid: `basket_lid_center`, `ball_button`."
    rejected = rejected_keypoints(spoiled)
    assert set(rejected) == {"basket_lid_center", "ball_button"}
    assert "unknown part or location 'lid'" in rejected["basket_lid_center"]
    assert "unknown part or location 'button'" in rejected["ball_button"]


def test_every_word_the_grounder_accepts_is_in_the_prompts():
    vocabulary = library_sections()["feature_vocabulary"]
    missing = [word for word in all_words() if f"`{word}`" not in vocabulary]
    assert missing == []
    for role in ROLES:
        assert vocabulary in build_request(role, sample_inputs()).system, role


def test_every_execution_convention_and_the_turn_limit_reach_the_prompts():
    for role in ROLES:
        system = build_request(role, sample_inputs()).system
        for convention in CONVENTIONS:
            assert convention in system, (role, convention[:40])
    limits = build_request("parameter_setter", sample_inputs()).system
    assert "one step turns the gripper through at most 3.2 rad" in limits
