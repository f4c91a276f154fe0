"""Tool-in-hand tasks: ``iron_tie``, ``erase_scribble``, ``cut``, ``sweep``.

The tool is mounted in the gripper (a child body of the gripper at the TCP, its handle
between the closed fingers); the controller compensates its mass as a payload. Tool frame =
TCP frame: z = approach (the working face is further along +z), y = pinch, x = y × z.
Contact-driven task state (ironed cells, wiped cells, cut strips) is updated by ``monitor``
from contact forces between the tool's working geom and the target.
"""

from __future__ import annotations

import mujoco
import numpy as np

from common.schema.outcome import Evaluation
from services.sim_robot.robot_model import GRIPPER_BODY, TOOL_MOUNT_SITE, Payload
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene, Tool
from services.sim_robot.world import TOOL_FACE_FRICTION_TIMECONST_S, add_sliding_pair

HANDLE_HALF = (0.015, 0.012, 0.02)  # handle box between the finger pads (x, pinch y, z)
HANDLE_GEOM = {"contype": 0, "conaffinity": 0}  # touches only the fingers, through pairs
FINGER_PADS = ("finger_left_pad", "finger_right_pad")
ERASER_BOARD_FRICTION = 0.4  # felt on a whiteboard


def mount_tool(spec: mujoco.MjSpec, name: str, rgba) -> mujoco.MjsBody:
    """A tool body at the TCP, its handle pinched by the fingers."""
    gripper = spec.body(GRIPPER_BODY)
    mount = next(s for s in spec.sites if s.name == TOOL_MOUNT_SITE)
    body = gripper.add_body(name=name, pos=list(mount.pos))
    body.add_geom(
        name=f"{name}_handle",
        type=parts.BOX,
        size=list(HANDLE_HALF),
        rgba=list(rgba),
        mass=0.05,
        pos=[0, 0, -0.01],
        **HANDLE_GEOM,
    )
    # The tool is welded to the gripper, so MuJoCo's parent filter would drop finger contacts:
    # explicit pairs let the fingers really close on the handle.
    for pad in FINGER_PADS:
        spec.add_pair(
            geomname1=f"{name}_handle",
            geomname2=pad,
            condim=4,
            friction=[1.0, 1.0, 0.01, 0.001, 0.001],
        )
    return body


def tool_part(  # noqa: PLR0917 - a tool part is size, position, colour, mass
    body: mujoco.MjsBody, name: str, size, pos, rgba, mass: float, friction: float = 0.5
) -> mujoco.MjsGeom:
    """A working part of a tool: a box that collides with the world like the robot does."""
    return body.add_geom(
        name=name,
        type=parts.BOX,
        size=list(size),
        pos=list(pos),
        rgba=list(rgba),
        mass=mass,
        friction=[friction, 0.01, 0.0005],
        condim=3,
        **parts.ROBOT_GEOM,
    )


def tool_payload(
    parts_mass: list[tuple[float, tuple[float, float, float]]], mount_z: float
) -> Payload:
    """Payload from (mass kg, position in the tool frame) pairs, as an operator would enter
    it; the tool frame is the flange frame shifted by ``mount_z`` along z."""
    total = sum(m for m, _ in parts_mass)
    com = sum(m * np.asarray(p, dtype=float) for m, p in parts_mass) / total
    com[2] += mount_z
    return Payload(
        mass_kg=total,
        com_flange_m=tuple(float(c) for c in com),
        inertia_kgm2=np.eye(3) * total * 0.002,
    )


def _mount_z(spec: mujoco.MjSpec) -> float:
    return float(next(s for s in spec.sites if s.name == TOOL_MOUNT_SITE).pos[2])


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
                [(0.05, (0, 0, -0.01)), (0.05, (0, 0, 0.022)), (0.6, (0, 0, 0.052))], _mount_z(spec)
            ),
            HANDLE_HALF[1],
        )
        self.length = float(rng.uniform(0.36, 0.42))
        self.width = float(rng.uniform(0.05, 0.08))
        yaw = float(np.pi / 2 + rng.uniform(-0.44, 0.44))
        pos = [float(rng.uniform(0.5, 0.58)), float(rng.uniform(-0.04, 0.04)), 0.0]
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
            tool_payload([(0.05, (0, 0, -0.01)), (0.08, (0, 0, 0.028))], _mount_z(spec)),
            HANDLE_HALF[1],
        )
        self.tilt = float(rng.uniform(0.0, np.radians(15)))
        self.board_half = (0.14, 0.2, 0.006)
        pos = [
            float(rng.uniform(0.5, 0.56)),
            float(rng.uniform(-0.05, 0.05)),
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
            tool_payload([(0.05, (0, 0, -0.01)), (0.08, (0.03, 0, 0.04))], _mount_z(spec)),
            HANDLE_HALF[1],
        )
        pos = [float(rng.uniform(0.5, 0.58)), float(rng.uniform(-0.08, 0.08)), 0.0]
        yaw = float(rng.uniform(-0.35, 0.35))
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
            float(rng.uniform(0.03, 0.045)),
            float(rng.uniform(0.045, 0.06)),
            float(rng.uniform(0.015, 0.025)),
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


DUSTPAN_HALF = (0.07, 0.085)
# The ramp in front of the open lip: a plate whose outer edge lies just below the table top
# (a piece pushed along the table slides onto it instead of stopping at a step) and whose
# slope is still above the floor's top where the floor's edge is (x = half + wall), so the
# piece drops onto the floor instead of hitting its edge. Local frame of the dustpan (m, rad).
RAMP_OUTER_X, RAMP_INNER_X = DUSTPAN_HALF[0] + 0.03, DUSTPAN_HALF[0] - 0.01
RAMP_OUTER_TOP_Z = -0.0002
RAMP_SLOPE_RAD = 0.125
RAMP_HALF_THICKNESS = 0.0015


def _ramp_pose() -> tuple[list[float], list[float], list[float]]:
    """Half size, centre and orientation of the dustpan's ramp (dustpan frame)."""
    length = RAMP_OUTER_X - RAMP_INNER_X
    centre_x = (RAMP_OUTER_X + RAMP_INNER_X) / 2
    top_z = RAMP_OUTER_TOP_Z + np.tan(RAMP_SLOPE_RAD) * length / 2  # top surface at centre_x
    half = [length / 2 / np.cos(RAMP_SLOPE_RAD), DUSTPAN_HALF[1], RAMP_HALF_THICKNESS]
    centre = [
        centre_x + RAMP_HALF_THICKNESS * np.sin(RAMP_SLOPE_RAD),
        0.0,
        top_z - RAMP_HALF_THICKNESS * np.cos(RAMP_SLOPE_RAD),
    ]
    return half, centre, parts.axis_angle_quat([0, 1, 0], RAMP_SLOPE_RAD)


class Sweep(Scene):
    """A brush in hand, 2–4 trash pieces and a dustpan whose open lip faces them."""

    name = "sweep"
    instructions = (
        "Sweep the trash into the dustpan",
        "Brush the trash pieces into the dustpan",
        "Use the brush to sweep the rubbish into the dustpan",
        "Sweep all the trash onto the dustpan",
    )
    predicate = "every trash piece's centre inside the dustpan"

    def build(self, spec) -> None:
        rng = self.rng
        brush = mount_tool(spec, "brush", [0.55, 0.3, 0.15, 1])
        tool_part(
            brush, "brush_stick", [0.008, 0.008, 0.03], [0, 0, 0.035], [0.55, 0.3, 0.15, 1], 0.03
        )
        tool_part(
            brush,
            "brush_bristles",
            [0.06, 0.018, 0.015],
            [0, 0, 0.08],
            [0.15, 0.15, 0.15, 1],
            0.05,
            friction=0.4,
        )
        add_sliding_pair(
            spec,
            "brush_bristles",
            "table_top",
            friction=0.4,
            friction_timeconst_s=TOOL_FACE_FRICTION_TIMECONST_S,
        )
        self.tool = Tool(
            "brush",
            tool_payload(
                [(0.05, (0, 0, -0.01)), (0.03, (0, 0, 0.035)), (0.05, (0, 0, 0.08))], _mount_z(spec)
            ),
            HANDLE_HALF[1],
        )
        pan_xy = np.array([float(rng.uniform(0.52, 0.6)), float(rng.uniform(-0.3, -0.24))])
        yaw = float(np.pi / 2 + rng.uniform(-0.3, 0.3))  # open lip (+x local) faces +y
        pan = parts.static_body(spec, "dustpan", [*pan_xy, 0.0], parts.yaw_quat(yaw))
        parts.open_box(
            pan, "dustpan", DUSTPAN_HALF, 0.03, 0.003, [0.2, 0.45, 0.8, 1], open_side="+x"
        )
        ramp_half, ramp_centre, ramp_quat = _ramp_pose()
        parts.geom(
            pan,
            "dustpan_ramp",
            parts.BOX,
            ramp_half,
            [0.2, 0.45, 0.8, 1],
            pos=ramp_centre,
            quat=ramp_quat,
        )
        self.add_object("brush", "brush")
        self.add_object("dustpan", "dustpan")
        normal = np.array([np.cos(yaw), np.sin(yaw)])
        lateral = np.array([-normal[1], normal[0]])
        lip = pan_xy + normal * DUSTPAN_HALF[0]
        self.n_trash = int(rng.integers(2, 5))
        for i in range(self.n_trash):
            xy = lip + normal * rng.uniform(0.08, 0.16) + lateral * rng.uniform(-0.05, 0.05)
            xy += lateral * (i - (self.n_trash - 1) / 2) * 0.03
            half = float(rng.uniform(0.008, 0.012))
            body = parts.free_body(
                spec,
                f"trash_{i + 1}",
                [*xy, half],
                parts.yaw_quat(float(rng.uniform(-np.pi, np.pi))),
            )
            colour = [float(c) for c in rng.uniform(0.3, 0.9, 3)] + [1.0]
            parts.geom(
                body, f"trash_{i + 1}_geom", parts.BOX, [half] * 3, colour, mass=0.01, friction=0.5
            )
            self.add_object(f"trash_{i + 1}", f"trash {i + 1}")

    def _inside(self, body: str) -> bool:
        local = parts.world_to_local(self.data, "dustpan", parts.body_pos(self.data, body))
        return parts.inside_box(local, DUSTPAN_HALF, (0.0, 0.06))

    def evaluate(self) -> Evaluation:
        metrics = {
            f"trash_{i + 1}_inside": self._inside(f"trash_{i + 1}") for i in range(self.n_trash)
        }
        return self.result(all(metrics.values()), metrics)

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        bristles = self.model.geom("brush_bristles").id
        rot = self.data.geom_xmat[bristles].reshape(3, 3)
        points = {
            "brush_bristles_bottom": self.data.geom_xpos[bristles]
            + rot[:, 2] * self.model.geom_size[bristles][2],
            "dustpan_lip_center": parts.local_to_world(
                self.data, "dustpan", [DUSTPAN_HALF[0], 0, 0.003]
            ),
            "dustpan_inside_center": parts.local_to_world(self.data, "dustpan", [0, 0, 0.003]),
        }
        for i in range(self.n_trash):
            points[f"trash_{i + 1}_body_center"] = parts.body_pos(self.data, f"trash_{i + 1}")
        return points

    def script_success(self) -> None:
        for i in range(self.n_trash):
            local = [-0.04 + 0.025 * i, 0.0, 0.02]
            parts.teleport(
                self.model,
                self.data,
                f"trash_{i + 1}",
                parts.local_to_world(self.data, "dustpan", local),
            )
