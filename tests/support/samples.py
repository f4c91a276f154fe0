"""A valid sample instance of every bus schema, for round-trip and bad-input tests."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np

from common.contracts import (
    artifact,
    grounding,
    messages,
    observation,
    outcome,
    program,
    robot,
    scene,
    skill,
)
from common.contracts import controllers as ctl
from common.contracts.base import Model, Pose
from common.contracts.registry import MODELS
from common.contracts.stages import STAGE_INPUTS

NOW = datetime(2026, 12, 13, 12, 0, 0, tzinfo=UTC)


def committed(client, run_id: str, stage: str, content, inputs=None, feedback_id=None):
    """Commit ``content`` as ``stage`` through a store client; ``inputs`` default to version
    1 of each of the stage's inputs (the stage table)."""
    if inputs is None:
        inputs = dict.fromkeys(STAGE_INPUTS[stage], 1)
    return client.commit(artifact_commit(run_id, stage, inputs, content, feedback_id))


def artifact_commit(
    run_id: str, stage: str, inputs: dict[str, int], content, feedback_id: str | None = None
) -> artifact.ArtifactCommit:
    """A commit of ``content`` as ``stage`` of ``run_id``, made by "test"."""
    return artifact.ArtifactCommit(
        run_id=run_id,
        stage=stage,
        inputs=inputs,
        feedback_id=feedback_id,
        provenance=artifact.Provenance(producer="test"),
        content=content,
    )


def robot_state() -> robot.RobotState:
    return robot.RobotState(
        time_s=1.25,
        joint_positions=[0.0, -1.2, 1.5, -1.9, -1.57, 0.0],
        joint_velocities=[0.0] * 6,
        tcp_pose=Pose(position=(0.35, 0.0, 0.4), quaternion=(0.0, 1.0, 0.0, 0.0)),
        wrench=(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
        gripper_width_m=0.085,
    )


def observation_sample(h: int = 48, w: int = 64) -> observation.Observation:
    rng = np.random.default_rng(0)
    return observation.Observation(
        rgb=rng.integers(0, 255, (h, w, 3), dtype=np.uint8),
        depth_m=rng.random((h, w), dtype=np.float32),
        segmentation=rng.integers(-1, 3, (h, w), dtype=np.int32),
        labels={0: "table", 1: "ball", 2: "basket"},
        intrinsics=observation.CameraIntrinsics(width=w, height=h, fx=50, fy=50, cx=32, cy=24),
        camera_pose=Pose(position=(1.2, 0.0, 0.8), quaternion=(0.5, -0.5, 0.5, -0.5)),
        robot_state=robot_state(),
    )


def lifted_skill() -> skill.LiftedSkill:
    return skill.LiftedSkill(
        steps=[
            skill.LiftedStep(
                subtask="approach",
                controllers=[
                    ctl.PosAlign(
                        control="eef_tcp",
                        reference="ball_body_center",
                        axis="world_z",
                        offset="$hover_height",
                    ),
                    ctl.PosAlign(control="eef_tcp", reference="ball_body_center", axis="world_x"),
                    ctl.AxisAlign(control="eef_z", reference="-world_z"),
                ],
                duration="$approach_time",
            ),
            skill.LiftedStep(
                subtask="grasp", controllers=[ctl.GripperControl(state="close", time=1)]
            ),
            skill.LiftedStep(
                subtask="erase",
                controllers=[
                    ctl.ForceConstant(axis="-surface_normal(board_surface_center)", force="$force"),
                    ctl.PosDMPSpiral(
                        center="board_surface_center",
                        axis="surface_normal(board_surface_center)",
                        radius=0.05,
                    ),
                ],
            ),
            skill.LiftedStep(
                subtask="misc",
                controllers=[
                    ctl.PosWaypoint(
                        control="eef_tcp",
                        reference="ball_body_center",
                        axis="world_z",
                        offsets=[0.1, (0.0, 0.05, 0.1)],
                    ),
                    ctl.AxisWaypoint(
                        control="eef_x", reference="world_x", about="world_z", angles=[0.5, 1.0]
                    ),
                    ctl.PosDMPLetter(origin="board_surface_center", axis="world_z", letter="G"),
                ],
            ),
        ],
        parameters=[
            skill.ParameterSpec(name="hover_height", quantity="length"),
            skill.ParameterSpec(name="approach_time", quantity="time"),
            skill.ParameterSpec(name="force", quantity="force"),
        ],
    )


def scene_facts_sample() -> scene.MeasuredScene:
    """A held sponge over a board, and a cup the view could not measure."""
    footprint = scene.Footprint(center=(0.5, 0.1), axes=((1.0, 0.0), (0.0, 1.0)), half=(0.04, 0.03))
    sponge = scene.MeasuredObject(
        label="sponge",
        top_z=0.12,
        bottom_z=0.08,
        support_z=0.0,
        underside_z=0.08,
        center=(0.5, 0.1, 0.1),
        footprint=footprint,
        width_m=0.06,
        width_yaw=1.5708,
        length_m=0.08,
        n_points=420,
        held=True,
    )
    return scene.MeasuredScene(
        objects=[sponge], unmeasured={"cup": "too few points of 'cup'"}, held="sponge"
    )


def grounding_sample() -> grounding.Grounding:
    ev = grounding.Evidence(method="geometric", pixel=(10.0, 20.0), segment_id=1, n_points=40)
    return grounding.Grounding(
        keypoints={
            "ball_body_center": grounding.GroundedKeypoint(
                position=(0.5, 0.1, 0.03), object="ball", evidence=ev
            )
        },
        axes={
            "surface_normal(board_surface_center)": grounding.GroundedAxis(
                vector=(0.0, 0.0, 1.0), object="whiteboard", evidence=ev
            )
        },
    )


def program_sample() -> program.Program:
    return program.Program(
        steps=[
            program.ProgramStep(
                name="approach",
                duration_s=2.0,
                timeout_s=8.0,
                max_speed_mps=0.25,
                controllers=[
                    ctl.PosAlign(
                        control="eef_tcp", reference="ball_body_center", axis="world_z", offset=0.1
                    )
                ],
            )
        ],
        features={
            "eef_tcp": program.ProgramFeature(definition="eef_tcp"),
            "ball_body_center": program.ProgramFeature(
                definition="ball_body_center", value=(0.5, 0.1, 0.03), object="ball"
            ),
            "world_z": program.ProgramFeature(definition="world_z"),
        },
        envelope=robot.SafetyEnvelope(),
        rendering="step 1 approach",
    )


def request() -> artifact.TaskRequest:
    return artifact.TaskRequest(
        instruction="Put the ball into the basket",
        scene="ball_basket",
        seed=3,
        tags={"suite": "unit"},
    )


def provenance() -> artifact.Provenance:
    return artifact.Provenance(
        producer="agents/x",
        provider="heuristic",
        latency_s=0.1,
        calls=[
            artifact.ProviderCall(
                provider="heuristic", model="rules", request={"role": "x"}, response={"ok": True}
            )
        ],
    )


def header(stage: str = "decomposition") -> artifact.ArtifactHeader:
    return artifact.ArtifactHeader(
        run_id="r1",
        stage=stage,
        version=2,
        inputs={"request": 1, "observation": 1},
        provenance=provenance(),
        created_at=NOW,
    )


def decomposition() -> skill.Decomposition:
    return skill.Decomposition(
        subtasks=[
            skill.Subtask(name="approach_ball", description="move above the ball"),
            skill.Subtask(name="grasp_ball", description="close on the ball"),
        ]
    )


def lifted_skill_of(subtasks: skill.Decomposition) -> skill.LiftedSkill:
    """:func:`lifted_skill`'s first steps named after ``subtasks``, one each (the answer a
    Skill Generator asked for those subtasks must give)."""
    sample = lifted_skill()
    steps = [
        step.model_copy(update={"subtask": subtask.name})
        for step, subtask in zip(sample.steps, subtasks.subtasks, strict=False)
    ]
    return sample.model_copy(update={"steps": steps})


def full_artifact() -> artifact.Artifact:
    return artifact.Artifact(**header().model_dump(), content=decomposition())


def work_item() -> messages.WorkItem:
    return messages.WorkItem(
        run_id="r1",
        stage="parameters",
        inputs={"lifted_skill": 1, "observation": 1},
        request=request(),
    )


def skill_sample() -> messages.Skill:
    return messages.Skill(
        name="ball-into-basket",
        instruction="put the ball into the basket",
        decomposition=decomposition(),
        lifted_skill=lifted_skill(),
        source_run="r1",
        created_at=NOW,
    )


def trajectory(n: int = 7) -> outcome.Trajectory:
    t = np.arange(n, dtype=np.float64) * 0.1
    return outcome.Trajectory(
        time_s=t,
        step_index=np.minimum(np.arange(n) // 3, 1).astype(np.int32),
        tcp_position=np.column_stack([0.4 + 0.01 * t, 0.0 * t, 0.3 - 0.02 * t]),
        tcp_quaternion=np.tile([0.0, 1.0, 0.0, 0.0], (n, 1)),
        force_measured=np.column_stack([0 * t, 0 * t, 5 + 0.1 * t]),
        force_commanded=np.column_stack([0 * t, 0 * t, 5 + 0 * t]),
        gripper_width_m=np.full(n, 0.085),
        errors={"approach/0:PosAlign": np.exp(-t)},
        # near the UR5e's home pose (elbow up, gripper down), the shoulder turning a little
        joint_positions=np.column_stack(
            [-0.39 + 0.1 * t, *np.tile([-1.96, 1.76, -1.37, -1.57, 1.18], (n, 1)).T]
        ),
    )


def _samples() -> dict[str, Model]:
    mark = artifact.RegroundMark(execution="e1", program=1, point=1, step=3)
    feedback = artifact.Feedback(
        run_id="r1", stage="parameters", text="lift higher", id="fb-1", created_at=NOW
    )
    error = artifact.ErrorRecord(
        run_id="r1",
        stage="grounding",
        code="grounding",
        reason="unknown object 'mug'; visible: cup",
        created_at=NOW,
    )
    command = robot.RobotCommand(
        tcp_target=Pose(position=(0.4, 0.0, 0.3)),
        force_directions=[(0.0, 0.0, -1.0)],
        force_n=[5.0],
    )
    execution = outcome.Execution(
        status="completed",
        robot_id="sim0",
        steps=[
            outcome.StepOutcome(
                index=0,
                name="approach",
                status="converged",
                duration_s=1.2,
                final_errors={"PosAlign[0]": 0.001},
            )
        ],
        sim_time_s=1.2,
        ticks=60,
        trajectory=trajectory(),
    )
    evaluation = outcome.Evaluation(
        success=True, predicate="ball in basket", metrics={"height": 0.02}
    )
    info = messages.RunInfo(run_id="r1", request=request(), created_at=NOW)
    n = 7
    return {
        "TaskRequest": request(),
        "Artifact": full_artifact(),
        "ArtifactHeader": header(),
        "ArtifactCommit": artifact.ArtifactCommit(
            run_id="r1",
            stage="program",
            inputs={"parameters": 1},
            provenance=provenance(),
            content=program_sample(),
        ),
        "ErrorRecord": error,
        "Feedback": feedback,
        "Observation": observation_sample(),
        "Decomposition": decomposition(),
        "LiftedSkill": lifted_skill(),
        "ParameterAssignment": skill.ParameterAssignment(
            values={
                "hover_height": skill.ParameterValue(value=10, unit="cm"),
                "offsets": skill.ParameterValue(value=[[0, 0, 0.1], [0, 0, 0.2]], unit="m"),
            }
        ),
        "Grounding": grounding_sample(),
        "MeasuredScene": scene_facts_sample(),
        "Program": program_sample(),
        "Execution": execution,
        "Evaluation": evaluation,
        "RobotState": robot_state(),
        "RobotCommand": command,
        "StepRequest": robot.StepRequest(command=command, duration_s=0.02),
        "ResetRequest": robot.ResetRequest(scene="ball_basket", seed=3, run_id="r1"),
        "ResetReply": robot.ResetReply(robot_state=robot_state(), scene="ball_basket", seed=3),
        "EvaluateRequest": robot.EvaluateRequest(run_id="r1", execution_version=1),
        "ErrorReply": messages.ErrorReply(code="schema", message="bad", hint="fix it"),
        "Ack": messages.Ack(detail="done"),
        "Empty": messages.Empty(),
        "RunInfo": info,
        "SubmitReply": messages.SubmitReply(run_id="r1"),
        "ArtifactQuery": messages.ArtifactQuery(run_id="r1", stage="program"),
        "RunQuery": messages.RunQuery(run_id="r1"),
        "RunDetail": messages.RunDetail(
            run=info, artifacts=[header()], errors=[error], feedback=[feedback]
        ),
        "RunList": messages.RunList(runs=[info]),
        "RunListQuery": messages.RunListQuery(limit=5, tag={"suite": "unit"}),
        "PendingQuery": messages.PendingQuery(stage="grounding", robot_id="sim0"),
        "PendingReply": messages.PendingReply(items=[work_item()]),
        "WorkItem": work_item(),
        "Skill": skill_sample(),
        "SkillSave": messages.SkillSave(run_id="r1", name="ball-into-basket"),
        "SkillQuery": messages.SkillQuery(name="ball-into-basket"),
        "SkillList": messages.SkillList(skills=[skill_sample()]),
        "RobotQueue": messages.RobotQueue(robot_id="sim0", open_runs=3, oldest_wait_s=12.5),
        "RobotQueues": messages.RobotQueues(
            robots=[messages.RobotQueue(robot_id="sim0", open_runs=3, pace_s=8.0)]
        ),
        "ArtifactAnnouncement": messages.ArtifactAnnouncement(
            header=header(), artifact=full_artifact()
        ),
        "Health": messages.Health(
            service="store",
            instance="h-1",
            version="0.1.0",
            pid=1,
            uptime_s=3.0,
            roles={"x": messages.RoleInfo(provider="h")},
        ),
        "TelemetryBatch": messages.TelemetryBatch(
            run_id="r1", step_names=["a"], samples=trajectory(n)
        ),
        "CommitReply": messages.CommitReply(header=header()),
        "ArtifactReply": messages.ArtifactReply(artifact=full_artifact()),
        "FeedbackReply": messages.FeedbackReply(feedback=feedback),
        "PromptQuery": messages.PromptQuery(run_id="r1", role="skill_generator", version=2),
        "PromptReply": messages.PromptReply(
            role="skill_generator",
            provider="anthropic",
            model="claude-test",
            inputs={"decomposition": 1, "observation": 1},
            system="You are the Skill Generator of GTA-2.",
            messages=[("user", ["Instruction: ...", "[image sha256:ab12]", "The subtasks:"])],
            images=[messages.PromptImage(sha256="ab12", width=640, height=480, png_bytes=9000)],
            schema_name="LiftedSkill",
            json_schema={"type": "object", "properties": {"steps": {}, "parameters": {}}},
            body={"model": "claude-test", "messages": []},
        ),
        "RegroundRequest": messages.RegroundRequest(
            run_id="r1",
            lifted_skill=1,
            observation=2,
            grounding=1,
            features=["basket_rim_center", "surface_normal(basket_rim_center)"],
            keep_objects=["ball"],
            mark=mark,
        ),
        "CompileRequest": messages.CompileRequest(
            run_id="r1", lifted_skill=1, parameters=1, grounding=2, mark=mark
        ),
    }


def all_samples() -> dict[str, Model]:
    """Schema name → a valid instance; covers every registered schema."""
    samples = _samples()
    missing = set(MODELS) - set(samples)
    assert not missing, f"add samples for {sorted(missing)}"
    return samples


def chain(until: str) -> list[tuple[str, Model]]:
    """(stage, sample content) of each stage from the observation through ``until``, in
    pipeline order (commit them with :func:`committed` to bring a run up to that stage)."""
    contents = {
        "observation": observation_sample(),
        "scene_facts": scene_facts_sample(),
        "decomposition": decomposition(),
        "lifted_skill": lifted_skill(),
        "parameters": all_samples()["ParameterAssignment"],
        "grounding": grounding_sample(),
        "program": program_sample(),
    }
    stages = list(contents)
    return [(stage, contents[stage]) for stage in stages[: stages.index(until) + 1]]
