"""Task-axis controllers (Table II of the paper), lifted or grounded: the wire view.

One class per controller type, discriminated by ``type``. A *lifted* controller may hold
parameter placeholders (``"$hover_height"``) wherever a number goes; a *grounded* controller
(inside a :class:`~common.contracts.program.Program`) holds only numbers. Feature fields are
feature definitions in their textual form (see :mod:`common.contracts.features`).

Numbers are SI in the robot base frame: metres, newtons, radians; ``time`` is normalised
subtask time in [0, 1].

Each controller type lives, with its run-time controller, listing line, compile-time facts
and prompt row, in one module of :mod:`common.lib.control.controllers`; this module
re-exports that vocabulary (contracts import the controller vocabulary from ``common.lib``;
see that package's docstring for why there is no cycle).
"""

from __future__ import annotations

from common.lib.control import controllers as _vocabulary
from common.lib.control.controllers import *  # noqa: F403  (named once, in the package's __all__)

__all__ = _vocabulary.__all__
