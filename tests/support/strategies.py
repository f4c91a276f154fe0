"""Hypothesis strategies shared by the numerical tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def unit_vectors(min_norm: float = 0.1) -> st.SearchStrategy[np.ndarray]:
    """Unit 3-vectors, drawn from the cube [-1, 1]³ away from its centre (norm > ``min_norm``)."""
    return (
        st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
        .filter(lambda v: np.linalg.norm(v) > min_norm)
        .map(lambda v: np.array(v) / np.linalg.norm(v))
    )
