"""A block whose letter could not be read does not stop the typo from being found when every
letter it could carry leads to the same swap, and stops it when they do not (the letter is
never guessed). The scene is the fix_typo view of seed 0 with labels taken off blocks, as a
detector that read no letter there would list them.

The simulator's ground truth is read here, for the tests only.
"""

from __future__ import annotations

import pytest

from common.contracts.errors import AgentError
from services.agents.heuristic.measure import SceneMeasure
from services.agents.heuristic.typo import find_typo, letter_of
from services.sim_robot.sim import SimRobot
from tests.services.agents.scenes import RenderedScene, render


@pytest.fixture(scope="module")
def scene() -> RenderedScene:
    with SimRobot() as robot:
        return render(robot, "fix_typo", seed=0)


def _unread(scene: RenderedScene, *letters: str):
    """The observation with the blocks of ``letters`` listed as ``block N`` (no letter)."""
    labels = dict(scene.observation.labels)
    for segment_id, label in labels.items():
        if letter_of(label) in letters:
            labels[segment_id] = f"block {segment_id}"
    return scene.observation.model_copy(update={"labels": labels})


def _a_right_row_letter(scene: RenderedScene) -> str:
    truth = scene.truth
    return next(c for i, c in enumerate(truth.word) if i != truth.typo_index)


def test_the_swap_is_found_around_an_unread_block_in_the_row(scene):
    truth = scene.truth
    typo = find_typo(SceneMeasure(_unread(scene, _a_right_row_letter(scene))))
    assert letter_of(typo.wrong) == truth.wrong
    assert letter_of(typo.spare) == truth.word[truth.typo_index]
    assert typo.word == truth.word
    assert "?" in typo.shown


def test_the_wrong_block_need_not_be_read_to_be_swapped(scene):
    truth = scene.truth
    typo = find_typo(SceneMeasure(_unread(scene, truth.wrong)))
    assert not letter_of(typo.wrong)
    assert letter_of(typo.spare) == truth.word[truth.typo_index]
    assert typo.word == truth.word


def test_unread_blocks_that_leave_the_swap_open_are_an_error(scene):
    truth = scene.truth
    observation = _unread(scene, truth.wrong, truth.word[truth.typo_index])
    with pytest.raises(AgentError, match=r"could not be read with confidence.*do not guess"):
        find_typo(SceneMeasure(observation))
