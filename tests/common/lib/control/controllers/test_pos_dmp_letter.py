"""PosDMPLetter: a letter is written upright from its lower-left origin."""

from __future__ import annotations

import numpy as np

from common.lib.control.controllers.pos_dmp_letter import (
    PosDMPLetter,
    PosDMPLetterController,
)
from tests.common.lib.control.helpers import features_at, table


def test_letter_is_written_upright_from_its_lower_left_origin():
    entries = table(paper_sheet_corner=((0.5, 0.1, 0.0), "paper"))
    features = features_at(entries, tcp=(0.55, 0.1, 0.0))  # at the top of the L
    spec = PosDMPLetter(origin="paper_sheet_corner", axis="world_z", letter="L", height=0.05)
    controller = PosDMPLetterController(spec, "1:PosDMPLetter", features, duration_s=4.0)
    path = controller.path()
    np.testing.assert_allclose(path[0], [0.55, 0.1, 0.0], atol=1e-9)  # up = +x
    np.testing.assert_allclose(path[-1], [0.5, 0.1 - 0.03, 0.0], atol=5e-4)  # right = -y
    assert np.min(np.linalg.norm(path - [0.5, 0.1, 0.0], axis=1)) < 1e-3  # the corner


def test_a_letter_lists_itself_and_needs_a_positive_height():
    spec = PosDMPLetter(origin="paper_sheet_corner", axis="world_z", letter="s", height=0.04)
    assert spec.listing(str) == (
        "PosDMPLetter(eef_tcp writes 'S' 0.040 m tall from paper_sheet_corner, plane ⟂ world_z)"
    )
    assert spec.check() is None
    assert spec.model_copy(update={"height": 0.0}).check() == "height must be > 0 m, got 0.0"
