"""Pick-and-place into containers: ``ball_basket``, ``ball_basket_obstacle``,
``separate_objects``."""

from __future__ import annotations

import numpy as np

from common.contracts.outcome import Evaluation
from services.sim_robot.robot_model import ROBOT_ROOT_BODY
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene

BALL_COLOURS = {
    "red": (0.85, 0.1, 0.1),
    "blue": (0.1, 0.3, 0.85),
    "green": (0.1, 0.7, 0.2),
    "yellow": (0.95, 0.85, 0.1),
    "orange": (1.0, 0.5, 0.05),
}
BASKET_COLOURS = {"brown": (0.55, 0.35, 0.2), "grey": (0.5, 0.5, 0.52), "tan": (0.8, 0.7, 0.5)}
AT_REST_MPS = 0.05
BALL_Y = ((0.05, 0.22), (0.08, 0.32))  # |y| of the ball (m): ideal, realistic
BASKET_Y = ((0.1, 0.2), (0.15, 0.32))  # |y| of the basket, on the other side
WALL = 0.008


class BallBasket(Scene):
    """A ball and an open basket (a box with walls) on the table."""

    name = "ball_basket"
    instructions = (
        "Put the ball into the basket",
        "Place the ball in the basket",
        "Drop the ball into the basket",
        "Pick up the ball and put it in the basket",
    )
    predicate = "ball centre inside the basket volume, not touching the gripper, at rest"

    def build(self, spec) -> None:
        rng = self.rng
        self.ball_r = self.scaled(float(rng.uniform(0.025, 0.035)))
        self.basket_half = self.scaled(float(rng.uniform(0.075, 0.095)))
        self.basket_h = self.scaled(float(rng.uniform(0.07, 0.10)))
        ball_xy, basket_xy = self._layout()
        _, ball_rgba = parts.pick_colour(rng, BALL_COLOURS)
        _, basket_rgba = parts.pick_colour(rng, BASKET_COLOURS)
        ball = parts.free_body(spec, "ball", [*ball_xy, self.ball_r])
        parts.geom(
            ball,
            "ball_geom",
            parts.SPHERE,
            [self.ball_r],
            ball_rgba,
            mass=float(rng.uniform(0.05, 0.25)),
            condim=6,
            friction=[1.0, 0.01, 0.002],
        )
        basket = parts.static_body(
            spec, "basket", [*basket_xy, 0.0], parts.yaw_quat(self.draw((-0.5, 0.5), (-0.8, 0.8)))
        )
        parts.open_box(
            basket, "basket", (self.basket_half, self.basket_half), self.basket_h, WALL, basket_rgba
        )
        self.add_object("ball", "ball")
        self.add_object("basket", "basket")

    def _layout(self) -> tuple[np.ndarray, np.ndarray]:
        rng = self.rng
        side = 1.0 if rng.random() < 0.5 else -1.0
        ball = np.array([self.draw((0.42, 0.62), (0.36, 0.72)), side * self.draw(*BALL_Y)])
        basket = np.array([self.draw((0.45, 0.62), (0.4, 0.7)), -side * self.draw(*BASKET_Y)])
        return ball, basket

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.gripper_geoms = parts.body_geoms(model, ROBOT_ROOT_BODY)
        self.ball_geoms = parts.body_geoms(model, "ball")

    def ball_in_basket(self) -> tuple[bool, dict[str, float]]:
        """Whether the ball rests in the basket, with the numbers that decided it."""
        local = parts.world_to_local(self.data, "basket", parts.body_pos(self.data, "ball"))
        inside = parts.inside_box(
            local,
            (self.basket_half, self.basket_half),
            (WALL, self.basket_h + self.ball_r),
            margin=0.0,
        )
        touching = parts.touching(self.data, self.gripper_geoms, self.ball_geoms)
        speed = parts.body_speed(self.model, self.data, "ball")
        ok = inside and not touching and speed < AT_REST_MPS
        metrics = {
            "inside": inside,
            "touching_gripper": touching,
            "ball_speed_mps": speed,
            "ball_offset_m": float(np.linalg.norm(local[:2])),
        }
        return ok, metrics

    def evaluate(self) -> Evaluation:
        ok, metrics = self.ball_in_basket()
        return self.result(ok, metrics)

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "ball_body_center": parts.body_pos(self.data, "ball"),
            "basket_rim_center": parts.local_to_world(self.data, "basket", [0, 0, self.basket_h]),
        }

    def script_success(self) -> None:
        target = parts.local_to_world(self.data, "basket", [0, 0, WALL + self.ball_r + 0.001])
        parts.teleport(self.model, self.data, "ball", target)


class BallBasketObstacle(BallBasket):
    """As ``ball_basket`` with a wall, taller than the basket, between ball and basket."""

    name = "ball_basket_obstacle"
    instructions = (
        "Put the ball into the basket",
        "Put the ball into the basket without touching the wall",
        "Move the ball over the wall into the basket",
        "Place the ball in the basket on the other side of the wall",
    )
    predicate = (
        "ball centre inside the basket volume, not touching the gripper, at rest, "
        "and neither ball nor robot touched the wall during the episode"
    )
    monitor_every = 5

    def build(self, spec) -> None:
        super().build(spec)
        self.wall_h = float(self.basket_h + self.rng.uniform(0.06, 0.10))
        self.wall_half_len = float(self.rng.uniform(0.12, 0.16))
        mid = (self._ball_xy + self._basket_xy) / 2
        direction = self._basket_xy - self._ball_xy
        yaw = float(np.arctan2(direction[1], direction[0])) + np.pi / 2
        wall = parts.static_body(spec, "wall", [*mid, 0.0], parts.yaw_quat(yaw))
        parts.geom(
            wall,
            "wall_geom",
            parts.BOX,
            [self.wall_half_len, 0.01, self.wall_h / 2],
            [0.85, 0.85, 0.8, 1.0],
            pos=[0, 0, self.wall_h / 2],
        )
        self.add_object("wall", "wall")

    def _layout(self) -> tuple[np.ndarray, np.ndarray]:
        rng = self.rng
        side = 1.0 if rng.random() < 0.5 else -1.0
        x = self.draw((0.47, 0.6), (0.42, 0.66))
        self._ball_xy = np.array([x + rng.uniform(-0.03, 0.03), side * rng.uniform(0.17, 0.22)])
        self._basket_xy = np.array([x + rng.uniform(-0.03, 0.03), -side * rng.uniform(0.15, 0.2)])
        return self._ball_xy, self._basket_xy

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.wall_geoms = parts.body_geoms(model, "wall")
        self.watch_geoms = self.gripper_geoms | self.ball_geoms
        self.wall_touched = False

    def start_episode(self) -> None:
        self.wall_touched = False

    def monitor(self) -> None:
        if not self.wall_touched and parts.touching(self.data, self.wall_geoms, self.watch_geoms):
            self.wall_touched = True

    def evaluate(self) -> Evaluation:
        ok, metrics = self.ball_in_basket()
        metrics["wall_touched"] = self.wall_touched
        return self.result(ok and not self.wall_touched, metrics)

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        points = super().ground_truth_keypoints()
        points["wall_top_center"] = parts.local_to_world(self.data, "wall", [0, 0, self.wall_h])
        return points


FRUITS = {
    "apple": ((0.8, 0.1, 0.1), "sphere", (0.034,)),
    "orange": ((1.0, 0.55, 0.05), "sphere", (0.035,)),
    "lemon": ((0.98, 0.9, 0.2), "ellipsoid", (0.036, 0.026, 0.026)),
    "banana": ((0.95, 0.85, 0.25), "capsule", (0.017, 0.06)),
    "pear": ((0.6, 0.8, 0.25), "pear", (0.032,)),
}
OTHERS = {
    "toy block": ((0.2, 0.4, 0.9), "box", (0.022, 0.022, 0.022)),
    "soda can": ((0.75, 0.75, 0.78), "cylinder", (0.032, 0.055)),
    "rubber duck": ((1.0, 0.8, 0.0), "duck", (0.03,)),
    "marker": ((0.1, 0.1, 0.1), "capsule", (0.011, 0.06)),
}
BOWL_R = 0.085
BOWL_H = 0.06
CONTAINER_HALF = (0.09, 0.11)
CONTAINER_H = 0.07
SORT_WALL = 0.006  # wall and floor thickness of bowl and container


class SeparateObjects(Scene):
    """Two fruits and two other objects; a white bowl for the fruit, a pink container."""

    name = "separate_objects"
    instructions = (
        "Put the fruits into the white bowl, the others into the pink container",
        "Sort the fruit into the white bowl and everything else into the pink container",
        "Fruits go in the white bowl; put the other objects in the pink container",
        "Separate the objects: fruit into the white bowl, non-fruit into the pink container",
    )
    predicate = (
        "every fruit inside the white bowl and every other object inside the pink container "
        "(centre above the floor and below the rim), released and at rest"
    )

    def build(self, spec) -> None:
        rng = self.rng
        fruits = list(rng.choice(sorted(FRUITS), size=2, replace=False))
        others = list(rng.choice(sorted(OTHERS), size=2, replace=False))
        self.items = [(str(n), True) for n in fruits] + [(str(n), False) for n in others]
        radii = [0.11, 0.13] + [0.05] * 4
        wide = self.condition == "realistic"
        spots = parts.place_apart(
            rng,
            radii,
            x_range=(0.32, 0.8) if wide else (0.36, 0.76),
            y_range=(-0.42, 0.42) if wide else (-0.34, 0.34),
        )
        bowl = parts.static_body(spec, "white_bowl", [*spots[0], 0.0])
        parts.ring(bowl, "white_bowl", BOWL_R, BOWL_H, SORT_WALL, [0.95, 0.95, 0.95, 1.0])
        box = parts.static_body(
            spec,
            "pink_container",
            [*spots[1], 0.0],
            parts.yaw_quat(self.draw((-0.4, 0.4), (-0.8, 0.8))),
        )
        parts.open_box(
            box, "pink_container", CONTAINER_HALF, CONTAINER_H, SORT_WALL, [1.0, 0.5, 0.75, 1.0]
        )
        self.add_object("white_bowl", "white bowl")
        self.add_object("pink_container", "pink container")
        for (label, _), spot in zip(self.items, spots[2:], strict=True):
            self._add_item(spec, label, spot)

    def _add_item(self, spec, label: str, spot: np.ndarray) -> None:
        rgb, shape, size = (FRUITS | OTHERS)[label]
        rgba = [*rgb, 1.0]
        rolling = {"condim": 6, "friction": [1.0, 0.01, 0.002]}  # round things stop rolling
        body_name = label.replace(" ", "_")
        yaw = parts.yaw_quat(float(self.rng.uniform(-np.pi, np.pi)))
        lying = parts.quat_mul(yaw, parts.axis_angle_quat([1, 0, 0], np.pi / 2))
        if shape == "box":
            body = parts.free_body(spec, body_name, [*spot, size[2]], yaw)
            parts.geom(body, f"{body_name}_geom", parts.BOX, size, rgba, mass=0.05, **rolling)
        elif shape == "cylinder":
            body = parts.free_body(spec, body_name, [*spot, size[1]], yaw)
            parts.geom(body, f"{body_name}_geom", parts.CYLINDER, size, rgba, mass=0.12, **rolling)
        elif shape == "capsule":
            body = parts.free_body(spec, body_name, [*spot, size[0]], lying)
            parts.geom(body, f"{body_name}_geom", parts.CAPSULE, size, rgba, mass=0.06, **rolling)
        elif shape == "sphere":
            body = parts.free_body(spec, body_name, [*spot, size[0]], yaw)
            parts.geom(body, f"{body_name}_geom", parts.SPHERE, size, rgba, mass=0.1, **rolling)
        elif shape == "ellipsoid":
            body = parts.free_body(spec, body_name, [*spot, size[2]], yaw)
            parts.geom(body, f"{body_name}_geom", parts.ELLIPSOID, size, rgba, mass=0.08, **rolling)
        else:  # "pear" or "duck": a body sphere and a smaller top sphere
            body = parts.free_body(spec, body_name, [*spot, size[0]], yaw)
            parts.geom(body, f"{body_name}_geom", parts.SPHERE, size, rgba, mass=0.08, **rolling)
            head = [0.025, 0, 0.03] if shape == "duck" else [0, 0, 0.03]
            parts.geom(
                body, f"{body_name}_top", parts.SPHERE, [size[0] * 0.6], rgba, pos=head, mass=0.02
            )
        self.add_object(body_name, label)

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.gripper_geoms = parts.body_geoms(model, ROBOT_ROOT_BODY)

    def _inside(self, body: str, fruit: bool) -> bool:
        """Centre inside the container's inner volume: above its floor, below its rim."""
        point = parts.body_pos(self.data, body)
        if fruit:
            local = parts.world_to_local(self.data, "white_bowl", point)
            radial = float(np.linalg.norm(local[:2]))
            return bool(radial < BOWL_R and SORT_WALL <= local[2] <= BOWL_H)
        local = parts.world_to_local(self.data, "pink_container", point)
        return parts.inside_box(local, CONTAINER_HALF, (SORT_WALL, CONTAINER_H))

    def _placed(self, body: str, fruit: bool) -> bool:
        """Inside its container, released (not touching the gripper) and at rest."""
        released = not parts.touching(
            self.data, self.gripper_geoms, parts.body_geoms(self.model, body)
        )
        resting = parts.body_speed(self.model, self.data, body) < AT_REST_MPS
        return self._inside(body, fruit) and released and resting

    def evaluate(self) -> Evaluation:
        metrics = {}
        for label, fruit in self.items:
            body = label.replace(" ", "_")
            metrics[f"{body}_placed"] = self._placed(body, fruit)
        return self.result(all(metrics.values()), metrics)

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        points = {
            "white_bowl_rim_center": parts.local_to_world(self.data, "white_bowl", [0, 0, 0.06]),
            "pink_container_rim_center": parts.local_to_world(
                self.data, "pink_container", [0, 0, 0.07]
            ),
        }
        for label, _ in self.items:
            body = label.replace(" ", "_")
            points[f"{body}_body_center"] = parts.body_pos(self.data, body)
        return points

    def script_success(self) -> None:
        fruit_slots = [(-0.035, 0.0), (0.035, 0.0)]
        other_slots = [(0.0, -0.05), (0.0, 0.05)]
        for label, fruit in self.items:
            body = label.replace(" ", "_")
            if fruit:
                dx, dy = fruit_slots.pop()
                target = parts.local_to_world(self.data, "white_bowl", [dx, dy, 0.05])
            else:
                dx, dy = other_slots.pop()
                target = parts.local_to_world(self.data, "pink_container", [dx, dy, 0.06])
            parts.teleport(self.model, self.data, body, target)
