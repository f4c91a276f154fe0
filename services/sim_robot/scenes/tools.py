"""Tool-in-hand tasks on a surface: ``iron_tie``, ``erase_scribble``, ``cut``.

The tool is mounted in the gripper (:mod:`.tool_mount`). Contact-driven task state (ironed
cells, wiped cells, cut strips) is updated by ``monitor`` from contact forces between the
tool's working geom and the target.
"""

from __future__ import annotations

import mujoco
import numpy as np

from common.contracts.outcome import Evaluation
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene, Tool
from services.sim_robot.scenes.tool_mount import (
    HANDLE_HALF,
    mount_tool,
    mount_z,
    tool_part,
    tool_payload,
)
from services.sim_robot.world import TOOL_FACE_FRICTION_TIMECONST_S, add_sliding_pair

ERASER_BOARD_FRICTION = 0.4  # felt on a whiteboard


class _StripTask(Scene):
    """Shared bookkeeping: cells (world points) that a tool face marks under contact force."""

    monitor_every = 5
    force_window_n: tuple[float, float] = (2.0, 1e9)

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.face_geom = model.geom(self.face_geom_name).id
        self.target_geoms = parts.body_geoms(model, self.target_body)
        self.marked = np.zeros(len(self.cells_local), dtype=bool)

    def start_episode(self) -> None:
        self.marked[:] = False

    def cells_world(self) -> np.ndarray:
        """Cell centres in the base frame (m)."""
        pos, rot = (
            parts.body_pos(self.data, self.target_body),
            parts.body_rot(self.data, self.target_body),
        )
        return self.cells_local @ rot.T + pos

    def face_force(self) -> float:
        return parts.contact_force(self.model, self.data, {self.face_geom}, self.target_geoms)

    def monitor(self) -> None:
        force = self.face_force()
        lo, hi = self.force_window_n
        if not lo <= force <= hi:
            return
        data = self.data
        centre = data.geom_xpos[self.face_geom]
        rot = data.geom_xmat[self.face_geom].reshape(3, 3)
        half = self.model.geom_size[self.face_geom]
        local = (self.cells_world() - centre) @ rot
        under = (np.abs(local[:, 0]) <= half[0]) & (np.abs(local[:, 1]) <= half[1])
        under &= np.abs(local[:, 2]) <= half[2] + 0.01
        newly = under & ~self.marked
        if newly.any():
            self.marked |= newly
            self.on_marked(np.flatnonzero(newly))

    def on_marked(self, cells: np.ndarray) -> None:
        """Hook: cells just marked (e.g. hide wiped scribble cells)."""

    def fraction(self) -> float:
        return float(self.marked.mean()) if len(self.marked) else 0.0

    def face_bottom(self) -> np.ndarray:
        """Centre of the working face's bottom (its +z side in the tool frame), base frame."""
        data = self.data
        rot = data.geom_xmat[self.face_geom].reshape(3, 3)
        return data.geom_xpos[self.face_geom] + rot[:, 2] * self.model.geom_size[self.face_geom][2]

    def script_success(self) -> None:
        self.marked[:] = True
        self.on_marked(np.arange(len(self.marked)))


class IronTie(_StripTask):
    """An iron in hand and a tie (flat strip) lying roughly along world y."""

    name = "iron_tie"
    instructions = (
        "Iron the tie",
        "Press the iron along the whole tie",
        "Run the iron over the tie from one end to the other",
        "Smooth out the tie with the iron",
    )
    predicate = (
        "the iron's sole covered at least 80% of the tie's length while pressing "
        "with a contact force between 2 and 15 N"
    )
    force_window_n = (2.0, 15.0)
    face_geom_name = "iron_sole"
    target_body = "tie"

    def build(self, spec) -> None:
        rng = self.rng
        iron = mount_tool(spec, "iron", [0.2, 0.2, 0.22, 1])
        tool_part(iron, "iron_neck", [0.01, 0.01, 0.012], [0, 0, 0.022], [0.2, 0.2, 0.22, 1], 0.05)
        tool_part(
            iron,
            "iron_sole",
            [0.06, 0.035, 0.018],
            [0, 0, 0.052],
            [0.75, 0.75, 0.8, 1],
            0.6,
            friction=0.15,
        )
        self.tool = Tool(
            "iron",
            tool_payload(
                [(0.05, (0, 0, -0.01)), (0.05, (0, 0, 0.022)), (0.6, (0, 0, 0.052))], mount_z(spec)
            ),
            HANDLE_HALF[1],
        )
        self.length = self.scaled(float(rng.uniform(0.36, 0.42)))
        self.width = self.scaled(float(rng.uniform(0.05, 0.08)))
        yaw = float(np.pi / 2 + rng.uniform(-0.44, 0.44))
        pos = [self.draw((0.5, 0.58), (0.45, 0.62)), self.draw((-0.04, 0.04), (-0.1, 0.1)), 0.0]
        colours = {
            "navy": (0.1, 0.15, 0.45),
            "red": (0.7, 0.08, 0.1),
            "green": (0.1, 0.45, 0.2),
            "purple": (0.45, 0.15, 0.55),
        }
        _, rgba = parts.pick_colour(rng, colours)
        tie = parts.static_body(spec, "tie", pos, parts.yaw_quat(yaw))
        parts.geom(
            tie,
            "tie_geom",
            parts.BOX,
            [self.length / 2, self.width / 2, 0.002],
            rgba,
            pos=[0, 0, 0.002],
            friction=0.3,
        )
        for surface in ("tie_geom", "table_top"):  # the sole glides (world.SLIDING_SOLREF)
            add_sliding_pair(
                spec,
                "iron_sole",
                surface,
                friction=0.3,
                friction_timeconst_s=TOOL_FACE_FRICTION_TIMECONST_S,
            )
        n = 40
        xs = (np.arange(n) + 0.5) / n * self.length - self.length / 2
        self.cells_local = np.column_stack([xs, np.zeros(n), np.full(n, 0.004)])
        self.add_object("iron", "iron")
        self.add_object("tie", "tie")

    def evaluate(self) -> Evaluation:
        covered = self.fraction()
        return self.result(
            covered >= 0.8, {"covered_fraction": covered, "sole_force_n": self.face_force()}
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        ends = [
            parts.local_to_world(self.data, "tie", [s * self.length / 2, 0, 0.004]) for s in (-1, 1)
        ]
        ends.sort(key=lambda p: p[1])
        return {
            "iron_sole_center": self.face_bottom(),
            "tie_left_end": ends[1],
            "tie_right_end": ends[0],
            "tie_surface_center": parts.local_to_world(self.data, "tie", [0, 0, 0.004]),
        }


class EraseScribble(_StripTask):
    """An eraser in hand; a whiteboard (tilted up to 15°) with a red scribble on it."""

    name = "erase_scribble"
    instructions = (
        "Erase the red scribble",
        "Wipe the red scribble off the whiteboard",
        "Clean the red marks off the board with the eraser",
        "Rub out the red scribble",
    )
    predicate = "at least 90% of the red scribble's cells wiped by the eraser pressing on the board"
    force_window_n = (1.5, 1e9)
    face_geom_name = "eraser_felt"
    target_body = "whiteboard"

    def build(self, spec) -> None:
        rng = self.rng
        eraser = mount_tool(spec, "eraser", [0.15, 0.3, 0.7, 1])
        tool_part(
            eraser,
            "eraser_felt",
            [0.05, 0.025, 0.018],
            [0, 0, 0.028],
            [0.35, 0.35, 0.38, 1],
            0.08,
            friction=0.6,
        )
        self.tool = Tool(
            "eraser",
            tool_payload([(0.05, (0, 0, -0.01)), (0.08, (0, 0, 0.028))], mount_z(spec)),
            HANDLE_HALF[1],
        )
        self.tilt = float(rng.uniform(0.0, np.radians(15)))
        self.board_half = (0.14, 0.2, 0.006)
        pos = [
            self.draw((0.5, 0.56), (0.46, 0.6)),
            self.draw((-0.05, 0.05), (-0.1, 0.1)),
            self.board_half[2] + np.sin(self.tilt) * self.board_half[0],
        ]
        board = parts.static_body(
            spec, "whiteboard", pos, parts.axis_angle_quat([0, 1, 0], -self.tilt)
        )
        parts.geom(
            board,
            "whiteboard_geom",
            parts.BOX,
            list(self.board_half),
            [0.97, 0.97, 0.97, 1],
            friction=0.4,
        )
        add_sliding_pair(
            spec,
            "eraser_felt",
            "whiteboard_geom",
            friction=ERASER_BOARD_FRICTION,
            friction_timeconst_s=TOOL_FACE_FRICTION_TIMECONST_S,
        )
        self.cells_local = self._scribble_cells(
            board, "red_scribble", [0.85, 0.05, 0.05, 1], offset_y=float(rng.uniform(-0.06, 0.06))
        )
        self.add_object("eraser", "eraser")
        self.add_object("whiteboard", "whiteboard")
        self.add_object("red_scribble", "red scribble")
        if rng.random() < 0.5:
            side = 1.0 if np.mean(self.cells_local[:, 1]) < 0 else -1.0
            self._scribble_cells(
                board, "blue_scribble", [0.1, 0.2, 0.85, 1], offset_y=side * 0.13, scale=0.5
            )
            self.add_object("blue_scribble", "blue scribble")

    def _scribble_cells(
        self, board, name: str, rgba, offset_y: float, scale: float = 1.0
    ) -> np.ndarray:
        """A wavy stroke of 1 cm cells on the board surface; returns their local centres."""
        rng = self.rng
        t = np.linspace(0, 1, 200)
        phase, freq = rng.uniform(0, 2 * np.pi), rng.uniform(2.0, 3.5)
        xs = (t - 0.5) * 0.12 * scale + rng.uniform(-0.03, 0.03)
        ys = offset_y + 0.025 * scale * np.sin(2 * np.pi * freq * t + phase)
        cells = np.unique(np.round(np.column_stack([xs, ys]) / 0.01).astype(int), axis=0)
        z = self.board_half[2] + 0.0006
        body = board.add_body(name=name, pos=[0, 0, 0])
        self._cell_geoms = getattr(self, "_cell_geoms", {})
        names = []
        for i, (cx, cy) in enumerate(cells):
            geom_name = f"{name}_cell{i}"
            body.add_geom(
                name=geom_name,
                type=parts.BOX,
                size=[0.005, 0.005, 0.0005],
                pos=[cx * 0.01, cy * 0.01, z],
                rgba=list(rgba),
                **parts.VISUAL_ONLY,
            )
            names.append(geom_name)
        self._cell_geoms[name] = names
        return np.column_stack([cells * 0.01, np.full(len(cells), z)])

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.red_geom_ids = np.array([model.geom(n).id for n in self._cell_geoms["red_scribble"]])
        self._visible_group = int(model.geom_group[self.red_geom_ids[0]])

    def start_episode(self) -> None:
        super().start_episode()
        self.model.geom_group[self.red_geom_ids] = self._visible_group

    def on_marked(self, cells: np.ndarray) -> None:
        self.model.geom_group[self.red_geom_ids[cells]] = parts.HIDDEN_GROUP

    def evaluate(self) -> Evaluation:
        wiped = self.fraction()
        return self.result(
            wiped >= 0.9,
            {
                "wiped_fraction": wiped,
                "cells": len(self.marked),
                "eraser_force_n": self.face_force(),
            },
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        remaining = self.cells_world()[~self.marked] if (~self.marked).any() else self.cells_world()
        return {
            "eraser_bottom_center": self.face_bottom(),
            "red_scribble_surface_center": remaining.mean(axis=0),
        }

    def ground_truth_axes(self) -> dict[str, np.ndarray]:
        return {
            "surface_normal(red_scribble_surface_center)": parts.body_rot(self.data, "whiteboard")[
                :, 2
            ]
        }


class Cut(_StripTask):
    """A knife in hand; a block of dough on a cutting board."""

    name = "cut"
    instructions = (
        "Cut the dough with the knife in hand",
        "Slice through the dough with the knife",
        "Use the knife to cut the dough in two",
        "Cut the dough across with the knife",
    )
    predicate = (
        "the blade's edge passed through the dough's full height (down to the board) "
        "along at least 80% of its width"
    )
    face_geom_name = "knife_blade"
    target_body = "cutting_board"  # the blade's edge ends on the board below the dough

    def build(self, spec) -> None:
        rng = self.rng
        knife = mount_tool(spec, "knife", [0.1, 0.1, 0.1, 1])
        tool_part(
            knife,
            "knife_blade",
            [0.075, 0.001, 0.03],
            [0.03, 0, 0.04],
            [0.8, 0.82, 0.85, 1],
            0.08,
            friction=0.3,
        )
        self.tool = Tool(
            "knife",
            tool_payload([(0.05, (0, 0, -0.01)), (0.08, (0.03, 0, 0.04))], mount_z(spec)),
            HANDLE_HALF[1],
        )
        pos = [self.draw((0.5, 0.58), (0.46, 0.62)), self.draw((-0.08, 0.08), (-0.15, 0.15)), 0.0]
        yaw = self.draw((-0.35, 0.35), (-0.6, 0.6))
        board = parts.static_body(spec, "cutting_board", pos, parts.yaw_quat(yaw))
        parts.geom(
            board,
            "cutting_board_geom",
            parts.BOX,
            [0.12, 0.16, 0.008],
            [0.75, 0.55, 0.32, 1],
            pos=[0, 0, 0.008],
            friction=0.5,
        )
        add_sliding_pair(
            spec,
            "knife_blade",
            "cutting_board_geom",
            friction=0.3,
            friction_timeconst_s=TOOL_FACE_FRICTION_TIMECONST_S,
        )
        self.dough_half = (
            self.scaled(float(rng.uniform(0.03, 0.045))),
            self.scaled(float(rng.uniform(0.045, 0.06))),
            self.scaled(float(rng.uniform(0.015, 0.025))),
        )
        dough = board.add_body(name="dough", pos=[0, 0, 0.016])
        dough.add_geom(
            name="dough_geom",
            type=parts.BOX,
            size=list(self.dough_half),
            pos=[0, 0, self.dough_half[2]],
            rgba=[0.96, 0.87, 0.65, 1],
            **parts.VISUAL_ONLY,
        )
        n = 12
        ys = (np.arange(n) + 0.5) / n * 2 * self.dough_half[1] - self.dough_half[1]
        self.cells_local = np.column_stack([np.zeros(n), ys, np.zeros(n)])
        self.add_object("knife", "knife")
        self.add_object("dough", "dough")
        self.add_object("cutting_board", "cutting board")

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.knife_id = model.body("knife").id

    def monitor(self) -> None:
        """A strip is cut when the edge, inside the dough's footprint, reaches its bottom."""
        data, model = self.data, self.model
        rot = data.geom_xmat[self.face_geom].reshape(3, 3)
        half = model.geom_size[self.face_geom]
        edge = data.geom_xpos[self.face_geom] + rot[:, 2] * half[2]
        samples = edge + np.outer(np.linspace(-1, 1, 21) * half[0], rot[:, 0])
        local = (samples - parts.body_pos(data, "dough")) @ parts.body_rot(data, "dough")
        hx, hy, hz = self.dough_half
        inside = (np.abs(local[:, 0]) <= hx) & (np.abs(local[:, 1]) <= hy)
        in_dough = inside & (local[:, 2] <= 2 * hz)
        through = inside & (local[:, 2] <= 0.003)
        for y in local[through, 1]:
            self.marked[np.abs(self.cells_local[:, 1] - y) <= hy / len(self.marked) * 1.5] = True
        # dough resists the blade: viscous drag while the edge is inside it
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self.knife_id, velocity, 0)
        data.xfrc_applied[self.knife_id, :3] = -25.0 * velocity[3:] if in_dough.any() else 0.0

    def evaluate(self) -> Evaluation:
        cut = self.fraction()
        return self.result(cut >= 0.8, {"cut_fraction": cut})

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        _, hy, hz = self.dough_half
        ends = [parts.local_to_world(self.data, "dough", [0, s * hy, hz]) for s in (-1, 1)]
        ends.sort(key=lambda p: p[1])
        return {
            "knife_edge_center": self.face_bottom(),
            "dough_top_center": parts.local_to_world(self.data, "dough", [0, 0, 2 * hz]),
            "dough_left_end": ends[1],
            "dough_right_end": ends[0],
        }

    def ground_truth_axes(self) -> dict[str, np.ndarray]:
        rot = self.data.geom_xmat[self.face_geom].reshape(3, 3)
        return {"edge_tangent(knife_edge_center)": rot[:, 0].copy()}
