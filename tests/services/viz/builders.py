"""A run's records for viz tests: a camera that looks at a table with a ball on it, and
artifacts with refined versions, feedback, failures and executions of any length."""

from __future__ import annotations

from datetime import timedelta

import numpy as np

from common.contracts import grounding, outcome
from common.contracts.artifact import Artifact, ErrorRecord, Feedback, Provenance
from common.contracts.base import Pose
from common.contracts.messages import RunDetail, RunInfo
from common.contracts.observation import CameraIntrinsics, Observation
from common.contracts.skill import ParameterAssignment, ParameterValue
from services.viz.recording import RunRecord
from tests.support import samples

RUN_ID = "run-viz-1"
BALL = np.array([0.5, 0.1, 0.03])
EYE = np.array([1.3, 0.0, 0.9])


def look_at(eye: np.ndarray, target: np.ndarray) -> Pose:
    """T_base_camera of an OpenCV-optical camera at ``eye`` looking at ``target``."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    matrix = np.eye(4)
    matrix[:3, :3] = np.column_stack([x, y, z])
    matrix[:3, 3] = eye
    return Pose.from_matrix(matrix)


def table_observation(h: int = 120, w: int = 160) -> Observation:
    """Depth of the table plane z = 0 as the camera sees it; the ball's disc is segment 1."""
    k = CameraIntrinsics(width=w, height=h, fx=0.9 * w, fy=0.9 * w, cx=w / 2, cy=h / 2)
    pose = look_at(EYE, np.array([0.45, 0.0, 0.0]))
    v, u = np.mgrid[0:h, 0:w]
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, float)], axis=-1)
    down = rays @ pose.rotation().T  # base-frame direction per pixel, camera z = 1
    t = np.where(down[..., 2] < -1e-6, -EYE[2] / np.minimum(down[..., 2], -1e-6), 0.0)
    depth = np.where(t < 3.0, t, 0.0).astype(np.float32)
    hits = EYE + down * t[..., None]
    segmentation = np.where(depth > 0, 0, -1).astype(np.int32)
    segmentation[np.linalg.norm(hits[..., :2] - BALL[:2], axis=-1) < 0.04] = 1
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[segmentation == 0] = (150, 110, 70)
    rgb[segmentation == 1] = (230, 40, 40)
    return Observation(
        rgb=rgb,
        depth_m=depth,
        segmentation=segmentation,
        labels={0: "table", 1: "ball"},
        intrinsics=k,
        camera_pose=pose,
        robot_state=samples.robot_state(),
    )


def ball_grounding() -> grounding.Grounding:
    evidence = grounding.Evidence(method="geometric", segment_id=1, segment_label="ball")
    return grounding.Grounding(
        keypoints={
            "ball_body_center": grounding.GroundedKeypoint(
                position=tuple(BALL), object="ball", evidence=evidence
            )
        },
        axes={
            "surface_normal(ball_body_center)": grounding.GroundedAxis(
                vector=(0.0, 0.0, 1.0), object="ball", evidence=evidence
            ),
            "world_z": grounding.GroundedAxis(
                vector=(0.0, 0.0, 1.0), evidence=grounding.Evidence(method="fixed")
            ),
        },
    )


def execution(n: int) -> outcome.Execution:
    steps = [
        outcome.StepOutcome(index=0, name="approach", status="converged", duration_s=0.2),
        outcome.StepOutcome(index=1, name="grasp", status="converged", duration_s=0.5),
    ]
    return outcome.Execution(
        status="completed",
        robot_id="sim0",
        steps=steps,
        sim_time_s=0.1 * n,
        ticks=5 * n,
        trajectory=samples.trajectory(n),
    )


def rows_of(trajectory: outcome.Trajectory, start: int, stop: int) -> outcome.Trajectory:
    """Samples ``start:stop`` of a trajectory (a telemetry batch)."""
    cut = slice(start, stop)
    fields = {
        name: getattr(trajectory, name)[cut]
        for name in (
            "time_s",
            "step_index",
            "tcp_position",
            "tcp_quaternion",
            "force_measured",
            "force_commanded",
            "gripper_width_m",
        )
    }
    joints = trajectory.joint_positions
    return outcome.Trajectory(
        **fields,
        errors={k: v[cut] for k, v in trajectory.errors.items()},
        joint_positions=None if joints is None else joints[cut],
    )


class RunBuilder:
    """Artifacts committed one after the other, a second apart; ``record()`` is the run."""

    def __init__(self, run_id: str = RUN_ID) -> None:
        self.run_id = run_id
        self.artifacts: list[Artifact] = []
        self.errors: list[ErrorRecord] = []
        self.feedback: list[Feedback] = []
        self.add("request", samples.request())

    def _at(self) -> object:
        return samples.NOW + timedelta(
            seconds=len(self.artifacts) + len(self.errors) + len(self.feedback)
        )

    def add(
        self,
        stage: str,
        content: object,
        inputs: dict | None = None,
        feedback_id: str | None = None,
    ) -> Artifact:
        version = 1 + sum(a.stage == stage for a in self.artifacts)
        artifact = Artifact(
            run_id=self.run_id,
            stage=stage,
            version=version,
            inputs=inputs or {},
            feedback_id=feedback_id,
            provenance=Provenance(producer="test/1", provider="heuristic"),
            created_at=self._at(),
            content=content,
        )
        self.artifacts.append(artifact)
        return artifact

    def give_feedback(self, stage: str, text: str) -> Feedback:
        feedback = Feedback(
            run_id=self.run_id,
            stage=stage,
            text=text,
            id=f"fb-{len(self.feedback) + 1}",
            created_at=self._at(),
        )
        self.feedback.append(feedback)
        return feedback

    def fail(self, stage: str, reason: str) -> ErrorRecord:
        error = ErrorRecord(
            run_id=self.run_id,
            stage=stage,
            code="grounding",
            reason=reason,
            hint="look again",
            id=len(self.errors) + 1,
            created_at=self._at(),
        )
        self.errors.append(error)
        return error

    def record(self) -> RunRecord:
        detail = RunDetail(
            run=RunInfo(run_id=self.run_id, request=samples.request(), created_at=samples.NOW),
            artifacts=[a.header() for a in self.artifacts],
            errors=self.errors,
            feedback=self.feedback,
        )
        return RunRecord(detail=detail, artifacts={(a.stage, a.version): a for a in self.artifacts})


def full_run(samples_per_execution: int = 50) -> RunBuilder:
    """A run through evaluation whose parameters were refined by feedback and re-executed."""
    run = RunBuilder()
    run.add("observation", table_observation(), {"request": 1})
    run.add("scene_facts", samples.scene_facts_sample(), {"observation": 1})
    run.add("decomposition", samples.decomposition(), {"request": 1, "observation": 1})
    run.add(
        "lifted_skill",
        samples.lifted_skill(),
        {"decomposition": 1, "observation": 1, "scene_facts": 1},
    )
    run.fail("grounding", "unknown object 'mug'; visible: ball, table")
    run.add("grounding", ball_grounding(), {"lifted_skill": 1, "observation": 1})
    run.add(
        "parameters",
        ParameterAssignment(values={"hover_height": ParameterValue(value=10, unit="cm")}),
        {"lifted_skill": 1},
    )
    run.add("program", samples.program_sample(), {"parameters": 1, "grounding": 1})
    run.add("execution", execution(samples_per_execution), {"program": 1})
    run.add(
        "evaluation",
        outcome.Evaluation(success=False, predicate="ball in basket"),
        {"execution": 1},
    )
    feedback = run.give_feedback("parameters", "lift the ball higher before moving")
    run.add(
        "parameters",
        ParameterAssignment(values={"hover_height": ParameterValue(value=20, unit="cm")}),
        {"lifted_skill": 1},
        feedback_id=feedback.id,
    )
    run.add("program", samples.program_sample(), {"parameters": 2, "grounding": 1})
    run.add("execution", execution(samples_per_execution), {"program": 2})
    run.add(
        "evaluation",
        outcome.Evaluation(success=True, predicate="ball in basket", metrics={"height_m": 0.02}),
        {"execution": 2},
    )
    return run
