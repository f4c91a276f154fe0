"""Task-axis feature definitions (Table I of the paper) and their textual forms.

A feature definition names a point or a direction without its metric value. Every definition
has exactly one canonical textual form, which is what artifacts store and what agents write:

======================  =========================================================
text                    meaning
======================  =========================================================
``eef_tcp``             tool centre point of the end effector
``<object>_<part>_<location>``
                        a keypoint on an object, e.g. ``ball_body_center``,
                        ``red_scribble_middle_center``, ``basket_inside_bottom``;
                        lower case, words joined by ``_``, combined locations by ``-``
                        (``table_surface_front-left``). Which tokens name the object
                        is decided by the Vision Module against the visible labels.
``eef_x|eef_y|eef_z``   end-effector axes: orthogonal, pinch (finger closing), approach
``world_x|world_y|world_z``
                        robot base axes: x away from the robot (front), y to its
                        left, z up (right-handed)
``surface_normal(k)``   unit normal of the surface at keypoint k, pointing out of it
``edge_tangent(k)``     unit tangent of the object edge nearest keypoint k
``along(k1,k2)``        unit direction from keypoint k1 to keypoint k2
``crossprod(a1,a2)``    unit vector a1 × a2
``-a``                  the opposite direction of axis a
======================  =========================================================

``parse_feature`` turns text into a typed definition and ``str(definition)`` prints it back;
the round trip is exact for canonical text.

This module is the wire view of the vocabulary: each kind lives, with its run-time and
compile-time rules, in one module of :mod:`common.lib.control.features`, which this module
re-exports (the one place where ``common.contracts`` imports ``common.lib``; see that
package's docstring).
"""

from __future__ import annotations

from common.lib.control import features as _vocabulary
from common.lib.control.features import *  # noqa: F403  (named once, in the package's __all__)

__all__ = _vocabulary.__all__
