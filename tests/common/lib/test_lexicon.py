"""General English from the dictionary package: words, their commonness, one-letter fixes."""

from __future__ import annotations

from common.lib.lexicon import common_fixes, is_common_word, is_word, occurrences, swapped


def test_words_are_told_from_non_words_in_any_case():
    assert is_word("lamp") and is_word("LAMP") and is_common_word("Bread")
    assert not is_word("LQMP") and occurrences("LQMP") == 0


def test_commoner_words_occur_more_often():
    assert occurrences("CUP") > occurrences("CUSP") > 0


def test_common_fixes_list_every_position_that_spells_a_common_word():
    assert swapped("CAT", 0, "b") == "BAT"
    assert common_fixes("CXT", "A") == [1]
    assert common_fixes("PIN", "E") == [1, 2]  # PEN and PIE: a scene must not show this
    assert common_fixes("CAT", "C") == []  # already that letter everywhere it would go
