"""Articulated furniture: ``cube_drawer``, ``close_drawer``, ``microwave``, ``phone_call``.

Cabinet and microwave fronts face roughly +y (toward the camera's side of the table, with a
yaw jitter toward the camera), so the front faces are visible and reachable from the side.
"""

from __future__ import annotations

import numpy as np

from common.contracts.errors import RobotError
from common.contracts.outcome import Evaluation
from services.sim_robot.robot_model import ROBOT_ROOT_BODY
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene

CAB_D, CAB_W, CAB_H = 0.28, 0.26, 0.15  # cabinet outer depth (local x), width, height (m)
TRAY_D, TRAY_W, TRAY_H = 0.25, 0.21, 0.085  # drawer tray outer size
PLATE = 0.01  # panel thickness
FRONT_CLEARANCE = 0.002  # gap between the drawer front and the cabinet's side walls
TRAY_FLOOR_Z = 0.02  # drawer floor bottom above the table (local)
DRAWER_TRAVEL_M = 0.20
CUBE_XY = ([0.36, 0.0], [0.66, 0.3])  # realistic cube placement box (m)
CABINET_COLOURS = {
    "white": (0.92, 0.92, 0.9),
    "wood": (0.65, 0.45, 0.28),
    "grey": (0.55, 0.56, 0.6),
}


def _front_yaw(scene: Scene) -> float:
    """Yaw of a front that faces +y, turned toward the camera (+x) by 10–30° (ideal) or by
    −10–40° (realistic)."""
    return float(np.pi / 2 - scene.draw((0.17, 0.52), (-0.17, 0.70)))


class _DrawerScene(Scene):
    """A cabinet (static housing) with a drawer on a prismatic joint with friction."""

    open_range: tuple[float, float] = (0.10, 0.15)

    def build(self, spec) -> None:
        rng = self.rng
        self.opening = float(rng.uniform(*self.open_range))
        pos = [self.draw((0.5, 0.6), (0.46, 0.64)), self.draw((-0.30, -0.24), (-0.34, -0.2)), 0.0]
        _, rgba = parts.pick_colour(rng, CABINET_COLOURS)
        self.cabinet_xy, self.cabinet_yaw = np.array(pos[:2]), _front_yaw(self)
        cab = parts.static_body(spec, "cabinet", pos, parts.yaw_quat(self.cabinet_yaw))
        hd, hw = CAB_D / 2, CAB_W / 2
        parts.geom(
            cab, "cabinet_floor", parts.BOX, [hd, hw, PLATE / 2], rgba, pos=[0, 0, PLATE / 2]
        )
        parts.geom(
            cab, "cabinet_top", parts.BOX, [hd, hw, PLATE / 2], rgba, pos=[0, 0, CAB_H - PLATE / 2]
        )
        parts.geom(
            cab,
            "cabinet_back",
            parts.BOX,
            [PLATE / 2, hw, CAB_H / 2],
            rgba,
            pos=[-hd + PLATE / 2, 0, CAB_H / 2],
        )
        for side in (-1, 1):
            parts.geom(
                cab,
                f"cabinet_side{side:+d}",
                parts.BOX,
                [hd, PLATE / 2, CAB_H / 2],
                rgba,
                pos=[0, side * (hw - PLATE / 2), CAB_H / 2],
            )
        drawer = cab.add_body(name="drawer", pos=[hd - TRAY_D / 2, 0, TRAY_FLOOR_Z])
        drawer.add_joint(
            name="drawer_slide",
            type=parts.mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[1, 0, 0],
            range=[0, DRAWER_TRAVEL_M],
            frictionloss=2.0,
            damping=4.0,
            armature=0.05,
        )
        tray = [0.8 * c for c in rgba[:3]] + [1.0]
        td, tw = TRAY_D / 2, TRAY_W / 2
        parts.geom(
            drawer,
            "drawer_floor",
            parts.BOX,
            [td, tw, PLATE / 2],
            tray,
            pos=[0, 0, PLATE / 2],
            mass=0.3,
        )
        parts.geom(
            drawer,
            "drawer_back",
            parts.BOX,
            [PLATE / 2, tw, TRAY_H / 2],
            tray,
            pos=[-td + PLATE / 2, 0, TRAY_H / 2],
            mass=0.05,
        )
        for side in (-1, 1):
            parts.geom(
                drawer,
                f"drawer_side{side:+d}",
                parts.BOX,
                [td, PLATE / 2, TRAY_H / 2],
                tray,
                pos=[0, side * (tw - PLATE / 2), TRAY_H / 2],
                mass=0.05,
            )
        # The front fits into the opening between the side walls: closed (joint at 0) it is
        # flush with the cabinet's front face.
        parts.geom(
            drawer,
            "drawer_front",
            parts.BOX,
            [PLATE / 2, hw - PLATE - FRONT_CLEARANCE, (CAB_H - 0.03) / 2],
            rgba,
            pos=[td - PLATE / 2, 0, (CAB_H - 0.03) / 2 - 0.005],
            mass=0.1,
        )
        parts.geom(
            drawer,
            "drawer_handle",
            parts.BOX,
            [0.01, 0.05, 0.008],
            [0.2, 0.2, 0.2, 1],
            pos=[td + 0.01, 0, 0.07],
            mass=0.02,
        )
        self.add_object("cabinet", "cabinet")
        self.add_object("drawer", "drawer")

    def bind(self, model, data) -> None:
        super().bind(model, data)
        joint = model.joint("drawer_slide")
        self._qadr = int(joint.qposadr[0])
        self._dadr = int(joint.dofadr[0])

    def prepare(self) -> None:
        self.data.qpos[self._qadr] = self.opening

    @property
    def drawer_opening_m(self) -> float:
        """How far the drawer is pulled out (m); 0 = closed."""
        return float(self.data.qpos[self._qadr])

    def _front_center(self) -> np.ndarray:
        return parts.local_to_world(self.data, "drawer", [TRAY_D / 2, 0, CAB_H / 2 - 0.02])

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "drawer_front_center": self._front_center(),
            "cabinet_front_center": parts.local_to_world(
                self.data, "cabinet", [CAB_D / 2, 0, CAB_H / 2]
            ),
        }

    def ground_truth_axes(self) -> dict[str, np.ndarray]:
        return {"surface_normal(drawer_front_center)": parts.body_rot(self.data, "cabinet")[:, 0]}


class CloseDrawer(_DrawerScene):
    """The drawer stands open 10–15 cm; close it."""

    name = "close_drawer"
    instructions = (
        "Close the drawer",
        "Push the drawer shut",
        "Slide the open drawer closed",
        "Shut the cabinet drawer",
    )
    predicate = "drawer joint within 1 cm of closed"

    def evaluate(self) -> Evaluation:
        opening = self.drawer_opening_m
        return self.result(opening < 0.01, {"drawer_opening_m": opening})

    def script_success(self) -> None:
        self.data.qpos[self._qadr] = 0.002
        self.data.qvel[self._dadr] = 0.0
        parts.mujoco.mj_forward(self.model, self.data)


class CubeDrawer(_DrawerScene):
    """A cube on the table and a drawer pulled open (open-top tray)."""

    name = "cube_drawer"
    instructions = (
        "Put the cube into the drawer",
        "Place the cube in the open drawer",
        "Drop the cube into the drawer",
        "Pick up the cube and put it inside the drawer",
    )
    predicate = (
        "cube centre inside the open drawer's tray volume, released (not touching the gripper)"
    )
    open_range = (0.17, 0.19)

    def build(self, spec) -> None:
        super().build(spec)
        self.cube_half = self.scaled(float(self.rng.uniform(0.02, 0.025)))
        xy = self._clear_of_drawer(lambda: self.draw(([0.42, 0.02], [0.58, 0.2]), CUBE_XY))
        colours = {"red": (0.85, 0.1, 0.1), "blue": (0.1, 0.3, 0.85), "green": (0.1, 0.65, 0.2)}
        _, rgba = parts.pick_colour(self.rng, colours)
        cube = parts.free_body(
            spec, "cube", [*xy, self.cube_half], parts.yaw_quat(float(self.rng.uniform(-0.6, 0.6)))
        )
        parts.geom(cube, "cube_geom", parts.BOX, [self.cube_half] * 3, rgba, mass=0.1)
        self.add_object("cube", "cube")

    def _clear_of_drawer(self, draw, tries: int = 100) -> list[float]:
        """The first xy from ``draw()`` whose cube stands clear of cabinet and open drawer."""
        c, s = np.cos(self.cabinet_yaw), np.sin(self.cabinet_yaw)
        margin = self.cube_half * np.sqrt(2.0) + 0.01
        front = CAB_D / 2 + self.opening + 0.02  # the pulled-out front and its handle
        for _ in range(tries):
            xy = np.asarray(draw(), dtype=float)
            dx, dy = xy - self.cabinet_xy
            local_x, local_y = c * dx + s * dy, -s * dx + c * dy
            inside_x = -CAB_D / 2 - margin <= local_x <= front + margin
            if not (inside_x and abs(local_y) <= CAB_W / 2 + margin):
                return [float(xy[0]), float(xy[1])]
        raise RobotError(
            f"cube_drawer seed {self.seed}: no cube position clear of the drawer in {tries} tries",
            hint="widen the cube's placement range",
        )

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.robot_geoms = parts.body_geoms(model, ROBOT_ROOT_BODY)
        self.cube_geoms = parts.body_geoms(model, "cube")

    def evaluate(self) -> Evaluation:
        local = parts.world_to_local(self.data, "drawer", parts.body_pos(self.data, "cube"))
        inside = parts.inside_box(
            local, (TRAY_D / 2 - PLATE, TRAY_W / 2 - PLATE), (PLATE, TRAY_H + self.cube_half)
        )
        touching = parts.touching(self.data, self.robot_geoms, self.cube_geoms)
        return self.result(
            inside and not touching,
            {
                "inside": inside,
                "touching_gripper": touching,
                "drawer_opening_m": self.drawer_opening_m,
            },
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        points = super().ground_truth_keypoints()
        exposed = self.drawer_opening_m - PLATE
        points["cube_body_center"] = parts.body_pos(self.data, "cube")
        points["drawer_rim_center"] = parts.local_to_world(
            self.data, "drawer", [TRAY_D / 2 - PLATE - exposed / 2, 0, TRAY_H]
        )
        return points

    def script_success(self) -> None:
        target = parts.local_to_world(
            self.data, "drawer", [TRAY_D / 2 - 0.06, 0, PLATE + self.cube_half + 0.002]
        )
        parts.teleport(self.model, self.data, "cube", target)


MW_D, MW_W, MW_H = 0.30, 0.40, 0.24
BUTTON_HALF = (0.008, 0.016, 0.016)
BUTTON_TRAVEL_M = 0.012
PRESS_THRESHOLD_M = 0.006


class Microwave(Scene):
    """A microwave facing the robot's side of the table with a spring-loaded start button."""

    name = "microwave"
    instructions = (
        "Start the microwave",
        "Press the start button of the microwave",
        "Turn on the microwave",
        "Push the microwave's start button",
    )
    predicate = "start button pressed past its travel threshold (latched once reached)"
    monitor_every = 2

    def build(self, spec) -> None:
        rng = self.rng
        pos = [self.draw((0.52, 0.6), (0.48, 0.64)), self.draw((-0.36, -0.32), (-0.38, -0.28)), 0.0]
        shell = {
            "white": (0.93, 0.93, 0.93),
            "black": (0.12, 0.12, 0.13),
            "silver": (0.7, 0.7, 0.72),
        }
        _, rgba = parts.pick_colour(rng, shell)
        mw = parts.static_body(spec, "microwave", pos, parts.yaw_quat(_front_yaw(self)))
        parts.geom(
            mw,
            "microwave_body",
            parts.BOX,
            [MW_D / 2, MW_W / 2, MW_H / 2],
            rgba,
            pos=[0, 0, MW_H / 2],
        )
        parts.geom(
            mw,
            "microwave_window",
            parts.BOX,
            [0.002, 0.12, 0.075],
            [0.1, 0.1, 0.12, 1],
            pos=[MW_D / 2 + 0.002, -0.05, MW_H / 2],
            **parts.VISUAL_ONLY,
        )
        self.button_local = np.array([MW_D / 2, 0.14, float(rng.uniform(0.08, 0.14))])
        button = mw.add_body(name="start_button", pos=self.button_local.tolist())
        button.add_joint(
            name="button_slide",
            type=parts.mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[-1, 0, 0],
            range=[0, BUTTON_TRAVEL_M],
            stiffness=500.0,
            springref=0.0,
            damping=3.0,
            armature=0.01,
            solref_limit=[0.004, 1.0],
        )
        parts.geom(
            button,
            "button_geom",
            parts.BOX,
            list(BUTTON_HALF),
            [0.1, 0.75, 0.2, 1],
            pos=[BUTTON_HALF[0], 0, 0],
            mass=0.02,
        )
        # the button slides into the body behind its face: the parent filter does not drop
        # this pair (the microwave is static, i.e. part of the world), so exclude it
        spec.add_exclude(bodyname1="microwave", bodyname2="start_button")
        self.add_object("microwave", "microwave")
        self.add_object("start_button", "start button")

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self._qadr = int(model.joint("button_slide").qposadr[0])
        self.pressed = False

    def start_episode(self) -> None:
        self.pressed = False

    def monitor(self) -> None:
        if self.data.qpos[self._qadr] >= PRESS_THRESHOLD_M:
            self.pressed = True

    def evaluate(self) -> Evaluation:
        return self.result(
            self.pressed,
            {"pressed": self.pressed, "button_travel_m": float(self.data.qpos[self._qadr])},
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "start_button_front_center": parts.local_to_world(
                self.data, "start_button", [2 * BUTTON_HALF[0], 0, 0]
            )
        }

    def ground_truth_axes(self) -> dict[str, np.ndarray]:
        return {
            "surface_normal(start_button_front_center)": parts.body_rot(self.data, "microwave")[
                :, 0
            ]
        }

    def script_success(self) -> None:
        self.data.qpos[self._qadr] = BUTTON_TRAVEL_M
        parts.mujoco.mj_forward(self.model, self.data)
        self.monitor()


class PhoneCall(Scene):
    """A phone base with a handset (a graspable bar) resting in its cradle."""

    name = "phone_call"
    instructions = (
        "Pick up the phone call",
        "Answer the phone",
        "Lift the handset off the phone",
        "Pick up the phone's handset",
    )
    predicate = "handset centre lifted more than 10 cm above its rest pose"

    def build(self, spec) -> None:
        rng = self.rng
        pos = [self.draw((0.45, 0.62), (0.38, 0.7)), self.draw((-0.2, 0.2), (-0.32, 0.32)), 0.0]
        yaw = self.draw((-0.5, 0.5), (-0.8, 0.8))
        colours = {"black": (0.1, 0.1, 0.1), "white": (0.9, 0.9, 0.88), "red": (0.7, 0.1, 0.1)}
        _, rgba = parts.pick_colour(rng, colours)
        base = parts.static_body(spec, "phone_base", pos, parts.yaw_quat(yaw))
        self.base_h = 0.045
        parts.geom(
            base,
            "phone_base_geom",
            parts.BOX,
            [0.07, 0.11, self.base_h / 2],
            rgba,
            pos=[0, 0, self.base_h / 2],
        )
        for side in (-1, 1):
            parts.geom(
                base,
                f"phone_cradle{side:+d}",
                parts.BOX,
                [0.03, 0.012, 0.01],
                rgba,
                pos=[0, side * 0.085, self.base_h + 0.01],
            )
        keypad = [0.6, 0.6, 0.6, 1.0] if rgba[0] < 0.5 else [0.25, 0.25, 0.25, 1.0]
        parts.geom(
            base,
            "phone_keypad",
            parts.BOX,
            [0.025, 0.04, 0.001],
            keypad,
            pos=[0.04, 0, self.base_h + 0.001],
            **parts.VISUAL_ONLY,
        )
        self.rest_z = self.base_h + 0.02 + 0.018
        handset = parts.free_body(
            spec, "handset", [pos[0], pos[1], self.rest_z], parts.yaw_quat(yaw + np.pi / 2)
        )
        parts.geom(handset, "handset_bar", parts.BOX, [0.1, 0.021, 0.016], rgba, mass=0.12)
        for end in (-1, 1):
            parts.geom(
                handset,
                f"handset_cup{end:+d}",
                parts.BOX,
                [0.025, 0.026, 0.018],
                rgba,
                pos=[end * 0.085, 0, 0],
                mass=0.02,
            )
        self.add_object("phone_base", "phone base")
        self.add_object("handset", "handset")

    def start_episode(self) -> None:
        self.rest_z = float(parts.body_pos(self.data, "handset")[2])

    def evaluate(self) -> Evaluation:
        lift = float(parts.body_pos(self.data, "handset")[2]) - self.rest_z
        return self.result(lift > 0.10, {"handset_lift_m": lift})

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "handset_body_center": parts.body_pos(self.data, "handset"),
            "phone_base_top_center": parts.local_to_world(
                self.data, "phone_base", [0, 0, self.base_h]
            ),
        }

    def script_success(self) -> None:
        target = parts.body_pos(self.data, "handset") + np.array([0, 0, 0.15])
        parts.teleport(self.model, self.data, "handset", target)
        # held in the air: it would fall if the test kept stepping, so judge it right away
