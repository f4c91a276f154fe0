"""The 14 task scenes of DESIGN §8 and their registry (catalogue: ``../TASKS.md``)."""

from __future__ import annotations

from types import MappingProxyType

from common.contracts.errors import NotFoundError, did_you_mean
from services.sim_robot.scenes.base import Scene, SceneObject, Tool
from services.sim_robot.scenes.containers import BallBasket, BallBasketObstacle, SeparateObjects
from services.sim_robot.scenes.furniture import CloseDrawer, CubeDrawer, Microwave, PhoneCall
from services.sim_robot.scenes.manipulation import FixTypo, Pour, UnscrewNut
from services.sim_robot.scenes.sweep import Sweep
from services.sim_robot.scenes.tools import Cut, EraseScribble, IronTie

_ALL: tuple[type[Scene], ...] = (
    BallBasket,
    CubeDrawer,
    PhoneCall,
    IronTie,
    SeparateObjects,
    CloseDrawer,
    Pour,
    BallBasketObstacle,
    EraseScribble,
    Microwave,
    FixTypo,
    UnscrewNut,
    Cut,
    Sweep,
)

SCENES: MappingProxyType[str, type[Scene]] = MappingProxyType({s.name: s for s in _ALL})
"""Scene name → scene class, in the order of DESIGN §8."""


def scene_class(name: str) -> type[Scene]:
    """The scene class registered as ``name``; unknown names list the valid ones."""
    if name not in SCENES:
        raise NotFoundError(f"unknown scene {name!r}" + did_you_mean(name, SCENES))
    return SCENES[name]


__all__ = ["SCENES", "Scene", "SceneObject", "Tool", "scene_class"]
