"""The simulated robot as a separate process over real Zenoh: a second process (this test)
resets, observes and steps it; it commits observations for runs and evaluates them."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.artifact import ArtifactCommit, Provenance, TaskRequest
from common.contracts.base import Pose
from common.contracts.errors import PeerUnavailableError, RemoteError
from common.contracts.outcome import Execution
from common.contracts.robot import EvaluateRequest, ResetRequest, RobotCommand, StepRequest
from common.lib.perception.burst import BURST_FRAMES, fuse_burst
from common.runtime.robot_client import RemoteRobot
from common.runtime.store_client import StoreClient
from services.sim_robot.sim import SimRobot
from tests.support.deployment import play_robot, wait_alive, wait_for


@pytest.fixture
def robot_service(deployment):
    deployment.start("store")
    process = deployment.start("sim_robot", "--robot-id", "simA")
    with deployment.bus() as bus:
        wait_alive(bus, "store")
        wait_alive(bus, "sim_robot")
    return process


def first_answer(robot: RemoteRobot, request: ResetRequest):
    """The reply to ``request``, or None while a session opened a moment ago has not yet
    learnt the route to the robot's queryable from the router (Zenoh sends it after open)."""
    try:
        return robot.reset(request)
    except PeerUnavailableError:
        return None


def commands():
    for i in range(20):
        target = Pose(position=(0.35 + 0.004 * i, 0.02, 0.38), quaternion=(0.0, 1.0, 0.0, 0.0))
        yield StepRequest(command=RobotCommand(tcp_target=target), duration_s=0.02)


def test_a_second_process_resets_observes_and_steps_the_robot(deployment, robot_service):
    with deployment.bus() as bus, SimRobot("local") as local:
        robot = RemoteRobot(bus, "simA", timeout_s=10)
        reply = wait_for(
            lambda: first_answer(robot, ResetRequest(scene="ball_basket", seed=4)),
            10,
            "the robot's answer to reset",
        )
        assert reply.robot_state.time_s == 0.0
        local.reset(ResetRequest(scene="ball_basket", seed=4))
        observation = robot.observe()
        assert set(observation.labels.values()) >= {"ball", "basket", "table"}
        assert observation.depth_m.shape == (480, 640)
        for request in commands():
            remote_state = robot.step(request)
            local_state = local.step(request)
        assert remote_state.time_s == pytest.approx(0.4)
        # the same scene, seed and commands give the same state in another process, bit for bit
        assert remote_state.joint_positions == local_state.joint_positions
        assert remote_state.tcp_pose == local_state.tcp_pose
        with pytest.raises(RemoteError, match=r"unknown scene .ball_bascket.; valid: .*basket"):
            robot.reset(ResetRequest(scene="ball_bascket"))


def submit_ball_basket(store: StoreClient, seed: int, condition: str = "ideal") -> str:
    """Submit ball_basket on robot simA; returns the run id."""
    request = TaskRequest(
        instruction="put the ball into the basket",
        scene="ball_basket",
        seed=seed,
        condition=condition,
        robot_id="simA",
    )
    return store.submit(request)


def observation_of(store: StoreClient, run_id: str):
    """The run's observation artifact, once the robot has committed it."""
    wait_for(
        lambda: any(h.stage == "observation" for h in store.run(run_id).artifacts),
        60,
        "the observation of the run",
    )
    return store.read(run_id, "observation")


def test_run_start_commits_the_observation_and_evaluate_commits_the_evaluation(
    deployment, robot_service
):
    with deployment.bus() as bus, SimRobot("local") as local:
        store = StoreClient(bus)
        run_id = submit_ball_basket(store, seed=2)
        play_robot(bus, "simB")  # another robot, alive, whose work simA must leave alone
        other = store.submit(TaskRequest(instruction="x", scene="ball_basket", robot_id="simB"))
        observation = observation_of(store, run_id).content
        local.reset(ResetRequest(scene="ball_basket", seed=2))
        expected = local.observe()
        assert np.array_equal(observation.depth_m, expected.depth_m)
        assert observation.labels == expected.labels
        assert store.pending("observation", run_id=other)  # another robot's run is left alone

        robot = RemoteRobot(bus, "simA")
        robot.reset(ResetRequest(scene="ball_basket", seed=2, run_id=run_id))
        # evaluation needs an execution to refer to
        program_free = Execution(status="completed", robot_id="simA")
        commit = store.commit(
            ArtifactCommit(
                run_id=run_id,
                stage="execution",
                inputs={},
                provenance=Provenance(producer="t"),
                content=program_free,
            )
        )
        evaluation = robot.evaluate(
            EvaluateRequest(run_id=run_id, execution_version=commit.header.version)
        )
        assert evaluation.success is False  # the ball is still on the table
        stored = store.read(run_id, "evaluation")
        assert stored.content == evaluation and stored.inputs == {"execution": 1}
        with pytest.raises(RemoteError, match="is on run"):
            robot.evaluate(EvaluateRequest(run_id=other, execution_version=1))


def test_a_realistic_run_gets_the_realistic_observation_of_its_scene_and_seed(
    deployment, robot_service
):
    with deployment.bus() as bus, SimRobot("local") as local:
        store = StoreClient(bus)
        run_id = submit_ball_basket(store, seed=3, condition="realistic")
        stored = observation_of(store, run_id)
        local.reset(ResetRequest(scene="ball_basket", seed=3, condition="realistic"))
        expected = fuse_burst([local.observe() for _ in range(BURST_FRAMES)])  # the camera's burst
        assert np.array_equal(stored.content.depth_m, expected.depth_m)
        assert np.array_equal(stored.content.rgb, expected.rgb)
        assert stored.content.labels == expected.labels
        assert stored.content.camera_pose == expected.camera_pose
        assert stored.provenance.model == "ball_basket#3/realistic"
