"""The refinement critic's rules: which phrase for which stopped step."""

from __future__ import annotations

import pytest

from clients.bench.critic import execution_phrase


@pytest.mark.parametrize(
    ("reason", "phrase"),
    [
        ("step 14 lower_letter_block_b timed out", "release higher"),
        ("step 29 move_toy_block_over_pink_container timed out", "more clearance"),
        ("step 3 sweep_trash_1_to_dustpan_lip timed out", "slower"),
        ("step 6 pour_into_box aborted: robot clamped: force 30.3 > 30.0 N", "slower"),
        ("robot sim0 stopped answering", "slower"),
    ],
)
def test_the_stopped_step_picks_the_phrase(reason, phrase):
    assert execution_phrase(reason) == phrase
