"""The MuJoCo twin of the rig: Panda + STS finger + cabinet under impedance control.

One :class:`Twin` owns one MjModel/MjData and one renderer. It is not thread-safe:
only the thread that created it may call it (the backend's rig thread).

Time: the physics step is the model's timestep (1 ms); the controller recomputes its
torques every other step (500 Hz, held between); the policy interface runs at 10 Hz (:meth:`step_control`
advances 0.1 s). Frames and units are in the module docstrings of ``sim``: world z
up, the tool frame is the STS membrane (site ``tool``, +z out of the membrane),
quaternions wxyz.

Reset means reset: after :meth:`Twin.reset` everything that shapes the episode (MuJoCo
state and solver warm-start, doors and hinge locks, controller, hand, the STS's mode
history and image noise) depends only on the task and the seed, never on what ran
before. Entry points that step, reset or draw raise :class:`sim.errors.TwinFailure`
when the twin itself fails (also when MuJoCo finds the physics diverged and resets it).

Its parts live beside it: the start-posture search (:mod:`sim.start_pose`), the
teacher's hand on the wrist (:mod:`sim.hand`), the contact wrench on the membrane
(:mod:`sim.contact`), the doors and their springs (:mod:`sim.cabinet`), the controller
(:mod:`sim.controller`) and the STS camera (:mod:`sim.sts`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim import frustum, scene
from sim.cabinet import DOORS, DoorModel, HingeSpring
from sim.contact import membrane_wrench
from sim.contract import (
    ACTION_DELTA_DIM,
    CONTROL_HZ,
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    MAX_STEP_ROT_RAD,
    MAX_STEP_TRANS_M,
    STS_MODES,
    StsMode,
    cap_tool_delta,
)
from sim.controller import FREEDRIVE, STIFF, ImpedanceController, ImpedanceGains
from sim.errors import ActionError, TwinFailure, twin_call
from sim.hand import HandGains, HandSpring
from sim.ik import solve_ik
from sim.start_pose import Q_SEED, nominal_joints
from sim.tasks import TaskSpec, get_task, nominal_start, randomise_start, tool_quat_for_press
from sim.transforms import compose_tool_delta, mat_to_quat, quat_to_mat

log = logging.getLogger(__name__)

__all__ = ["Twin", "TwinConfig"]


@dataclass(frozen=True)
class TwinConfig:
    """Settings of the twin. Caps are per control step (defaults: :mod:`sim.contract`)."""

    control_hz: float = CONTROL_HZ  # the policy interface
    controller_hz: float = 500.0  # the impedance controller (torques held between updates)
    max_step_trans: float = MAX_STEP_TRANS_M  # m, cap on the norm of an action's translation
    max_step_rot: float = MAX_STEP_ROT_RAD  # rad, cap on the norm of an action's rotation
    hand_stiffness: float = 300.0  # N/m, the "hand" spring pulling the wrist in teach
    hand_damping: float = 25.0  # N s/m
    hand_rot_stiffness: float = 3.0  # Nm/rad
    hand_rot_damping: float = 0.3  # Nm s/rad
    spring: HingeSpring = field(default_factory=HingeSpring)
    render: bool = True
    sts_latency_frames: int = 0  # 1 = the mode change shows one frame late
    #: STS optics preset (sim.sts.config.STS_OPTICS: "real-matched", "narrow"); None =
    #: $STS_STUDIO_STS_OPTICS (``sts-studio --sts-optics``), else "real-matched"
    sts_optics: str | None = None
    #: seeds the STS camera's image noise (``StsSimConfig.seed``): another seed is another
    #: camera of the same model, e.g. to measure how far the noise alone moves F~
    #: (``sts-studio bench codecs``' noise-redraw row)
    sts_noise_seed: int = 0

    def __post_init__(self) -> None:
        if self.sts_optics is not None:
            from sim.sts.config import check_sts_optics

            check_sts_optics(self.sts_optics)

    def sts_optics_name(self) -> str:
        """The STS optics preset this twin uses (see ``sts_optics``)."""
        from sim.sts.config import default_sts_optics

        if self.sts_optics is not None:
            return self.sts_optics
        return default_sts_optics()


#: the twin is at rest when no joint (arm or door) moves faster than this, rad/s: an idle
#: period then skips the physics (Twin.may_rest)
REST_QVEL = 1e-4

_BAD_PHYSICS = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)


def _bad_physics_count(data: mujoco.MjData) -> int:
    """How often MuJoCo has reset ``data`` for diverged physics since the last reset."""
    return sum(int(data.warning[w].number) for w in _BAD_PHYSICS)


class Twin:
    """The simulated rig. See the module docstring for threading and units."""

    def __init__(
        self, config: TwinConfig = TwinConfig(), model: mujoco.MjModel | None = None
    ) -> None:
        self.config = config
        self.model = model if model is not None else scene.load_model()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.dt = float(m.opt.timestep)
        self.substeps = max(1, round(1.0 / (config.control_hz * self.dt)))
        self.control_every = max(1, round(1.0 / (config.controller_hz * self.dt)))
        self._physics_count = 0
        self.controller = ImpedanceController(m, self.data, STIFF)
        self._ctrl = self.data.ctrl[:7]  # a view: written at each controller update
        self.doors = DoorModel(m, self.data, config.spring)
        self.tool_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, scene.TOOL_SITE)
        self.hand_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, scene.HAND_BODY)
        self.membrane = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, scene.MEMBRANE_GEOM)
        self.handle_geoms = {
            key: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, d.handle_geom)
            for key, d in DOORS.items()
        }
        self._robot_geoms = scene.robot_geom_ids(m)
        self.freedrive = False
        self.sts_mode: StsMode = "tactile"
        self.task: TaskSpec | None = None
        self.seed: int | None = None
        self.step_count = 0
        self.hand = HandSpring(
            self.data,
            self.hand_body,
            self.tool_site,
            HandGains(
                config.hand_stiffness,
                config.hand_damping,
                config.hand_rot_stiffness,
                config.hand_rot_damping,
            ),
        )
        self._max_closing = {k: 0.0 for k in DOORS}
        #: set by the owner (the rig, while no program runs and nothing records): a
        #: period may skip the physics while the twin is at rest (see step_control)
        self.may_rest = False
        self._stirred = True  # a command or reset since the last period that stepped
        self.rested_periods = 0
        self._renderer: mujoco.Renderer | None = None
        self._wrist_view: tuple[mujoco.MjvCamera, mujoco.MjvOption] | None = None
        self._sts = None
        self._nominal_cache: dict[str, np.ndarray] = {}
        self._episode_seed = 0
        self.reset_to_joints(Q_SEED)

    # ----------------------------------------------------------------- reset
    @twin_call
    def reset(self, task: str, seed: int) -> None:
        """Put the doors in the task's start state and the tool at the seeded start pose."""
        spec = get_task(task)
        mujoco.mj_resetData(self.model, self.data)
        self._set_doors(spec)
        self.data.qpos[:7] = Q_SEED
        mujoco.mj_forward(self.model, self.data)
        pos, quat = self.nominal_start_pose(spec)
        q_nominal = self._nominal_joints(spec, pos, quat)
        pos, quat = randomise_start(pos, quat, spec, seed)
        q = solve_ik(self.model, pos, quat, q_nominal, iters=500)
        self.task, self.seed = spec, int(seed)
        self._reset_state(q, int(seed))

    def _set_doors(self, spec: TaskSpec) -> None:
        """Unlocked doors, the task's door at its start angle, the other one closed."""
        for key in DOORS:
            self.doors.lock(key, False)
            self.doors.set_angle(key, spec.door_start if key == spec.door else 0.0)

    def _nominal_joints(self, spec: TaskSpec, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """:func:`sim.start_pose.nominal_joints`, cached per task (it is deterministic)."""
        if spec.name not in self._nominal_cache:
            self._nominal_cache[spec.name] = nominal_joints(self.model, self.doors, spec, pos, quat)
        return self._nominal_cache[spec.name]

    @twin_call
    def reset_calibration(
        self, seed: int, gap: tuple[float, float] = (0.001, 0.003), lateral: float = 0.004
    ) -> None:
        """Calibration start: the glass-knob door locked shut and the membrane facing the
        knob ``gap`` m (uniform, seeded) away from touching it, stiff, with the contact
        point moved up to ``lateral`` m off the membrane centre (demos do not touch the
        knob dead centre either)."""
        rng = np.random.default_rng(seed)
        self.reset("GlassKnobOpen", seed)
        self.doors.lock("knob", True)
        mujoco.mj_forward(self.model, self.data)
        point, press = self.doors.contact_point("knob")
        quat = tool_quat_for_press(press)
        side = quat_to_mat(quat)[:, :2] @ rng.uniform(-lateral, lateral, 2)
        pos = point - rng.uniform(*gap) * press + side
        q = solve_ik(self.model, pos, quat, self.q())
        self._reset_state(q, int(seed))
        self.doors.lock("knob", True)

    def nominal_start_pose(self, spec: TaskSpec) -> tuple[np.ndarray, np.ndarray]:
        contact, press = self.doors.contact_point(spec.door)
        _, rot = self.doors.hinge_frame(spec.door)
        door_normal = -rot[:, 0]  # door bodies' -x faces the robot
        return nominal_start(contact, press, door_normal, spec)

    @twin_call
    def reset_to_joints(self, q: np.ndarray, task: str | None = None, seed: int = 0) -> None:
        """Start from joint angles ``q`` (7,) rad, e.g. a raw demo's stored start joints;
        with ``task`` the doors are put in that task's start state; ``seed`` seeds the
        STS image noise."""
        q = np.asarray(q, float)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ActionError(f"start joints must be 7 finite angles in rad, got {q!r}")
        mujoco.mj_resetData(self.model, self.data)
        if task is not None:
            spec = get_task(task)
            self._set_doors(spec)
            self.task = spec
        self._reset_state(q, int(seed))

    def _reset_state(self, q: np.ndarray, seed: int) -> None:
        self._physics_count = 0
        self._episode_seed = seed
        self.data.qpos[:7] = q
        self.data.qvel[:] = 0.0
        self.data.xfrc_applied[:] = 0.0
        self.data.qfrc_applied[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        pos, quat = self.tool_pose()
        self.controller.desired_pos[:] = pos
        self.controller.desired_quat[:] = quat
        self.controller.null_target[:] = q
        self.set_freedrive(False)
        self.hand.clear()
        for k in self._max_closing:  # the last episode's slam must not show in this one
            self._max_closing[k] = 0.0
        self.step_count = 0
        self.sts_mode = "tactile"
        if self._sts is not None:
            self._sts.reset(seed)

    # ----------------------------------------------------------------- commands
    def set_freedrive(self, on: bool) -> None:
        """Freedrive: gravity-compensated and limp (a hand or the demonstrator moves it).
        Leaving freedrive holds the arm where it is."""
        self._stirred = True
        self.freedrive = bool(on)
        self.controller.set_gains(FREEDRIVE if on else STIFF)
        self.controller.null_target[:] = self.data.qpos[:7]
        if not on:
            pos, quat = self.tool_pose()
            self.controller.desired_pos[:] = pos
            self.controller.desired_quat[:] = quat
            self.controller.null_target[:] = self.data.qpos[:7]

    def set_gains(self, gains: ImpedanceGains) -> None:
        self._stirred = True
        self.controller.set_gains(gains)

    def set_hand_force(self, force: np.ndarray, torque: np.ndarray | None = None) -> None:
        """A constant push on the wrist (hand body): force (3,) N and torque (3,) Nm, world."""
        self._stirred = True
        self.hand.set_force(force, torque)

    def set_hand_target(self, pos: np.ndarray | None, quat: np.ndarray | None = None) -> None:
        """A hand holding the wrist and pulling the tool toward ``pos`` (m, world) and
        ``quat`` through a spring-damper (TwinConfig.hand_*); None lets go."""
        self._stirred = True
        self.hand.set_target(pos, quat)

    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Set the carrot (tool frame pose, world). Refuses non-finite input; the arm holds."""
        self._stirred = True
        p = np.asarray(pos, float)
        q = np.asarray(quat, float)
        if (
            p.shape != (3,)
            or q.shape != (4,)
            or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q)))
        ):
            raise ActionError(
                f"desired pose needs a finite position (3,) in m and quaternion (4,) wxyz, got {p!r}, {q!r}"
            )
        if abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise ActionError(
                f"desired quaternion must have unit norm, got norm {np.linalg.norm(q):.4f}"
            )
        self.controller.desired_pos[:] = p
        self.controller.desired_quat[:] = q / np.linalg.norm(q)

    def clip_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        """Validate and cap a tool-frame delta (6,): translation (m), rotation vector (rad).

        Over-cap deltas are scaled down to the caps (what a policy's output gets), or
        refused with ActionError when ``strict`` (what an operator's command gets)."""
        a = np.asarray(delta, float)
        if a.shape != (ACTION_DELTA_DIM,):
            raise ActionError(
                f"action must have 6 values (dx, dy, dz in m; rx, ry, rz in rad), got shape {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ActionError(f"action has non-finite values {a.tolist()}; the arm holds its pose")
        out, over = cap_tool_delta(a, self.config.max_step_trans, self.config.max_step_rot)
        if over is not None and strict:
            raise ActionError(
                f"action {over.part} of {over.norm:.4f} {over.unit} exceeds "
                f"the per-step cap of {over.cap} {over.unit}; the arm holds its pose"
            )
        return out

    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        """Compose a capped tool-frame delta onto the carrot; returns the delta applied
        (see :meth:`clip_action` for ``strict``)."""
        self._stirred = True
        applied = self.clip_action(delta, strict)
        pos, quat = compose_tool_delta(
            self.controller.desired_pos, self.controller.desired_quat, applied
        )
        self.controller.desired_pos[:] = pos
        self.controller.desired_quat[:] = quat
        return applied

    def set_sts_mode(self, mode: StsMode) -> None:
        if mode not in STS_MODES:
            raise ActionError(f"STS mode must be 'visual' or 'tactile', got {mode!r}")
        self.sts_mode = mode

    # ----------------------------------------------------------------- stepping
    @twin_call
    def step_control(self) -> None:
        """Advance one policy period (1 / control_hz s) of physics under the controller.

        Raises TwinFailure when MuJoCo found the physics diverged (it then resets the
        state itself, which must not pass for the episode going on)."""
        d = self.data
        for k in self._max_closing:
            self._max_closing[k] = 0.0
        if self.may_rest and not self._stirred and float(np.abs(d.qvel).max()) < REST_QVEL:
            # at rest and nothing commanded since: stepping would change nothing, so only
            # the clock moves (an idle studio's physics costs nothing)
            d.time += self.substeps * self.model.opt.timestep
            self._physics_count += self.substeps
            self.step_count += 1
            self.rested_periods += 1
            return
        self._stirred = False
        bad = _bad_physics_count(d)
        dof = self.doors.dof_adr
        for _ in range(self.substeps):
            self.physics_step()
            for k, adr in dof.items():
                closing = -d.qvel[adr]
                if closing > self._max_closing[k]:
                    self._max_closing[k] = closing
        self.step_count += 1
        if _bad_physics_count(d) != bad:
            raise TwinFailure(
                f"the physics diverged in step {self.step_count} (MuJoCo found a non-finite "
                "or huge position, velocity or acceleration and reset the state)"
            )

    def physics_step(self) -> None:
        """One physics step; the controller's torques are recomputed every
        ``control_every`` steps (500 Hz) and held in between, as on the real robot."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        self.doors.apply_springs()
        self.hand.apply(m)
        if self._physics_count % self.control_every == 0:
            np.copyto(self._ctrl, self.controller.compute())
        self._physics_count += 1
        mujoco.mj_step2(m, d)

    # ----------------------------------------------------------------- state
    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured tool pose: position (3,) m and quaternion (4,) wxyz, world frame."""
        return self.data.site_xpos[self.tool_site].copy(), mat_to_quat(
            self.data.site_xmat[self.tool_site]
        )

    def desired_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.controller.desired_pos.copy(), self.controller.desired_quat.copy()

    def q(self) -> np.ndarray:
        """Arm joint angles (7,) rad."""
        return self.data.qpos[:7].copy()

    def joint_torques(self) -> np.ndarray:
        """Applied arm joint torques (7,) Nm after clipping to the limits."""
        return self.data.actuator_force[:7].copy()

    def contact_wrench(self, geoms: set[int] | None = None) -> tuple[bool, np.ndarray]:
        """(in contact, (6,) wrench) exerted on the STS membrane by the environment
        (or by ``geoms`` only), in the tool frame: force N, torque Nm about the tool origin."""
        return membrane_wrench(
            self.model, self.data, self.tool_site, self.membrane, self._robot_geoms, geoms
        )

    @twin_call
    def ground_truth(self) -> dict:
        """Per-step truth for analysis (never a policy input): finger-handle contact, the
        true contact wrench (tool frame), the task door's angle (rad) and speed (rad/s),
        and the largest closing speed within the last step."""
        door = self.task.door if self.task is not None else "knob"
        contact, wrench = self.contact_wrench()
        handle_contact, _ = self.contact_wrench({self.handle_geoms[door]})
        return {
            "contact": bool(contact),
            "handle_contact": bool(handle_contact),
            "wrench": wrench,
            "door_angle": self.doors.angle(door),
            "door_speed": self.doors.speed(door),
            "max_closing_speed": float(self._max_closing[door]),
        }

    # ----------------------------------------------------------------- images
    @property
    def renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, IMAGE_HEIGHT, IMAGE_WIDTH)
            flags = self._renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        return self._renderer

    @twin_call
    def render_wrist(self) -> np.ndarray:
        """Wrist camera image (120, 212, 3) uint8 RGB."""
        r = self.renderer
        if self._wrist_view is None:
            camera = mujoco.MjvCamera()
            camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
            camera.fixedcamid = mujoco.mj_name2id(
                self.model, mujoco.mjtObj.mjOBJ_CAMERA, scene.WRIST_CAMERA
            )
            self._wrist_view = (camera, mujoco.MjvOption())
        camera, option = self._wrist_view
        # what Renderer.update_scene does, less the geoms the camera cannot see
        frustum.update_scene(self.model, self.data, option, camera, r.scene, r.width, r.height)
        return r.render().copy()

    @property
    def sts(self):
        """The STS simulator (sim.sts), created on first use."""
        if self._sts is None:
            from sim.sts import StsSimulator
            from sim.sts.config import sts_optics_config

            config = sts_optics_config(
                self.config.sts_optics_name(),
                mode_latency_frames=self.config.sts_latency_frames,
                seed=self.config.sts_noise_seed,
            )
            sts = StsSimulator(self.model, self.renderer, config)
            sts.reset(self._episode_seed)
            self._sts = sts
        return self._sts

    @twin_call
    def render_sts(self) -> np.ndarray:
        """STS camera image (120, 212, 3) uint8 RGB in the current mode."""
        return self.sts.render(self.data, self.sts_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
