"""The robots the store admits work for: alive by liveliness, scenes from their catalogue.

A robot is the instance of the robot driver service (the service that produces the
``observation`` stage, :data:`ROBOT_DRIVER`) whose instance name is the robot id; it is alive
while its liveliness token ``alive/<driver>/<robot_id>`` exists. A driver that simulates its
world lists the scenes it can build in its health reply (``detail["scenes"]``, comma
separated); a driver of a real arm lists none and takes any scene name (a person sets the
scene). The roster is what ``task/submit`` checks a request against, and what tells the store
which robots have been gone long enough for their runs to fail with a stored reason.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from common.contracts.artifact import TaskRequest
from common.contracts.errors import NotFoundError, PeerUnavailableError, did_you_mean
from common.contracts.messages import SCENES_DETAIL, Empty, Health
from common.contracts.stages import SPECS
from common.runtime.bus import Bus

ROBOT_DRIVER = SPECS["observation"].service
"""The service whose instances are robots (their instance name is the robot id)."""


class RobotRoster:
    """Alive robots and their scene catalogues, kept from liveliness and health replies.

    ``clock`` is a monotonic clock in seconds (a parameter so that deadlines are testable).
    """

    def __init__(
        self, bus: Bus, health_timeout_s: float = 2.0, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self._bus = bus
        self._health_timeout_s = health_timeout_s
        self._clock = clock
        self._lock = threading.Lock()
        self._alive: set[str] = set()
        self._gone_since: dict[str, float] = {}
        self._scenes: dict[str, frozenset[str] | None] = {}  # None: takes any scene
        self._started = clock()

    def watch(self) -> None:
        """Follow the drivers' liveliness tokens (history included) from now on."""
        self._bus.watch_alive(self._bus.keys.alive_instances(ROBOT_DRIVER), self._on_token)

    def _on_token(self, key: str, alive: bool) -> None:
        parsed = self._bus.keys.parse_alive(key)
        if parsed is None:
            return
        robot_id = parsed[1]
        with self._lock:
            self._scenes.pop(robot_id, None)  # a restarted driver may offer other scenes
            if alive:
                self._alive.add(robot_id)
                self._gone_since.pop(robot_id, None)
            else:
                self._alive.discard(robot_id)
                self._gone_since[robot_id] = self._clock()

    def alive(self) -> list[str]:
        """The robot ids alive now, sorted."""
        with self._lock:
            return sorted(self._alive)

    def absent_for(self, robot_id: str) -> float:
        """Seconds since ``robot_id`` was last alive (since the store started if never
        seen); 0 while it is alive."""
        with self._lock:
            if robot_id in self._alive:
                return 0.0
            return self._clock() - self._gone_since.get(robot_id, self._started)

    def admit(self, request: TaskRequest) -> None:
        """Raise a named error unless ``request``'s robot is alive and offers its scene."""
        robot_id = request.robot_id
        alive = self.alive()
        if robot_id not in alive:
            alive = self._ask_liveliness()  # tokens declared before watch() may be in flight
        if robot_id not in alive:
            raise PeerUnavailableError(
                f"robot {robot_id!r} is not alive (no liveliness token "
                f"alive/{ROBOT_DRIVER}/{robot_id})"
                + (f"; alive robots: {', '.join(alive)}" if alive else "; no robot is alive"),
                hint="submit to an alive robot, or start this one ('gta2 up' starts robot.ids)",
            )
        scenes = self._catalogue(robot_id)
        if scenes is not None and request.scene not in scenes:
            raise NotFoundError(
                f"robot {robot_id} has no scene {request.scene!r}"
                + did_you_mean(request.scene, scenes),
                hint="scenes are the task suite's (services/sim_robot/TASKS.md)",
            )

    def _ask_liveliness(self) -> list[str]:
        keys = self._bus.alive(self._bus.keys.alive_instances(ROBOT_DRIVER))
        for key in keys:
            self._on_token(key, True)
        return self.alive()

    def _catalogue(self, robot_id: str) -> frozenset[str] | None:
        with self._lock:
            if robot_id in self._scenes:
                return self._scenes[robot_id]
        replies = self._bus.request_all(
            self._bus.keys.health(ROBOT_DRIVER), Empty(), Health, self._health_timeout_s
        )
        health = next(
            (h for h in replies if isinstance(h, Health) and h.instance == robot_id), None
        )
        if health is None:
            return None  # not answering its health now: ask again at the next submission
        listed = health.detail.get(SCENES_DETAIL, "")
        scenes = frozenset(s for s in listed.split(",") if s) or None
        with self._lock:
            if robot_id in self._alive:
                self._scenes[robot_id] = scenes
        return scenes
