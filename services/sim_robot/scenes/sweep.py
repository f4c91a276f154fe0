"""The ``sweep`` task: a brush in hand sweeps trash pieces into a dustpan."""

from __future__ import annotations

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
                [(0.05, (0, 0, -0.01)), (0.03, (0, 0, 0.035)), (0.05, (0, 0, 0.08))], mount_z(spec)
            ),
            HANDLE_HALF[1],
        )
        pan_xy = np.array(
            [self.draw((0.52, 0.6), (0.48, 0.64)), self.draw((-0.3, -0.24), (-0.34, -0.2))]
        )
        yaw = float(np.pi / 2 + self.draw((-0.3, 0.3), (-0.6, 0.6)))  # open lip (+x local) faces +y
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
            half = self.scaled(float(rng.uniform(0.008, 0.012)))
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
