"""Dexterous manipulation: ``pour``, ``fix_typo``, ``unscrew_nut``."""

from __future__ import annotations

import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from common.contracts.errors import RobotError
from common.contracts.outcome import Evaluation
from common.lib.lexicon import common_fixes, is_word
from services.sim_robot.robot_model import ROBOT_ROOT_BODY
from services.sim_robot.scenes import parts
from services.sim_robot.scenes.base import Scene
from services.sim_robot.world import CAMERA_POSITION_M

CUP_R, CUP_H, CUP_WALL = 0.032, 0.085, 0.004
BEAD_R = 0.006
N_BEADS = 16
BOX_HALF = (0.075, 0.075)
BOX_H = 0.06
BOX_FLOOR = 0.02


class Pour(Scene):
    """A cup with a handle holding beads, and an open box to pour them into."""

    name = "pour"
    instructions = (
        "Grasp the cup by the handle and gently pour into the box",
        "Pick up the cup by its handle and pour the beads into the box",
        "Hold the cup's handle and empty it into the box",
        "Take the cup by the handle and pour its contents into the box",
    )
    predicate = "at least 80% of the beads inside the box, and the cup not dropped"
    noslip_iterations = 0  # 20 beads make ~80 contacts: noslip would cost 4x (cup creep ~0.1 mm/s)

    def build(self, spec) -> None:
        rng = self.rng
        side = 1.0 if rng.random() < 0.5 else -1.0
        cup_xy = [self.draw((0.45, 0.55), (0.4, 0.62)), side * self.draw((0.1, 0.18), (0.1, 0.26))]
        box_xy = [self.draw((0.5, 0.6), (0.45, 0.66)), -side * self.draw((0.12, 0.2), (0.12, 0.28))]
        colours = {"white": (0.93, 0.93, 0.9), "blue": (0.2, 0.4, 0.8), "red": (0.8, 0.2, 0.2)}
        _, rgba = parts.pick_colour(rng, colours)
        # the handle points toward +x (away from the robot) turned by up to ±40°
        self.handle_yaw = float(rng.uniform(-0.7, 0.7))
        cup = parts.free_body(spec, "cup", [*cup_xy, 0.0], parts.yaw_quat(self.handle_yaw))
        parts.ring(cup, "cup", CUP_R, CUP_H, CUP_WALL, rgba, segments=10)
        self.handle_offset = CUP_R + CUP_WALL + 0.022
        parts.geom(
            cup,
            "cup_handle",
            parts.BOX,
            [0.005, 0.011, 0.028],
            rgba,
            pos=[self.handle_offset, 0, CUP_H / 2],
            mass=0.01,
        )
        for z in (CUP_H / 2 - 0.024, CUP_H / 2 + 0.024):
            parts.geom(
                cup,
                f"cup_handle_arm{z:.3f}",
                parts.BOX,
                [0.012, 0.006, 0.004],
                rgba,
                pos=[CUP_R + CUP_WALL + 0.011, 0, z],
                mass=0.005,
            )
        box = parts.static_body(
            spec, "box", [*box_xy, 0.0], parts.yaw_quat(self.draw((-0.4, 0.4), (-0.8, 0.8)))
        )
        # a 2 cm floor: a bead falling 20 cm (2 m/s) must not tunnel through it in one step
        parts.open_box(box, "box", BOX_HALF, BOX_H, 0.006, [0.6, 0.45, 0.3, 1], floor=BOX_FLOOR)
        self.add_object("cup", "cup")
        self.add_object("box", "box")
        bead_rgba = [0.1, 0.7, 0.3, 1] if rgba[1] < 0.5 else [0.9, 0.3, 0.1, 1]
        offsets = [(-0.012, -0.012), (0.012, -0.012), (-0.012, 0.012), (0.012, 0.012)]
        self.beads = []
        for i in range(N_BEADS):
            dx, dy = offsets[i % 4]
            z = 0.004 + BEAD_R + 0.0125 * (i // 4) + 0.001
            name = f"bead_{i}"
            bead = parts.free_body(spec, name, [cup_xy[0] + dx, cup_xy[1] + dy, z])
            # stiff, critically damped contacts (the house settings): a bead that lands in the
            # box stops within a few mm instead of sinking into its floor
            parts.geom(
                bead,
                f"{name}_geom",
                parts.SPHERE,
                [BEAD_R],
                bead_rgba,
                mass=0.003,
                condim=6,
                friction=[0.4, 0.005, 0.002],
            )
            self.beads.append(name)
            self.add_object(name, "beads")

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self.robot_geoms = parts.body_geoms(model, ROBOT_ROOT_BODY)
        self.cup_geoms = parts.body_geoms(model, "cup")

    def _beads_in_box(self) -> int:
        count = 0
        for bead in self.beads:
            local = parts.world_to_local(self.data, "box", parts.body_pos(self.data, bead))
            count += parts.inside_box(local, BOX_HALF, (0.0, BOX_H + 0.02))
        return count

    def cup_dropped(self) -> bool:
        """Dropped = neither held by the robot nor standing upright."""
        held = parts.touching(self.data, self.robot_geoms, self.cup_geoms)
        upright = parts.body_rot(self.data, "cup")[2, 2] > 0.9
        return not (held or upright)

    def evaluate(self) -> Evaluation:
        inside = self._beads_in_box()
        fraction = inside / len(self.beads)
        dropped = self.cup_dropped()
        return self.result(
            fraction >= 0.8 and not dropped,
            {"beads_in_box_fraction": fraction, "cup_dropped": dropped},
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "cup_handle_center": parts.local_to_world(
                self.data, "cup", [self.handle_offset, 0, CUP_H / 2]
            ),
            "cup_rim_center": parts.local_to_world(self.data, "cup", [0, 0, CUP_H]),
            "box_rim_center": parts.local_to_world(self.data, "box", [0, 0, BOX_H]),
        }

    def script_success(self) -> None:
        for i, bead in enumerate(self.beads):
            local = [-0.05 + 0.025 * (i % 5), -0.04 + 0.025 * (i // 5), BOX_FLOOR + BEAD_R]
            parts.teleport(
                self.model, self.data, bead, parts.local_to_world(self.data, "box", local)
            )


WORDS = (
    "CAT",
    "DOG",
    "SUN",
    "HAT",
    "PEN",
    "CUP",
    "BIRD",
    "FISH",
    "LAMP",
    "MILK",
    "CAKE",
    "DESK",
    "FROG",
    "BREAD",
    "PLANT",
    "HOUSE",
    "CHAIR",
    "TRAIN",
)
BLOCK_HALF = 0.0225
MAX_TYPO_TRIES = 100
PITCH = 0.065
ROW_TOLERANCE_M = 0.035


def letter_texture(letter: str, px: int = 64) -> np.ndarray:
    """An RGB glyph (dark letter on a cream face), rendered with matplotlib's Agg."""
    fig = Figure(figsize=(1, 1), dpi=px)
    canvas = FigureCanvasAgg(fig)
    fig.patch.set_facecolor((0.95, 0.9, 0.75))
    fig.text(
        0.5,
        0.5,
        letter,
        ha="center",
        va="center",
        fontsize=0.8 * 72,
        weight="bold",
        family="DejaVu Sans",
        color=(0.1, 0.1, 0.1),
    )
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


class FixTypo(Scene):
    """Letter blocks spelling a word with one wrong letter; the right block lies aside.

    The row runs along world +y, which is left → right as the camera sees it; each block's
    letter is upright for the camera. Letters are unique within a scene.
    """

    name = "fix_typo"
    instructions = (
        "Fix the typo",
        "Correct the misspelled word",
        "Swap the wrong letter block for the right one",
        "Fix the spelling of the word made of letter blocks",
    )
    predicate = (
        "the letter blocks in the row, read left to right (world +y) as the camera "
        "sees them, spell the intended word"
    )

    def build(self, spec) -> None:
        rng = self.rng
        self.word = str(rng.choice(WORDS))
        self.typo_index = int(rng.integers(len(self.word)))
        alphabet = [c for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ" if c not in self.word]
        self.wrong = str(rng.choice(alphabet))
        tries = 0
        while not self._one_fix():  # e.g. PEN shown as PIN (a word) or as PIE (PEN or PIE?)
            tries += 1
            if tries > MAX_TYPO_TRIES:
                raise RobotError(
                    f"fix_typo seed {self.seed}: no wrong letter for {self.word!r} has one fix",
                    hint="add common English words to WORDS",
                )
            self.wrong = str(rng.choice(alphabet))
        shown = self._shown()
        self.row_x = self.draw((0.5, 0.56), (0.44, 0.62))
        y0 = -PITCH * (len(self.word) - 1) / 2 + float(rng.uniform(-0.05, 0.05))
        self.letters = [*shown, self.word[self.typo_index]]
        for i, letter in enumerate(shown):
            self._block(spec, letter, [self.row_x, y0 + i * PITCH])
        spare_y = float(rng.uniform(-0.2, 0.2))
        self._block(spec, self.word[self.typo_index], [self.row_x + 0.14, spare_y])

    def _shown(self) -> str:
        i = self.typo_index
        return self.word[:i] + self.wrong + self.word[i + 1 :]

    def _one_fix(self) -> bool:
        """The row is no English word, and putting the spare in makes a common word at the
        typo only (general English: :mod:`common.lib.lexicon`)."""
        shown = self._shown()
        spare = self.word[self.typo_index]
        return not is_word(shown) and common_fixes(shown, spare) == [self.typo_index]

    def _block(self, spec, letter: str, xy: list[float]) -> None:
        name = f"letter_block_{letter.lower()}"
        tex = spec.add_texture(
            name=f"{name}_tex", type=mujoco.mjtTexture.mjTEXTURE_2D, width=64, height=64, nchannel=3
        )
        tex.data = letter_texture(letter).tobytes()
        mat = spec.add_material(name=f"{name}_mat")
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{name}_tex"
        away = np.array(xy) - CAMERA_POSITION_M[:2]
        away /= np.linalg.norm(away)
        yaw = float(np.arctan2(-away[0], away[1])) + float(self.rng.uniform(-0.1, 0.1))
        body = parts.free_body(spec, name, [*xy, BLOCK_HALF], parts.yaw_quat(yaw))
        parts.geom(
            body,
            f"{name}_geom",
            parts.BOX,
            [BLOCK_HALF] * 3,
            [1, 1, 1, 1],
            mass=0.04,
            material=f"{name}_mat",
        )
        self.add_object(name, f"letter block {letter}")

    def reading(self) -> str:
        """The letters in the row corridor, sorted along +y."""
        row = []
        for letter in self.letters:
            p = parts.body_pos(self.data, f"letter_block_{letter.lower()}")
            if abs(p[0] - self.row_x) < ROW_TOLERANCE_M and p[2] < 2.2 * BLOCK_HALF:
                row.append((p[1], letter))
        row.sort()
        gaps = np.diff([y for y, _ in row])
        if len(gaps) and gaps.max() > 1.8 * PITCH:
            return "".join(letter for _, letter in row) + " (gap)"
        return "".join(letter for _, letter in row)

    def evaluate(self) -> Evaluation:
        read = self.reading()
        return self.result(
            read == self.word,
            {"letters_in_row": float(len(read.split(" ")[0]))},
            message=f"row reads {read!r}, intended {self.word!r}",
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        points = {}
        for letter in self.letters:
            name = f"letter_block_{letter.lower()}"
            centre = parts.body_pos(self.data, name)
            points[f"{name}_body_center"] = centre
            points[f"{name}_top_center"] = centre + np.array([0, 0, BLOCK_HALF])
        return points

    def script_success(self) -> None:
        wrong = f"letter_block_{self.wrong.lower()}"
        right = f"letter_block_{self.word[self.typo_index].lower()}"
        slot = parts.body_pos(self.data, wrong)
        parts.teleport(self.model, self.data, wrong, [self.row_x + 0.2, -0.25, BLOCK_HALF + 0.001])
        parts.teleport(self.model, self.data, right, [slot[0], slot[1], BLOCK_HALF + 0.001])


THREAD_PITCH_M = 0.003  # rise per turn (exaggerated for visibility)
TURNS_TO_FREE = 2.0
NUT_APOTHEM, NUT_HALF_H = 0.016, 0.008
BOLT_R, BOLT_H = 0.008, 0.05
PLATE_H = 0.01


class UnscrewNut(Scene):
    """A black nut on a fixed bolt: a real screw (turning counter-clockwise raises it)."""

    name = "unscrew_nut"
    instructions = (
        "Unscrew the black nut",
        "Turn the black nut off its bolt",
        "Loosen and remove the black nut",
        "Rotate the black nut counter-clockwise until it comes off",
    )
    predicate = (
        "black nut turned at least 2 turns counter-clockwise (seen from above): off the thread"
    )

    def build(self, spec) -> None:
        rng = self.rng
        wide = self.condition == "realistic"
        spots = parts.place_apart(
            rng,
            [0.06, 0.06],
            x_range=(0.4, 0.68) if wide else (0.45, 0.62),
            y_range=(-0.28, 0.28) if wide else (-0.18, 0.18),
        )
        self._bolt(spec, "", spots[0], "black nut", [0.08, 0.08, 0.08, 1])
        self.has_distractor = bool(rng.random() < 0.5)
        if self.has_distractor:
            colours = {
                "silver": (0.75, 0.75, 0.78),
                "red": (0.75, 0.15, 0.1),
                "gold": (0.85, 0.7, 0.25),
            }
            colour, rgba = parts.pick_colour(rng, colours)
            self._bolt(spec, "other_", spots[1], f"{colour} nut", rgba)

    def _bolt(self, spec, prefix: str, xy: np.ndarray, label: str, rgba) -> None:
        bolt = parts.static_body(spec, f"{prefix}bolt", [*xy, 0.0])
        parts.geom(
            bolt,
            f"{prefix}bolt_plate",
            parts.BOX,
            [0.04, 0.04, PLATE_H / 2],
            [0.45, 0.45, 0.48, 1],
            pos=[0, 0, PLATE_H / 2],
        )
        parts.geom(
            bolt,
            f"{prefix}bolt_shaft",
            parts.CYLINDER,
            [BOLT_R, BOLT_H / 2],
            [0.6, 0.6, 0.62, 1],
            pos=[0, 0, PLATE_H + BOLT_H / 2],
        )
        body_name = f"{prefix}nut"
        start_yaw = float(self.rng.uniform(0, np.pi / 3))
        nut = bolt.add_body(
            name=body_name, pos=[0, 0, PLATE_H + NUT_HALF_H], quat=parts.yaw_quat(start_yaw)
        )
        turn_limit = 2 * np.pi * (TURNS_TO_FREE + 0.25)
        nut.add_joint(
            name=f"{body_name}_turn",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 0, 1],
            range=[0, turn_limit],
            frictionloss=0.05,
            damping=0.02,
            armature=0.001,
        )
        nut.add_joint(
            name=f"{body_name}_rise",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, 0, 1],
            range=[0, turn_limit / (2 * np.pi) * THREAD_PITCH_M + 0.001],
        )
        side = 2 * NUT_APOTHEM / np.sqrt(3)
        for k in range(3):
            parts.geom(
                nut,
                f"{body_name}_hex{k}",
                parts.BOX,
                [NUT_APOTHEM, side / 2, NUT_HALF_H],
                rgba,
                quat=parts.yaw_quat(k * np.pi / 3),
                mass=0.01,
            )
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT,
            name1=f"{body_name}_rise",
            name2=f"{body_name}_turn",
            data=[0, THREAD_PITCH_M / (2 * np.pi), 0, 0, 0] + [0] * 7,
            solref=[0.004, 1.0],
        )
        spec.add_exclude(bodyname1=f"{prefix}bolt", bodyname2=body_name)
        self.add_object(f"{prefix}bolt", "bolt" if not prefix else "other bolt")
        self.add_object(body_name, label)

    def bind(self, model, data) -> None:
        super().bind(model, data)
        self._turn = int(model.joint("nut_turn").qposadr[0])

    def turns(self) -> float:
        """Counter-clockwise turns (seen from above) of the black nut since the start."""
        return float(self.data.qpos[self._turn]) / (2 * np.pi)

    def evaluate(self) -> Evaluation:
        turns = self.turns()
        return self.result(
            turns >= TURNS_TO_FREE - 1e-6, {"turns_ccw": turns, "rise_m": turns * THREAD_PITCH_M}
        )

    def ground_truth_keypoints(self) -> dict[str, np.ndarray]:
        return {
            "black_nut_top_center": parts.local_to_world(self.data, "nut", [0, 0, NUT_HALF_H]),
            "bolt_top_center": parts.local_to_world(self.data, "bolt", [0, 0, PLATE_H + BOLT_H]),
        }

    def script_success(self) -> None:
        angle = 2 * np.pi * TURNS_TO_FREE
        self.data.qpos[self._turn] = angle
        self.data.qpos[self.model.joint("nut_rise").qposadr[0]] = (
            angle / (2 * np.pi) * THREAD_PITCH_M
        )
        mujoco.mj_forward(self.model, self.data)
