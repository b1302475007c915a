"""Solo12Plant: the Solo-12 quadruped (ODRI) walking in 3D in DART on the uneven compliant ground.

The robot is the real description, solo12.urdf of example-robot-data (2.5 kg, floating
base, 12 actuated joints). Per physics step the compiled kernel (kernel.py) computes
each foot's ground reaction on the uneven compliant ground of the paper (Eq. 12 AR(1)
stiffness, damping and slope along the path; level across it) and the joint torques of
the PD controller, and DART integrates the multibody.

Control, as on the robot: a joint PD at the 1 kHz control period turns position and
velocity errors into a motor current command, clipped at the drivers' current limit;
the joint torque is R_G k_t I (description.ActuatorConstants, with sources). The
electrical CoT of Eqs. 4-5 is then the core's ``electrical-cot`` metric over the
twelve motors, exactly as for UPed.

Gait: any gait that gives four hip sweeps per sample in the leg order front_left,
front_right, hind_left, hind_right (the convention of plugins/gaits: 0 = foot below
the hip, positive = foot backward; a stance leg sweeps -r -> +r) and says which legs
swing (``swing_mask``; else a leg whose sweep decreases is swinging). The sweep drives
each leg's HFE joint about its stance pose; the plant adds what a point-foot 3D leg
needs:

* stance pose: knee flexion kappa (``knee_rest_angle``) with the hip at -kappa/2 of it,
  which puts the foot straight below the HFE axis (equal 0.16 m segments); the front
  knees point backward and the hind knees forward, as the robot stands;
* swing: the knee flexes by a further Delta * sin(pi s) over the swing (s from 0 to 1),
  the hip by Delta/2, so the foot rises straight up by ``step_height`` at mid-swing:
  Delta = 2 acos(cos(kappa/2) - h/(2 l)) - kappa for segment length l;
* the knee PD gain is the knee's virtual stiffness (``knee_stiffness``), split between
  the front and the hind knees by ``knee_stiffness_asymmetry``: k (1 - a) front,
  k (1 + a) hind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator

from adaptix.parameters import ParameterSpec
from adaptix.plant import Gait, LegLayout
from adaptix.records import MotorConstants
from adaptix.sim.dart_world import physics_substeps, skeleton_world
from adaptix.sim.gait_sampling import sample_gait, swing_intervals
from adaptix.sim.drive import DriveSettings, add_reflected_inertia
from adaptix.sim.ground import GroundSettings
from adaptix.sim.simulated import SimulatedPlant

from . import kernel
from .description import SOLO12_ACTUATOR, ActuatorConstants
from .model import JOINT_NAMES, LEG_PREFIXES, N_DOFS, SoloModel

FRONT = np.array([True, True, False, False])


class Solo12Settings(GroundSettings, DriveSettings):
    """Operating conditions, controller gains and numerics of the simulated Solo-12.

    The ground settings are the core's, the same as UPed's (adaptix.sim.ground.GroundSettings:
    the paper's Sec. 4.1.1 uneven ground, 100 kN/m), and so are the drive's of every joint
    (adaptix.sim.drive.DriveSettings; default the ideal torque source R_G k_t I).
    """

    dt_s: float = Field(default=1.0 / 3000.0, gt=0,
                        description="physics time step (s), must divide the 1 ms control period; the default, three "
                        "steps per period, passes the dt check of docs/solo12.md (0.5 ms does not)")
    friction_coefficient: float = Field(default=0.8, gt=0, description="Coulomb mu between foot and ground")
    cost_noise_std: float = Field(default=0.005, ge=0, description="std of the CoT measurement noise (Sec. 4.1.1)")
    hip_kp_nm_per_rad: float = Field(default=8.0, gt=0, description="HFE PD stiffness (N m/rad)")
    hip_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="HFE PD damping (N m s/rad)")
    abduction_kp_nm_per_rad: float = Field(default=8.0, gt=0, description="HAA PD stiffness (N m/rad)")
    abduction_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="HAA PD damping (N m s/rad)")
    knee_kd_nms_per_rad: float = Field(default=0.15, ge=0, description="KFE PD damping (N m s/rad)")
    current_limit_a: float = Field(default=SOLO12_ACTUATOR.current_limit_a, gt=0,
                                   description="motor current limit (A); 12 A gives 2.7 N m at the joint")
    heading_gain_per_rad: float = Field(default=4.0, ge=0,
                                        description="heading loop: sweep change per rad of yaw (left/right)")
    heading_max_fraction: float = Field(default=0.3, ge=0, lt=1,
                                        description="heading loop: largest sweep change (fraction of the sweep)")
    tilt_limit_deg: float = Field(default=40.0, gt=0, le=90, description="trunk tilt (roll/pitch) beyond this is a fall")
    min_trunk_clearance_m: float = Field(default=0.06, description="base origin closer than this to the ground is a fall")
    min_forward_velocity_m_s: float | None = Field(
        default=0.05,
        description="a block slower than this did not walk (a trot in place): invalid, like a fall, since Eq. 4's "
        "CoT divides by V and would be tens of times the walking one; None: no check")
    warmup_strides: int = Field(default=3, ge=0, description="strides walked (not recorded) after a reset")
    settle_time_s: float = Field(default=0.5, ge=0, description="standing time after a reset before walking")
    urdf_path: str | None = Field(default=None, description="alternative solo12.urdf")

    @field_validator("urdf_path")
    @classmethod
    def _file_exists(cls, path: str | None) -> str | None:
        if path is not None and not Path(path).is_file():
            raise ValueError(f"no such file: {path}")
        return path


def swing_progress(swing: np.ndarray, period_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Progress s in [0, 1) through each swing and the swing's length (samples).

    ``swing`` is the (m, legs) mask of a window that starts and ends ``period_samples``
    beyond the block, so every swing inside the block is seen whole.
    """
    progress = np.zeros(swing.shape)
    length = np.ones(swing.shape)
    for leg in range(swing.shape[1]):
        for start, stop in swing_intervals(swing, leg):
            progress[start:stop, leg] = (np.arange(stop - start) + 0.5) / (stop - start)
            length[start:stop, leg] = stop - start
    return progress[period_samples:-period_samples], length[period_samples:-period_samples]


class Solo12Plant(SimulatedPlant):
    """The simulated Solo-12: walks blocks of strides continuously and records Eq. 5's signals."""

    Settings = Solo12Settings
    default_metric = "electrical-cot"
    requires_gait = True
    default_adapted = ("knee_stiffness", "knee_rest_angle", "step_height")
    #: The gait sweeps one hip angle per leg (the plant places the feet in 3D from it), in this order.
    legs = LegLayout(("front_left", "front_right", "hind_left", "hind_right"), ("hip",), planar=False)

    def __init__(self, settings: Solo12Settings | Mapping | None = None):
        super().__init__(settings)
        self.actuator: ActuatorConstants = SOLO12_ACTUATOR
        self.model = SoloModel(self.settings.urdf_path)
        reflected = self.settings.reflected_inertia_kg_m2(self.actuator.gear_ratio)
        if reflected:  # the rotors' inertia on the bodies their joints drive (DART only: dartpy binds no armature)
            for name in JOINT_NAMES:
                add_reflected_inertia(self.model.skeleton.getJoint(name), reflected)
        g = self.model.geometry
        self.upper_leg_m = float(np.linalg.norm(g[0, 6:9:2]))  # KFE origin below HFE (x-z)
        self.lower_leg_m = float(np.linalg.norm(g[0, 9:12:2]))  # foot below KFE (x-z)
        self._build_world()
        self._animation: dict | None = None
        self.reset(0)

    # -- interface -----------------------------------------------------------------
    def parameters(self) -> list[ParameterSpec]:
        return [
            ParameterSpec(
                name="knee_stiffness", initial=8.0, lower=3.0, upper=20.0, unit="N m/rad", si_per_unit=1.0,
                step=0.4, saturation=25.0,
                description="knee (KFE) PD stiffness: the knee's virtual stiffness at touchdown and in stance "
                "(the paper's leg stiffness, Sec. 3.1, as a joint gain); 12 A limits the torque to 2.7 N m",
            ),
            # lower bound 5 deg: the knee must stay flexed the way it stands (0 deg, the straight leg, is the
            # singular pose through which it would fold the other way; the URDF's +-10 rad is no limit). It was
            # 50 deg, not a limit of the robot, and the knee sweep's minimum sat on it; with 5 the minimum,
            # near 20 deg, is interior and the sweep's 5 deg column has a fall and a higher CoT (docs/knee.md).
            ParameterSpec(
                name="knee_rest_angle", initial=90.0, lower=5.0, upper=120.0, unit="deg",
                # c = 4 deg (was 1.5): from the 90 deg start to the optimum near 20 deg is 70 deg, and with
                # d = 2 the step shrinks with the CoT; at 1.5 the rest angle covered 20-30 deg in 300 blocks
                # (4 parameters: 75 updates) and was still falling (docs/knee.md section 6)
                si_per_unit=math.pi / 180.0, step=4.0, saturation=25.0,
                description="nominal knee flexion in stance (0 = straight leg; the robot stands at ~92 deg)",
            ),
            ParameterSpec(
                name="step_height", initial=4.0, lower=2.0, upper=8.0, unit="cm", si_per_unit=0.01,
                step=0.2, saturation=25.0,
                description="foot lift at mid-swing above its stance height: the knee flexes by a further Delta, the hip "
                "by Delta/2 (docs/solo12.md)",
            ),
            ParameterSpec(
                name="knee_stiffness_asymmetry", initial=0.0, lower=-0.5, upper=0.5, unit="1",
                si_per_unit=1.0, step=0.03, saturation=25.0,
                description="fore/hind split a of the knee stiffness: k (1 - a) on the front knees, k (1 + a) on "
                "the hind knees",
            ),
        ]

    def update_settings(self, **changes: object) -> None:
        """Change operating conditions between blocks, effective at once (dt, gains, the
        ground from 0.5 m ahead of the trunk on); ``uneven``, ``ar_alpha`` and the cell
        length take effect at the next reset."""
        super().update_settings(**changes)
        self.world.setTimeStep(self.settings.dt_s)
        self._check_dt()
        if self.settings.AHEAD_KEYS & set(changes):
            self.ground.change_ahead(float(self.skeleton.getPositions()[3]) + 0.5, **self.settings.ground_figures())

    def reset(self, seed: int) -> None:
        """Standing pose a little above the ground, a new ground and noise stream, all from ``seed``."""
        s = self.settings
        self._check_dt()
        ground_rng, self._noise_rng = np.random.default_rng(seed).spawn(2)
        self.ground = s.ground_profile(ground_rng)
        values = {p.name: p.initial * p.si_per_unit for p in self.parameters()}
        pose = self._stance_pose(values["knee_rest_angle"])
        q = np.zeros(N_DOFS)
        q[6:] = pose
        q[5] = float(self.ground.height_m(0.0)) - float(self.model.foot_positions(q)[:, 2].min()) + 0.003
        self.skeleton.setPositions(q)
        self.skeleton.setVelocities(np.zeros(N_DOFS))
        self.world.reset()
        self.time_s = 0.0
        self._state = np.zeros(kernel.N_STATE)  # contact anchors and forces, currents, torques (kernel.S_*)
        self._needs_warmup = True
        self._fallen = ""
        n = int(round(s.settle_time_s / self.controller_period_s))
        kp, kd = self._gains(values)
        self._walk(np.tile(pose, (n, 1)), np.zeros((n, 12)), kp, kd, record=False)
        if self._fallen:
            self._fallen = f"fell while standing after reset: {self._fallen}"

    # -- a block (adaptix.sim.simulated.SimulatedPlant.run_block walks it) ---------------------
    def motor_constants(self) -> MotorConstants:
        return MotorConstants.of(self.actuator)

    def forward_position_m(self) -> float:
        return float(self.skeleton.getPositions()[3])

    def _start_block(self, gait: Gait, values_si: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        return self._gains(values_si)

    def _walk_warmup(self, gait: Gait, values_si: Mapping[str, float], n_samples: int, ramp: np.ndarray,
                     block: tuple[np.ndarray, np.ndarray]) -> None:
        targets, velocities, _, sweep, sweep_velocity = self.joint_targets(gait, values_si, n_samples)
        pose = self._stance_pose(values_si["knee_rest_angle"])
        self._walk(pose + (targets - pose) * ramp, velocities * ramp, *block, False, sweep * ramp,
                   sweep_velocity * ramp, _attitude_feedback(gait, values_si))

    def _walk_counted(self, gait: Gait, values_si: Mapping[str, float], n_samples: int,
                      block: tuple[np.ndarray, np.ndarray]):
        targets, velocities, swing, sweep, sweep_velocity = self.joint_targets(gait, values_si, n_samples)
        return swing, self._walk(targets, velocities, *block, True, sweep, sweep_velocity,
                                 _attitude_feedback(gait, values_si))

    def _not_walking(self, distance_m: float, duration_s: float) -> str:
        slowest = self.settings.min_forward_velocity_m_s
        if slowest is not None and distance_m / duration_s < slowest:
            return (f"did not walk: {distance_m / duration_s:.3f} m/s, below min_forward_velocity_m_s = "
                    f"{slowest} m/s")
        return ""

    def _block_signals(self, walked, stride_period_s: float):
        swing, rec = walked
        normal = rec[:, kernel.R_NORMAL:kernel.R_NORMAL + 4]
        contact = normal > 0.0
        q = rec[:, kernel.R_Q:kernel.R_Q + N_DOFS]
        tilt = np.degrees(np.arccos(np.clip(_base_z_axis(q)[:, 2], -1.0, 1.0)))
        swing_samples = int(swing.sum())
        current = rec[:, kernel.R_AMPS:kernel.R_AMPS + 12]
        extras = {
            "stride_period_s": stride_period_s,
            "tilt_max_deg": float(tilt.max()),
            "lateral_drift_m": float(q[-1, 4] - q[0, 4]),
            "heading_change_deg": float(np.degrees(_heading(q[-1]) - _heading(q[0]))),
            "trunk_height_mean_m": float(np.mean(q[:, 5] - self.ground.height_m(q[:, 3]))),  # above the ground
            "swing_contact_share": float((swing & contact).sum()) / swing_samples if swing_samples else float("nan"),
            "stance_contact_share": float((~swing & contact).sum()) / max(int((~swing).sum()), 1),
            "current_limited_share": float(np.mean(np.abs(current) >= self._current_limit_a - 1e-9)),
        }
        return current, rec[:, kernel.R_JOINTV:kernel.R_JOINTV + 12], extras

    # -- recording for animation -----------------------------------------------------------
    def start_recording(self, fps: float) -> None:
        """Record frames at ``fps`` of everything walked from now on (warm-up included)."""
        if not fps > 0:
            raise ValueError("fps must be positive")
        self._animation = {"every": max(1, int(round(1.0 / (fps * self.controller_period_s)))), "t": [], "q": [],
                           "contacts": [], "phase": 0}

    def stop_recording(self) -> dict[str, np.ndarray]:
        """The frames since ``start_recording``: t_s (n,), segments (n, 16, 2, 3) in world
        coordinates, segment_kinds (16,), ground_x / ground_z (m,) under the path walked,
        contacts (n, 4) (foot pressing on the ground)."""
        if self._animation is None:
            raise RuntimeError("start_recording was not called")
        anim, self._animation = self._animation, None
        q = np.array(anim["q"]).reshape(-1, N_DOFS)
        kinds = ["trunk"] * 4 + ["hip", "thigh", "shank"] * 4
        segments = np.zeros((len(q), len(kinds), 2, 3))
        for n, qn in enumerate(q):
            points = self.model.leg_points(qn)  # (leg, HAA/HFE/KFE/foot, xyz)
            hips = points[:, 0]
            for k, (a, b) in enumerate(((0, 1), (1, 3), (3, 2), (2, 0))):  # FL-FR-HR-HL around the trunk
                segments[n, k] = hips[a], hips[b]
            for leg in range(4):
                for part in range(3):
                    segments[n, 4 + 3 * leg + part] = points[leg, part], points[leg, part + 1]
        out = {"t_s": np.array(anim["t"], dtype=float), "segments": segments, "segment_kinds": np.array(kinds),
               "contacts": np.array(anim["contacts"], dtype=bool).reshape(-1, 4)}
        if len(q):
            x_lo, x_hi = segments[..., 0].min() - 0.3, segments[..., 0].max() + 0.3
            ground_x = np.arange(x_lo, x_hi, self.ground.cell_length_m / 4)
            out["ground_x"] = ground_x
            out["ground_z"] = np.asarray(self.ground.height_m(ground_x), dtype=float)
        return out

    # -- construction ------------------------------------------------------------------
    @property
    def controller_period_s(self) -> float:
        return self.actuator.control_period_s

    @property
    def skeleton(self):
        return self.model.skeleton

    @property
    def _current_limit_a(self) -> float:
        return min(self.settings.current_limit_a, self.actuator.current_limit_a)

    def _check_dt(self) -> None:
        self._substeps = physics_substeps(self.controller_period_s, self.settings.dt_s)

    def _build_world(self) -> None:
        self.world = skeleton_world(self.skeleton, self.settings.dt_s)
        self._forces = np.zeros(N_DOFS)

    def _gains(self, values_si: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """PD gains per joint (leg order, HAA/HFE/KFE): the knee's from the parameters."""
        s = self.settings
        k = float(values_si.get("knee_stiffness", 8.0))
        a = float(values_si.get("knee_stiffness_asymmetry", 0.0))
        kp = np.empty(12)
        kd = np.empty(12)
        for leg in range(4):
            kp[3 * leg:3 * leg + 3] = (s.abduction_kp_nm_per_rad, s.hip_kp_nm_per_rad, k * (1.0 - a if FRONT[leg] else 1.0 + a))
            kd[3 * leg:3 * leg + 3] = (s.abduction_kd_nms_per_rad, s.hip_kd_nms_per_rad, s.knee_kd_nms_per_rad)
        return kp, kd

    def _stance_pose(self, knee_flexion_rad: float) -> np.ndarray:
        """Joint angles (12) with the feet straight below the HFE axes at knee flexion kappa."""
        pose = np.zeros(12)
        for leg in range(4):
            sign = 1.0 if FRONT[leg] else -1.0  # front knees point backward, hind knees forward
            pose[3 * leg + 1] = sign * knee_flexion_rad / 2.0
            pose[3 * leg + 2] = -sign * knee_flexion_rad
        return pose

    def swing_knee_flexion_rad(self, knee_flexion_rad: float, step_height_m: float) -> float:
        """Delta: the extra knee flexion that lifts the foot by ``step_height_m`` (hip following by Delta/2)."""
        l = 0.5 * (self.upper_leg_m + self.lower_leg_m)
        c = math.cos(knee_flexion_rad / 2.0) - step_height_m / (2.0 * l)
        c = min(max(c, math.cos(math.radians(160.0) / 2.0)), 1.0)  # at most 160 deg of flexion
        return max(2.0 * math.acos(c) - knee_flexion_rad, 0.0)

    def joint_targets(self, gait: Gait, values_si: Mapping[str, float], n: int):
        """Joint position and velocity targets (n x 12), the swing flags (n x 4) and the gait's
        hip sweeps and their rates (n x 4, for the heading loop) of a block."""
        gait.fit(self.legs)
        ts = self.controller_period_s
        period = gait.stride_period_s(values_si)
        margin = int(math.ceil(period / ts)) + 1
        t = ts * np.arange(-margin, n + margin)
        gait_samples = sample_gait(gait, values_si, t)  # without a swing mask: a leg whose sweep decreases swings
        sweep, sweep_velocity, swing = gait_samples.targets, gait_samples.velocities, gait_samples.swing
        if sweep.shape != (t.size, 4):
            raise ValueError(
                f"gait {type(gait).__name__} gives {sweep.shape[1:]} targets per sample; solo12 needs the 4 hip "
                f"sweeps of a quadruped gait, leg order front_left, front_right, hind_left, hind_right")
        progress, length = swing_progress(swing, margin)
        inner = slice(margin, margin + n)
        sweep, sweep_velocity, swing = sweep[inner], sweep_velocity[inner], swing[inner]
        kappa = float(values_si["knee_rest_angle"])
        delta = self.swing_knee_flexion_rad(kappa, float(values_si["step_height"]))
        bump = np.where(swing, np.sin(np.pi * progress), 0.0)
        bump_rate = np.where(swing, np.pi * np.cos(np.pi * progress) / (length * ts), 0.0)
        flexion = kappa + delta * bump
        flexion_rate = delta * bump_rate
        sign = np.where(FRONT, 1.0, -1.0)
        targets = np.zeros((n, 12))
        velocities = np.zeros((n, 12))
        targets[:, 1::3] = sign * flexion / 2.0 + sweep
        targets[:, 2::3] = -sign * flexion
        velocities[:, 1::3] = sign * flexion_rate / 2.0 + sweep_velocity
        velocities[:, 2::3] = -sign * flexion_rate
        return targets, velocities, swing, sweep, sweep_velocity

    # -- the loop ----------------------------------------------------------------------
    def _walk(self, targets: np.ndarray, target_velocities: np.ndarray, kp: np.ndarray, kd: np.ndarray,
              record: bool, sweep: np.ndarray | None = None, sweep_velocity: np.ndarray | None = None,
              attitude=None) -> np.ndarray:
        """Walk len(targets) control periods; return the recorded rows (kernel.R_* columns).

        ``attitude`` (the gait's trunk-attitude PD, plugins/gaits/attitude.py; None: open loop) adds its
        offsets to every leg's abduction and hip targets at each control sample, from the trunk's roll,
        pitch and rates at the sample's start (``trunk_attitude``): a stance leg's torques the trunk, a
        swing leg's places its foot (applied to the scheduled stance legs only, the pace at 105 deg/s
        rolled +-14 deg and kept 35% of its stance contact; on all four, +-4 deg and 85%)."""
        sk = self.skeleton
        animation = self._animation
        record = record or animation is not None
        ground = self.ground
        par = np.zeros(kernel.N_PARAMS)
        par[kernel.P_TPA] = self.actuator.torque_per_amp_nm
        par[kernel.P_ILIMIT] = self._current_limit_a
        par[kernel.P_MU] = self.settings.friction_coefficient
        par[kernel.P_GX0] = ground.start_x_m
        par[kernel.P_INVCELL] = 1.0 / ground.cell_length_m
        par[kernel.P_TILT_COS] = math.cos(math.radians(self.settings.tilt_limit_deg))
        par[kernel.P_CLEAR] = self.settings.min_trunk_clearance_m
        par[kernel.P_STEER] = self.settings.heading_gain_per_rad
        par[kernel.P_STEER_MAX] = self.settings.heading_max_fraction
        par[kernel.P_KP:kernel.P_KP + 12] = kp
        par[kernel.P_KD:kernel.P_KD + 12] = kd
        par[kernel.P_RES] = self.actuator.resistance_ohm
        par[[kernel.P_ETA_DRIVE, kernel.P_ETA_BACK, kernel.P_COULOMB, kernel.P_VISCOUS, kernel.P_VBUS]] = (
            self.settings.kernel_figures())
        n = len(targets)
        ctl = np.zeros((n, kernel.N_CTL))
        ctl[:, kernel.C_TARGET:kernel.C_TARGET + 12] = targets
        ctl[:, kernel.C_RATE:kernel.C_RATE + 12] = target_velocities
        if sweep is not None:  # standing has nothing to steer
            ctl[:, kernel.C_SWEEP:kernel.C_SWEEP + 4] = sweep
            ctl[:, kernel.C_SWEEP_RATE:kernel.C_SWEEP_RATE + 4] = sweep_velocity
        gnd = np.array(ground.as_lists())
        geo = self.model.geometry
        rec = np.zeros((n if record else 0, kernel.N_REC))
        st = self._state
        scratch = np.zeros((10, 3))
        forces = self._forces
        substeps = self._substeps
        step, need_ground, shift = kernel.step, kernel.NEED_GROUND, kernel.FALL_SHIFT
        set_forces, get_q, get_v = sk.setForces, sk.getPositions, sk.getVelocities
        # World.step() without its collision and constraint passes (no DART contacts, no enforced limits:
        # the same semi-implicit Euler step, bit for bit, ~6 us cheaper)
        dynamics, integrate_v, integrate_q = sk.computeForwardDynamics, sk.integrateVelocities, sk.integratePositions
        dt = self.settings.dt_s
        q = get_q()
        v = get_v()
        done = n
        fall = 0
        rot = np.empty((3, 3))
        for j in range(n):
            if attitude is not None:  # the IMU's attitude at the sample, into every leg's targets
                kernel.rotation_matrix(q, rot)
                abduction, hip = attitude.stance_offsets(*trunk_attitude(rot, v))
                ctl[j, kernel.C_TARGET:kernel.C_TARGET + 12:3] += abduction
                ctl[j, kernel.C_TARGET + 1:kernel.C_TARGET + 12:3] += hip
            for sub in range(substeps):
                code = step(j, sub, q, v, forces, st, geo, gnd, par, ctl, scratch, rec, record)
                if code:
                    while code == need_ground:
                        ground.extend()
                        gnd = np.array(ground.as_lists())
                        code = step(j, sub, q, v, forces, st, geo, gnd, par, ctl, scratch, rec, record)
                    if code >> shift:  # sample j - 1 ended in a fall
                        fall = code >> shift
                        done = j
                        break
                set_forces(forces)
                dynamics()
                integrate_v(dt)
                integrate_q(dt)
                q = get_q()
                v = get_v()
            if fall:
                break
        if not fall and n:
            fall = kernel.end_of_sample(n - 1, q, v, st, gnd, par, rec, record) >> shift
            if fall:
                done = n - 1
        self.time_s += done * self.controller_period_s
        if fall:
            self._fallen = {kernel.FALL_DIVERGED: "simulation diverged (non-finite or runaway state)",
                            kernel.FALL_TILT: f"trunk tilted beyond {self.settings.tilt_limit_deg} deg",
                            kernel.FALL_TRUNK: "trunk on the ground"}[fall]
        rec = rec[:done]
        if animation is not None:
            every = animation["every"]
            rows = np.arange((-animation["phase"]) % every, len(rec), every)
            t_end = self.time_s
            t_first = t_end - len(rec) * self.controller_period_s
            animation["t"].extend((t_first + (rows + 1) * self.controller_period_s).tolist())
            animation["q"].extend(rec[rows, kernel.R_Q:kernel.R_Q + N_DOFS].tolist())
            animation["contacts"].extend((rec[rows, kernel.R_NORMAL:kernel.R_NORMAL + 4] > 0).tolist())
            animation["phase"] = (animation["phase"] + len(rec)) % every
        return rec


def _attitude_feedback(gait: Gait, values_si: Mapping[str, float]):
    """The gait's trunk-attitude PD for these parameter values (plugins/gaits/attitude.py), None without one."""
    feedback = getattr(gait, "attitude_feedback", None)
    return feedback(values_si) if feedback is not None else None


def trunk_attitude(rotation: np.ndarray, angular_velocity: np.ndarray) -> tuple[float, float, float, float]:
    """Roll phi, pitch theta (rad) and their rates (rad/s) of the trunk, as its IMU gives them.

    ``rotation`` is the trunk's rotation matrix (trunk to world), ``angular_velocity`` DART's
    base velocity (its first three entries: the angular velocity, world frame). Z-Y-X Euler
    angles, R = Rz(psi) Ry(theta) Rx(phi): theta = asin(-R20) (nose down positive),
    phi = atan2(R21, R22) (left side up positive); the rates are the angular velocity's x and
    y components in the heading frame (yaw psi removed), exact at a level trunk.
    """
    pitch = math.asin(max(-1.0, min(1.0, -rotation[2, 0])))
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    wx, wy = float(angular_velocity[0]), float(angular_velocity[1])
    return roll, pitch, c * wx + s * wy, -s * wx + c * wy


def _base_z_axis(q: np.ndarray) -> np.ndarray:
    """The base's z axis in the world (rows of q)."""
    out = np.empty((len(q), 3))
    rot = np.empty((3, 3))
    for n, row in enumerate(q):
        kernel.rotation_matrix(np.ascontiguousarray(row), rot)
        out[n] = rot[:, 2]
    return out


def _heading(q: np.ndarray) -> float:
    """Yaw of the base's x axis (rad)."""
    rot = np.empty((3, 3))
    kernel.rotation_matrix(np.ascontiguousarray(q), rot)
    return math.atan2(rot[1, 0], rot[0, 0])


__all__ = ["LEG_PREFIXES", "Solo12Plant", "Solo12Settings", "swing_progress", "trunk_attitude"]
