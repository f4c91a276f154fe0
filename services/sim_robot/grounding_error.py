"""How far the pipeline's grounding is from the simulator's truth (the benchmark's evaluator;
the pipeline never sees this).

Measured features are the keypoints and axes the Vision Module estimated from the image
(methods ``geometric``, ``vlm_pointing``, ``normal_fit``, ``edge_fit``); robot-state, fixed,
derived and edited features are exact by construction and skipped. Each is matched to the
true feature of the same name, else — names follow the detector's words, the truth the
scene's (``nut_top_center`` vs ``black_nut_top_center``) — to the nearest true feature of
the same type; a numbered instance (``trash_1_body_center``) to the nearest instance of its
kind, as the pipeline's numbers are not the scene's. A keypoint's type is its part (the
name's last two words, ``top_center``); an axis's its function (``surface_normal``). Axes
are compared as lines (sign-free).

Results go into ``Evaluation.metrics`` as ``keypoint_error_m/<type>/<name>`` (metres) and
``axis_error_deg/<type>/<name>`` (degrees).
"""

from __future__ import annotations

import numpy as np

from common.contracts.grounding import Grounding
from common.contracts.outcome import AXIS_ERROR_METRIC, KEYPOINT_ERROR_METRIC

MEASURED = frozenset({"geometric", "vlm_pointing", "normal_fit", "edge_fit"})


def keypoint_type(name: str) -> str:
    """``"black_nut_top_center"`` → ``"top_center"`` (a one-word name is its own type)."""
    words = name.split("_")
    return "_".join(words[-2:]) if len(words) > 2 else name


def axis_type(name: str) -> str:
    """``"surface_normal(drawer_front_center)"`` → ``"surface_normal"``."""
    return name.split("(", 1)[0]


def grounding_errors(
    grounding: Grounding,
    true_keypoints: dict[str, np.ndarray],
    true_axes: dict[str, np.ndarray],
) -> dict[str, float]:
    """Metric name → error of every measured feature of ``grounding`` that has a truth."""
    errors: dict[str, float] = {}
    for name, keypoint in grounding.keypoints.items():
        if keypoint.evidence.method not in MEASURED:
            continue
        kind = keypoint_type(name)
        position = np.asarray(keypoint.position, dtype=float)
        truth = _match(name, kind, true_keypoints, keypoint_type)
        if truth:
            distance = min(float(np.linalg.norm(position - true_keypoints[t])) for t in truth)
            errors[f"{KEYPOINT_ERROR_METRIC}{kind}/{name}"] = distance
    for name, axis in grounding.axes.items():
        if axis.evidence.method not in MEASURED:
            continue
        kind = axis_type(name)
        vector = np.asarray(axis.vector, dtype=float)
        truth = _match(name, kind, true_axes, axis_type)
        if truth:
            errors[f"{AXIS_ERROR_METRIC}{kind}/{name}"] = min(
                _line_angle_deg(vector, true_axes[t]) for t in truth
            )
    return errors


def _match(name: str, kind: str, truth: dict[str, np.ndarray], type_of) -> list[str]:
    """The true feature of ``name``, else every true feature of its type. A numbered
    instance (``trash_1_body_center``) is matched to every instance of its kind: the
    pipeline numbers them left to right in the image, the scene in its own order, so the
    same number may be another object."""
    words = name.split("_")
    numbered = [i for i, word in enumerate(words) if word.isdigit()]
    if numbered:
        i = numbered[0]
        head, tail = "_".join(words[:i]) + "_", "_" + "_".join(words[i + 1 :])
        same_kind = [
            t
            for t in truth
            if t.startswith(head) and t.endswith(tail) and t[len(head) : -len(tail)].isdigit()
        ]
        if same_kind:
            return same_kind
    if name in truth:
        return [name]
    return [t for t in truth if type_of(t) == kind]


def _line_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = abs(float(np.dot(a, b))) / (float(np.linalg.norm(a) * np.linalg.norm(b)) or 1.0)
    return float(np.degrees(np.arccos(min(1.0, cos))))
