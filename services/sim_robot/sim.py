"""``SimRobot``: the simulated UR5e-class arm, in process, implementing ``common.Robot``.

Lockstep semantics (the executor relies on them):

* ``reset``: build the scene for (scene, seed), settle it with the arm holding home, reset
  the clock to 0 and the task monitors; bit-for-bit reproducible.
* ``step``: apply the command for exactly ``round(duration_s / dt)`` physics steps, the
  Cartesian controller running at every step; return the state at the end.
* ``observe``: render the fixed camera without advancing time.
* ``evaluate``: the scene's success predicate, from simulator state.

The wrench sign convention is the controller's (see ``controller``): the environment's
wrench on the tool at the TCP, base frame; pressing down with 5 N reads ``wrench[2] = +5``.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pinocchio as pin

from common.contracts.base import Pose
from common.contracts.errors import ConflictError
from common.contracts.observation import Observation
from common.contracts.outcome import Evaluation
from common.contracts.perturbations import perturbation
from common.contracts.robot import (
    EvaluateRequest,
    GripperCommand,
    ResetReply,
    ResetRequest,
    RobotCommand,
    RobotState,
    StepRequest,
)
from services.sim_robot import sensing
from services.sim_robot.camera import Camera, Offscreen, camera_pose, intrinsics_for
from services.sim_robot.controller import CartesianController, ControlReport, ControlTarget
from services.sim_robot.disturbance import Disturber
from services.sim_robot.envelope import SetpointFilter, command_target
from services.sim_robot.robot_model import (
    ARM_ACTUATORS,
    ARM_JOINTS,
    FINGER_HALF_STROKE_M,
    FINGER_JOINTS,
    GRIPPER_ACTUATOR,
    HOME_TCP_POSITION_M,
    HOME_TCP_ROTATION,
    ROBOT_ROOT_BODY,
    RobotModel,
)
from services.sim_robot.scenes import Scene, scene_class
from services.sim_robot.scenes.clutter import add_clutter
from services.sim_robot.sensors.rig import sample_rig
from services.sim_robot.world import (
    CAMERA_LOOK_AT_M,
    CAMERA_NAME,
    CAMERA_POSITION_M,
    PhysicsOptions,
    base_world_spec,
)

log = logging.getLogger(__name__)

OPEN_FORCE_N = 30.0  # per jaw, when opening
OPEN_RAMP_M = 0.004
"""Opening to a width, the jaw force falls off over the last this many metres (m)."""
OPEN_DAMPING_S = 0.02
"""Opening to a width, the fingers' speed times this counts against the distance left (s)."""
HOLD_MIN_WIDTH_M = 0.004  # narrower than this the jaws closed on nothing
HOLD_MAX_FINGER_SPEED = 0.01  # m/s: still closing freely above this
SETTLE_MIN_S = 0.3
SETTLE_MAX_S = 2.0
SETTLE_SPEED_MPS = 2e-3
FT_FILTER_TAU_S = 0.01  # F/T sensor low-pass (first order, ≈16 Hz), a real sensor's modest filter


def home_command(gripper: GripperCommand | None = None) -> RobotCommand:
    """Hold the home pose (TCP at (0.35, 0, 0.40) m, approach down)."""
    return RobotCommand(
        tcp_target=Pose.from_matrix(_pose_matrix(HOME_TCP_POSITION_M, HOME_TCP_ROTATION)),
        gripper=gripper or GripperCommand(action="open"),
    )


def _pose_matrix(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = position
    return matrix


class SimRobot:
    """A simulated robot with its world; construct cheaply, ``reset`` to load a scene."""

    def __init__(
        self,
        robot_id: str = "sim0",
        physics: PhysicsOptions | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        self.robot_id = robot_id
        self.physics = physics or PhysicsOptions()
        self.width, self.height = width, height
        self.q_home = RobotModel().home_configuration()
        self._scene: Scene | None = None
        self._offscreen: Offscreen | None = None  # one GL context for the robot's lifetime
        self._camera: Camera | None = None
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._sensor: sensing.RealisticSensor | None = None
        self._episodes = 0
        self._rendered: tuple[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] | None
        self._rendered = None
        self._disturber: Disturber | None = None

    # --- context management -----------------------------------------------------------
    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release the renderer."""
        self._camera = None
        if self._offscreen is not None:
            self._offscreen.close()
            self._offscreen = None

    @property
    def scene(self) -> Scene:
        """The current scene (after ``reset``)."""
        if self._scene is None:
            raise ConflictError("no scene loaded", hint="reset the robot to a scene first")
        return self._scene

    # --- Robot protocol ---------------------------------------------------------------
    def reset(self, request: ResetRequest) -> ResetReply:
        """Build ``request.scene`` for ``request.seed``, settle it, start the episode."""
        scene = scene_class(request.scene)(request.seed, request.condition)
        rig = None
        if request.condition == "realistic":
            rig = sample_rig(request.scene, request.seed, CAMERA_POSITION_M, CAMERA_LOOK_AT_M)
        spec = base_world_spec(self.physics, self.width, self.height, rig)
        scene.build(spec)
        if rig is not None:
            add_clutter(spec, scene, rig.clutter_rng())
        model = spec.compile()
        if scene.noslip_iterations is not None:
            model.opt.noslip_iterations = scene.noslip_iterations
        data = mujoco.MjData(model)
        self._camera = None  # the next observation loads the new model into the renderer
        self.model, self.data, self._scene = model, data, scene
        self._sensor = sensing.RealisticSensor(rig) if rig is not None else None
        self._bind_robot(scene)
        scene.bind(model, data)
        scene.prepare()
        mujoco.mj_forward(model, data)
        self._settle(scene)
        data.time = 0.0
        self._tick = 0  # monitors run on multiples of monitor_every steps of episode time
        self._episodes += 1
        scene.start_episode()
        self._violations = []
        self._disturber = None
        if request.perturbation is not None:
            chosen = perturbation(request.perturbation, request.scene)
            self._disturber = Disturber(chosen, model, data, request.seed)
        log.info(
            "robot %s reset to %s seed %d (%s)",
            self.robot_id,
            request.scene,
            request.seed,
            request.condition,
        )
        return ResetReply(robot_state=self.state(), scene=request.scene, seed=request.seed)

    def observe(self) -> Observation:
        """Render RGB, depth and segmentation of the camera (time does not advance).

        ``ideal``: the renderer's arrays and segments, the true camera pose. ``realistic``:
        the same arrays through the rig's sensor models (``sensing.sense``); the n-th
        observation after a reset draws the n-th frame's noise.
        """
        model, data = self._loaded()
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        if self._camera is None:
            if self._offscreen is None:
                self._offscreen = Offscreen(self.width, self.height)
            self._camera = Camera(self._offscreen, model, CAMERA_NAME)
        camera_id = self._camera.camera_id
        rendered = self._render()
        intrinsics = intrinsics_for(model, camera_id, self.width, self.height)
        pose = camera_pose(data, camera_id)
        labels = dict(self._labels)
        if self._sensor is None:
            rgb, depth, segmentation = (array.copy() for array in rendered)
        else:
            rgb, depth, segmentation, labels, pose = self._sensor.observe(
                model,
                data,
                geom_segment=self._geom_segment,
                labels=labels,
                camera_id=camera_id,
                rendered=rendered,
                intrinsics=intrinsics,
                pose=pose,
            )
        return Observation(
            rgb=rgb,
            depth_m=depth,
            segmentation=segmentation,
            labels=labels,
            intrinsics=intrinsics,
            camera_pose=pose,
            robot_state=self.state(),
            camera_name=CAMERA_NAME,
        )

    def _render(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The renderer's RGB, depth and segments of the world as it is now: rendered again
        only after the world moved (a burst of a still world renders once; each frame's
        sensor noise is drawn on it)."""
        assert self._camera is not None and self.data is not None
        now = (self._episodes, self._tick)
        if self._rendered is None or self._rendered[0] != now:
            arrays = self._camera.render(self.data, self._geom_segment)
            for array in arrays:
                array.flags.writeable = False  # shared by the frames: nobody may edit them
            self._rendered = (now, arrays)
        return self._rendered[1]

    def step(self, request: StepRequest) -> RobotState:
        """Apply ``request.command`` for ``request.duration_s`` of simulated time."""
        model = self._loaded()[0]
        self._apply(request.command, request.duration_s)
        for _ in range(max(1, round(request.duration_s / model.opt.timestep))):
            self._physics_step()
        state = self.state()
        if self._disturber is not None:
            self._disturber.after_step(state)
        return state

    def evaluate(self, request: EvaluateRequest | None = None) -> Evaluation:
        """The current scene's success predicate (simulator state)."""
        self._loaded()
        return self.scene.evaluate()

    # --- state ------------------------------------------------------------------------
    def state(self) -> RobotState:
        """The robot's state now; drains the violations collected since the last state."""
        data = self._loaded()[1]
        q, dq = data.qpos[self._q].copy(), data.qvel[self._dq].copy()
        tcp_pose, twist, wrench = self._measure(q, dq)
        finger_q = float(data.qpos[self._finger_qadr])
        width = 2.0 * finger_q
        finger_speed = abs(float(data.qvel[self._finger_dadr]))
        holding = (
            self._grip_action == "close"
            and width > HOLD_MIN_WIDTH_M
            and finger_speed < HOLD_MAX_FINGER_SPEED
        )
        violations, self._violations = self._violations, []
        return RobotState(
            time_s=float(data.time),
            joint_positions=q.tolist(),
            joint_velocities=dq.tolist(),
            tcp_pose=tcp_pose,
            tcp_twist=tuple(float(v) for v in twist),
            wrench=tuple(float(v) for v in wrench),
            gripper_width_m=width,
            holding=holding,
            violations=violations,
            mode="lockstep",
        )

    # --- internals --------------------------------------------------------------------
    def _loaded(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        if self.model is None or self.data is None:
            raise ConflictError(
                f"robot {self.robot_id} has no scene loaded", hint="call reset(scene, seed) first"
            )
        return self.model, self.data

    def _bind_robot(self, scene: Scene) -> None:
        model, data = self.model, self.data
        self._q = _index(model.joint(n).qposadr[0] for n in ARM_JOINTS)
        self._dq = _index(model.joint(n).dofadr[0] for n in ARM_JOINTS)
        self._act = _index(model.actuator(n).id for n in ARM_ACTUATORS)
        self._grip_act = model.actuator(GRIPPER_ACTUATOR).id
        self._finger_qadr = model.joint(FINGER_JOINTS[0]).qposadr[0]
        self._finger_dadr = model.joint(FINGER_JOINTS[0]).dofadr[0]
        finger_qadr = [model.joint(n).qposadr[0] for n in FINGER_JOINTS]
        force, torque = model.sensor("wrist_force").adr[0], model.sensor("wrist_torque").adr[0]
        self._ft_index = _index([*range(force, force + 3), *range(torque, torque + 3)])
        dt = model.opt.timestep
        self._ft_alpha = dt / (FT_FILTER_TAU_S + dt)
        self._ft = np.zeros(6)
        self._ft_change = np.zeros(6)
        self._tick = 0
        tool = scene.tool
        self.robot = RobotModel(payload=tool.payload if tool else None)
        self.controller = CartesianController(self.robot, model.opt.timestep, self.q_home)
        data.qpos[self._q] = self.q_home
        grip_q = tool.grip_half_width_m if tool else FINGER_HALF_STROKE_M
        data.qpos[finger_qadr] = grip_q
        self._setpoint = SetpointFilter(HOME_TCP_POSITION_M, HOME_TCP_ROTATION)
        self._grip_width: float | None = None
        grip = GripperCommand(action="close", force_n=20.0) if tool else None
        self._violations: list[str] = []
        self._apply(home_command(grip), 1.0)
        self._segments(scene)

    def _segments(self, scene: Scene) -> None:
        """geom id → segment id, one segment per label (table, robot, scene objects)."""
        model = self.model
        label_of_body = {model.body("table").id: "table", model.body(ROBOT_ROOT_BODY).id: "robot"}
        for obj in scene.objects:
            label_of_body[model.body(obj.body).id] = obj.label
        ids: dict[str, int] = {}
        for label in ["table", "robot", *[o.label for o in scene.objects]]:
            ids.setdefault(label, len(ids))
        lookup = np.full(model.ngeom, -1, dtype=np.int32)
        for g in range(model.ngeom):
            body = int(model.geom_bodyid[g])
            while body != 0 and body not in label_of_body:
                body = int(model.body_parentid[body])
            if body in label_of_body:
                lookup[g] = ids[label_of_body[body]]
        self._geom_segment = lookup
        self._labels = {i: label for label, i in ids.items()}

    def _apply(self, command: RobotCommand, duration_s: float) -> None:
        sp = self._setpoint
        target, grip_force, notes, travel = command_target(command, sp, duration_s)
        # The set-point travels to the target evenly over the command's duration (the
        # executor's 50 Hz increments become a smooth motion), never faster than the envelope.
        dt = self.model.opt.timestep
        span = max(duration_s, dt)
        speed = min(command.envelope.max_speed_mps, travel.dist_m / span)
        angular = min(command.envelope.max_angular_speed_radps, travel.turn_rad / span)
        sp.plan(target.position_m, target.rotation, speed, angular, dt, rotvec=travel.rotvec)
        # the controller tracks the moving set-point: the target refers to its arrays
        target.position_m, target.rotation = sp.position_m, sp.rotation
        target.velocity_mps, target.angular_velocity_radps = (
            sp.velocity_mps,
            sp.angular_velocity_radps,
        )
        self._goal = target
        self._grip_action = command.gripper.action
        ctrl = -2.0 * grip_force if command.gripper.action == "close" else 2.0 * OPEN_FORCE_N
        self._grip_ctrl = ctrl  # coupled jaws: actuator force = the two jaw forces together
        self._grip_width = command.gripper.width_m if command.gripper.action == "open" else None
        self._note(notes)

    def _opening_force(self, width_m: float) -> float:
        """Jaw force (N, both jaws) opening the fingers to ``width_m`` apart: the full opening
        force far from it, falling off over the last :data:`OPEN_RAMP_M`, damped by the
        fingers' speed (a servo's position loop, the way a parallel gripper moves to a
        width)."""
        data = self.data
        width = 2.0 * float(data.qpos[self._finger_qadr])
        speed = 2.0 * float(data.qvel[self._finger_dadr])
        drive = (width_m - width) / OPEN_RAMP_M - OPEN_DAMPING_S * speed / OPEN_RAMP_M
        return 2.0 * OPEN_FORCE_N * float(np.clip(drive, -1.0, 1.0))

    def _note(self, notes: list[str]) -> None:
        for note in notes:
            if note not in self._violations:
                self._violations.append(note)

    def _physics_step(self) -> None:
        model, data, goal = self.model, self.data, self._goal
        self._setpoint.advance()
        controller = self.controller
        tau = controller.compute(data.qpos[self._q], data.qvel[self._dq], self._ft[:3], goal)
        report = controller.report
        if report.force_clamped_n or report.speed_governed_mps:
            self._note_limits(report)
        data.ctrl[self._act] = tau
        data.ctrl[self._grip_act] = (
            self._grip_ctrl if self._grip_width is None else self._opening_force(self._grip_width)
        )
        mujoco.mj_step(model, data)
        ft, change = self._ft, self._ft_change
        np.subtract(data.sensordata[self._ft_index], ft, out=change)
        change *= self._ft_alpha
        ft += change
        self._tick += 1
        every = self._scene.monitor_every
        if every and self._tick % every == 0:
            self._scene.monitor()

    def _note_limits(self, report: ControlReport) -> None:
        goal = self._goal
        if report.force_clamped_n:
            self._note(
                [
                    f"force {report.force_clamped_n:.1f} > {goal.max_force_n:.1f} N "
                    "(impedance clamped)"
                ]
            )
        if report.speed_governed_mps:
            self._note(
                [
                    f"tcp speed {report.speed_governed_mps:.2f} > "
                    f"{goal.max_speed_mps:.2f} m/s (braked)"
                ]
            )

    def _measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[Pose, np.ndarray, np.ndarray]:
        """TCP pose, twist and the filtered F/T wrench at the TCP (base frame)."""
        robot = self.robot
        pin.computeJointJacobians(robot.model, robot.data, q)
        pin.updateFramePlacement(robot.model, robot.data, robot.tcp_frame)
        jac = pin.getFrameJacobian(
            robot.model, robot.data, robot.tcp_frame, pin.LOCAL_WORLD_ALIGNED
        )
        tcp = robot.data.oMf[robot.tcp_frame]
        wrench = self.controller.external_wrench(self._ft[:3], self._ft[3:], tcp)
        x, y, z, w = pin.Quaternion(tcp.rotation).coeffs()
        if w < 0.0:
            x, y, z, w = -x, -y, -z, -w
        p = tcp.translation
        pose = Pose(
            position=(float(p[0]), float(p[1]), float(p[2])),
            quaternion=(float(w), float(x), float(y), float(z)),
        )
        return pose, jac @ dq, wrench

    def _settle(self, scene: Scene) -> None:
        model, data = self.model, self.data
        bodies = scene.free_bodies()
        dofs = [model.jnt_dofadr[model.body_jntadr[b]] for b in bodies]
        steps_min = round(SETTLE_MIN_S / model.opt.timestep)
        steps_max = round(SETTLE_MAX_S / model.opt.timestep)
        for i in range(steps_max):
            self._physics_step()
            if i >= steps_min and i % 25 == 0:
                speeds = [np.linalg.norm(data.qvel[d : d + 3]) for d in dofs]
                if not speeds or max(speeds) < SETTLE_SPEED_MPS:
                    break


def _index(values) -> slice | np.ndarray:
    """A slice when the indices are consecutive (numpy views, no copy), else an index array."""
    indices = [int(v) for v in values]
    if indices == list(range(indices[0], indices[0] + len(indices))):
        return slice(indices[0], indices[0] + len(indices))
    return np.array(indices)


__all__ = ["ControlTarget", "SimRobot", "home_command"]
