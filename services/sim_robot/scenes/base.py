"""The scene framework: one class per task, seeded randomisation, predicate, ground truth.

A :class:`Scene` is built for one seed and sensing condition: ``build`` samples its
parameters from ``self.rng`` (``draw`` widens a range and ``scaled`` varies a size in the
``realistic`` condition, without changing the ``ideal`` draws) and adds bodies to the spec;
after compilation ``bind`` gives it the model and data.
During an episode ``monitor`` runs every ``monitor_every`` physics steps (contact-driven
task state: wiped cells, ironed length, cuts, forbidden contacts, latched buttons).

``ground_truth_keypoints``/``ground_truth_axes``/``script_success`` read or write simulator
state and exist for tests only: the pipeline (agents, Vision Module) never calls them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from common.contracts.outcome import Evaluation
from common.contracts.robot import SensingCondition
from services.sim_robot.robot_model import Payload

SIZE_STREAM = 0x512E
SIZE_JITTER = 0.15  # realistic: object sizes ±15% within a category
Range = tuple[float | np.ndarray | list[float], float | np.ndarray | list[float]]


@dataclass(frozen=True)
class SceneObject:
    """A labelled object: its root body and the name a detector would give it."""

    body: str
    label: str


@dataclass(frozen=True)
class Tool:
    """A tool mounted in the gripper at the start (knife, iron, eraser, brush).

    ``payload`` is what the controller compensates (mass and COM in the flange frame);
    ``grip_half_width_m`` is where the fingers close on its handle.
    """

    body: str
    payload: Payload
    grip_half_width_m: float


class Scene(ABC):
    """One task scene for one seed."""

    name: ClassVar[str]
    instructions: ClassVar[tuple[str, ...]]
    """The paper's instruction first, then paraphrases."""
    predicate: ClassVar[str]
    """The success predicate in words."""
    monitor_every: ClassVar[int] = 0
    """Physics steps between ``monitor`` calls (0: the scene has no monitor)."""
    noslip_iterations: ClassVar[int | None] = None
    """Override of the world's noslip iterations (their cost grows with the contact count)."""

    def __init__(self, seed: int, condition: SensingCondition = "ideal") -> None:
        self.seed = seed
        self.condition = condition
        self.rng = np.random.default_rng(seed)
        self._size_rng = np.random.default_rng([seed, SIZE_STREAM])
        self.objects: list[SceneObject] = []
        self.tool: Tool | None = None
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None

    # --- lifecycle --------------------------------------------------------------------
    @abstractmethod
    def build(self, spec: mujoco.MjSpec) -> None:
        """Sample the scene's parameters and add its bodies (and ``self.objects``)."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Receive the compiled model and its data (override to look up ids; call super)."""
        self._model, self._data = model, data

    def prepare(self) -> None:  # noqa: B027 - optional hook, a no-op by default
        """Set initial joint states (drawer opening, …) before the world settles."""

    def start_episode(self) -> None:  # noqa: B027 - optional hook, a no-op by default
        """Called once the world has settled: reset task monitors."""

    def monitor(self) -> None:  # noqa: B027 - optional hook, a no-op by default
        """Update contact-driven task state (runs every ``monitor_every`` physics steps)."""

    # --- task -------------------------------------------------------------------------
    @abstractmethod
    def evaluate(self) -> Evaluation:
        """The success predicate measured from simulator state."""

    @abstractmethod
    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        """Test only: true 3D keypoints (base frame, m) named as in TASKS.md."""

    def ground_truth_axes(self) -> dict[str, np.ndarray]:
        """Test only: true unit axes (base frame) named as in TASKS.md."""
        return {}

    @abstractmethod
    def script_success(self) -> None:
        """Test only: teleport objects / set task state so that the predicate holds."""

    # --- helpers ----------------------------------------------------------------------
    @property
    def model(self) -> mujoco.MjModel:
        """The compiled model (after ``bind``)."""
        assert self._model is not None, "scene is not bound to a model yet"
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """The simulation data (after ``bind``)."""
        assert self._data is not None, "scene is not bound to a model yet"
        return self._data

    def draw(self, ideal: Range, realistic: Range | None = None) -> float | np.ndarray:
        """One uniform draw from ``self.rng`` over the ``ideal`` range, or over the wider
        ``realistic`` one in that condition (the same draw count: the rest of the scene's
        randomisation is unchanged). Bounds are scalars or arrays (m, rad)."""
        lo, hi = realistic if realistic is not None and self.condition == "realistic" else ideal
        value = self.rng.uniform(lo, hi)
        return float(value) if np.ndim(value) == 0 else value

    def scaled(self, size: float) -> float:
        """A size (m) as drawn in ``ideal``; × U(0.85, 1.15) in ``realistic`` (own stream)."""
        if self.condition != "realistic":
            return size
        return float(size * self._size_rng.uniform(1 - SIZE_JITTER, 1 + SIZE_JITTER))

    def add_object(self, body: str, label: str) -> None:
        """Register a labelled object (one segment per label)."""
        self.objects.append(SceneObject(body, label))

    def free_bodies(self) -> list[int]:
        """Ids of the scene's bodies that move freely (for the settle check)."""
        model = self.model
        return [
            int(model.jnt_bodyid[j])
            for j in range(model.njnt)
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE
        ]

    def result(self, success: bool, metrics: dict[str, float], message: str = "") -> Evaluation:
        """An Evaluation with this scene's predicate text."""
        return Evaluation(
            success=bool(success),
            predicate=self.predicate,
            metrics={k: float(v) for k, v in metrics.items()},
            message=message,
        )
