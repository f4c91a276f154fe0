"""Shipped DMP demonstrations: a spiral and the letters A–Z (2-D, unit-sized, uniform in time).

The data files are generated once by :mod:`common.lib.control.demos.generate` (which documents
their frames) and committed. :func:`demo` loads one; :func:`fitted` returns its DMP, fitted
once per process.
"""

from __future__ import annotations

import json
import string
from functools import cache
from pathlib import Path

import numpy as np

from common.contracts.errors import ValidationFailedError
from common.lib.control.dmp import DMP

DEMO_DIR = Path(__file__).resolve().parent
LETTERS = tuple(string.ascii_uppercase)
DEMO_NAMES = ("spiral", *(f"letter_{c}" for c in LETTERS))
N_BASIS = 150


@cache
def _file(name: str) -> dict:
    return json.loads((DEMO_DIR / name).read_text())


def demo(name: str) -> np.ndarray:
    """The demonstration ``spiral`` or ``letter_<A-Z>`` as an (n × 2) array."""
    if name == "spiral":
        return np.array(_file("spiral.json")["points"], dtype=float)
    letter = name.removeprefix("letter_").upper()
    if name.startswith("letter_") and letter in LETTERS:
        return np.array(_file("letters.json")["letters"][letter], dtype=float)
    raise ValidationFailedError(
        f"unknown demonstration {name!r}; valid: spiral, letter_A … letter_Z"
    )


@cache
def fitted(name: str) -> DMP:
    """The DMP fitted to demonstration ``name`` (cached per process)."""
    return DMP.fit(demo(name), n_basis=N_BASIS)
