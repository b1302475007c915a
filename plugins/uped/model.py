"""The UPed multibody model: one URDF read by DART (simulation) and pinocchio (model quantities).

Also the foot positions from the closed-form planar kinematics that the step kernel uses
instead of asking DART for body poses (physics.leg_points: much cheaper, see docs/uped.md),
checked against DART and pinocchio in the tests.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import dartpy as dart
import numpy as np
import pinocchio as pin

from adaptix.sim.drive import add_reflected_inertia

from .description import UPedDescription
from .physics import leg_points
from .settings import LEGS

LEG_NAMES = LEGS.legs


@contextlib.contextmanager
def silenced_native_output():
    """Send the C++ libraries' stdout/stderr to /dev/null (DART's URDF loader warns about
    the planar root joint's limits; nothing there is actionable)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    saved = os.dup(1), os.dup(2)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        os.close(devnull)


@dataclass(frozen=True)
class LegGeometry:
    """Per-leg constants (arrays in leg order) of the planar chain, read from the URDF.

    Angles are rotations about the world +y axis; a body pointing straight down
    rotated by beta points along (-sin beta, -cos beta) in (x, z).

    Attributes:
        hip_offset_x_m, hip_offset_z_m: hip position in the trunk frame (x forward, z up).
        proximal_offset_rad: proximal segment angle at zero hip angle (front +30 deg: elbow back).
        knee_offset_rad: knee angle of the static stance pose (distal relative to proximal).
        proximal_length_m: hip to knee.
        distal_length_m: knee to foot at full piston extension.
        flexion_sign: +1 where a positive knee angle flexes the leg (hind), -1 where it extends it (front).
    """

    hip_offset_x_m: np.ndarray
    hip_offset_z_m: np.ndarray
    proximal_offset_rad: np.ndarray
    knee_offset_rad: np.ndarray
    proximal_length_m: np.ndarray
    distal_length_m: np.ndarray
    flexion_sign: np.ndarray


def _pitch_of(rotation: np.ndarray) -> float:
    """Rotation angle about +y of a rotation that is a pure y-rotation."""
    return math.atan2(rotation[0, 2], rotation[0, 0])


class UPedModel:
    """DART skeleton and pinocchio model of the same URDF, with their index maps."""

    def __init__(self, urdf: Path, description: UPedDescription, mass_scale: Mapping[str, float] | None = None):
        """``mass_scale``: {link name: factor} scaling a link's mass and rotational inertia (about its
        centre of mass, which stays) in DART and pinocchio alike, for trying mass distributions."""
        self.urdf = Path(urdf)
        self.description = description
        with silenced_native_output():
            self.skeleton = dart.utils.DartLoader().parseSkeleton(str(self.urdf))
        if self.skeleton is None:
            raise RuntimeError(f"DART could not load {self.urdf}")
        self.pin_model = pin.buildModelFromUrdf(str(self.urdf))
        self._scale_masses(mass_scale or {})
        self.pin_data = self.pin_model.createData()
        sk = self.skeleton
        self.n_dofs = sk.getNumDofs()
        self.hip_dofs = np.array([sk.getJoint(f"{leg}_hip").getIndexInSkeleton(0) for leg in LEG_NAMES])
        self.knee_dofs = np.array([sk.getJoint(f"{leg}_knee").getIndexInSkeleton(0) for leg in LEG_NAMES])
        self.piston_dofs = np.array([sk.getJoint(f"{leg}_piston").getIndexInSkeleton(0) for leg in LEG_NAMES])
        if sk.getJoint("root").getIndexInSkeleton(0) != 0 or sk.getRootJoint().getNumDofs() != 3:
            raise RuntimeError("the root joint must be the planar joint with DOFs 0-2")
        self.geometry = self._read_geometry()
        piston = description.piston
        for leg, dof in zip(LEG_NAMES, self.piston_dofs):
            joint = sk.getJoint(f"{leg}_piston")
            upper = joint.getPositionUpperLimit(0)
            if abs(upper - piston.stroke_m) > 1e-9 or abs(joint.getPositionLowerLimit(0)) > 1e-12:
                raise ValueError(f"{leg}_piston limits [0, {upper}] disagree with the TOML stroke {piston.stroke_m} m")
            # the hard stops at full extension and at the end of the stroke: DART joint limits
            joint.setLimitEnforcement(True)
            sk.getDof(int(dof)).setDampingCoefficient(piston.damping_ns_per_m)
        for dof in self.knee_dofs:
            sk.getDof(int(dof)).setDampingCoefficient(description.knee.damping_nms_per_rad)
        self.set_knee_spring(description.knee.stiffness_nm_per_rad, description.knee.rest_flexion_rad)

    def _scale_masses(self, mass_scale: Mapping[str, float]) -> None:
        for link, factor in mass_scale.items():
            if not factor > 0:
                raise ValueError(f"mass scale of {link!r} must be positive, got {factor}")
            body = self.skeleton.getBodyNode(link)
            if body is None or not self.pin_model.existFrame(link):
                raise ValueError(f"no link {link!r} in {self.urdf}")
            inertia = body.getInertia()
            mass = inertia.getMass() * factor
            inertia.setMass(mass)
            inertia.setMoment(inertia.getMoment() * factor)
            body.setInertia(inertia)
            joint = self.pin_model.frames[self.pin_model.getFrameId(link)].parentJoint
            old = self.pin_model.inertias[joint]
            self.pin_model.inertias[joint] = pin.Inertia(old.mass * factor, old.lever, old.inertia * factor)

    def add_hip_inertia(self, inertia_kg_m2: float) -> None:
        """Add ``inertia_kg_m2`` about each hip's axis to the leg it drives (its proximal link), in DART and
        pinocchio alike (adaptix.sim.drive.add_reflected_inertia): how the hip rotors' reflected inertia
        J_rotor R_G^2 enters the dynamics, as dartpy binds no joint armature. Zero changes nothing."""
        if inertia_kg_m2 == 0.0:
            return
        for leg in LEG_NAMES:
            added = add_reflected_inertia(self.skeleton.getJoint(f"{leg}_hip"), inertia_kg_m2)
            pin_joint = self.pin_model.getJointId(f"{leg}_hip")
            old = self.pin_model.inertias[pin_joint]
            self.pin_model.inertias[pin_joint] = pin.Inertia(old.mass, old.lever, old.inertia + added)
        self.pin_data = self.pin_model.createData()

    # -- model quantities -------------------------------------------------------
    @property
    def total_mass_kg(self) -> float:
        """M of Eq. 4, from pinocchio."""
        return float(pin.computeTotalMass(self.pin_model))

    def set_knee_spring(self, stiffness_nm_per_rad: float, rest_flexion_rad: float) -> None:
        """Knee/elbow torsional spring (DART native joint spring)."""
        for dof, sign in zip(self.knee_dofs, self.geometry.flexion_sign):
            d = self.skeleton.getDof(int(dof))
            d.setSpringStiffness(float(stiffness_nm_per_rad))
            d.setRestPosition(float(sign * rest_flexion_rad))

    def _read_geometry(self) -> LegGeometry:
        """Read the chain constants from DART's bodies at the zero configuration."""
        sk = self.skeleton
        saved = sk.getPositions()
        sk.setPositions(np.zeros(self.n_dofs))
        cols = {k: [] for k in ("hx", "hz", "p0", "k0", "l1", "l2", "sign")}
        for leg in LEG_NAMES:
            hip = sk.getJoint(f"{leg}_hip")
            t_hip = sk.getBodyNode(f"{leg}_proximal").getWorldTransform().matrix()
            t_knee = sk.getBodyNode(f"{leg}_cylinder").getWorldTransform().matrix()
            t_foot = sk.getBodyNode(f"{leg}_rod").getWorldTransform().matrix()
            del hip
            cols["hx"].append(t_hip[0, 3])
            cols["hz"].append(t_hip[2, 3])
            b1 = _pitch_of(t_hip[:3, :3])
            b2 = _pitch_of(t_knee[:3, :3])
            cols["p0"].append(b1)
            cols["k0"].append(b2 - b1)
            cols["l1"].append(np.linalg.norm(t_knee[[0, 2], 3] - t_hip[[0, 2], 3]))
            cols["l2"].append(np.linalg.norm(t_foot[[0, 2], 3] - t_knee[[0, 2], 3]))
            cols["sign"].append(1.0 if b2 - b1 > 0 else -1.0)
        sk.setPositions(saved)
        return LegGeometry(
            hip_offset_x_m=np.array(cols["hx"]),
            hip_offset_z_m=np.array(cols["hz"]),
            proximal_offset_rad=np.array(cols["p0"]),
            knee_offset_rad=np.array(cols["k0"]),
            proximal_length_m=np.array(cols["l1"]),
            distal_length_m=np.array(cols["l2"]),
            flexion_sign=np.array(cols["sign"]),
        )

    # -- closed-form kinematics ------------------------------------------------
    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """World (x, z) of the four feet (m), shape (4, 2), from DART generalized positions.

        DART's planar root: q0 = x, q1 = z, q2 = pitch (nose up, a rotation about -y).
        """
        g = self.geometry
        b = -float(q[2])
        cb, sb = math.cos(b), math.sin(b)
        out = np.empty((len(LEG_NAMES), 2))
        for i, (h, k, p) in enumerate(zip(self.hip_dofs, self.knee_dofs, self.piston_dofs)):
            out[i] = leg_points(float(q[0]), float(q[1]), cb, sb, b, g.hip_offset_x_m[i], g.hip_offset_z_m[i],
                                g.proximal_offset_rad[i], g.knee_offset_rad[i], g.proximal_length_m[i],
                                g.distal_length_m[i], float(q[h]), float(q[k]), float(q[p]))[4:6]
        return out

    def dart_foot_positions(self, q: np.ndarray) -> np.ndarray:
        """The same from DART's body poses (for tests)."""
        self.skeleton.setPositions(q)
        return np.array(
            [self.skeleton.getBodyNode(f"{leg}_rod").getWorldTransform().translation()[[0, 2]] for leg in LEG_NAMES]
        )

    # -- DART <-> pinocchio ------------------------------------------------------
    def pinocchio_configuration(self, q_dart: np.ndarray) -> np.ndarray:
        """pinocchio q (planar root as x, y, cos, sin in its rotated frame) for a DART q."""
        q = np.zeros(self.pin_model.nq)
        # the planar joint frame is rotated +90 deg about x: its x = world x, its y = world z,
        # its rotation about its z (= world -y) is DART's pitch
        q[0], q[1] = q_dart[0], q_dart[1]
        q[2], q[3] = math.cos(q_dart[2]), math.sin(q_dart[2])
        for leg in LEG_NAMES:
            for part in ("hip", "knee", "piston"):
                jid = self.pin_model.getJointId(f"{leg}_{part}")
                q[self.pin_model.joints[jid].idx_q] = q_dart[self.skeleton.getJoint(f"{leg}_{part}").getIndexInSkeleton(0)]
        return q

    def pinocchio_velocity_map(self, q_dart: np.ndarray) -> np.ndarray:
        """S with v_pin = S v_dart: pinocchio's planar velocity is in the body frame,
        DART's in the parent frame (their joint-space quantities compare as S^T M_pin S)."""
        s = np.zeros((self.pin_model.nv, self.n_dofs))
        c, si = math.cos(q_dart[2]), math.sin(q_dart[2])
        s[0, 0], s[0, 1] = c, si
        s[1, 0], s[1, 1] = -si, c
        s[2, 2] = 1.0
        for leg in LEG_NAMES:
            for part in ("hip", "knee", "piston"):
                jid = self.pin_model.getJointId(f"{leg}_{part}")
                s[self.pin_model.joints[jid].idx_v, self.skeleton.getJoint(f"{leg}_{part}").getIndexInSkeleton(0)] = 1.0
        return s

    def pinocchio_foot_positions(self, q_dart: np.ndarray) -> np.ndarray:
        q = self.pinocchio_configuration(q_dart)
        pin.forwardKinematics(self.pin_model, self.pin_data, q)
        pin.updateFramePlacements(self.pin_model, self.pin_data)
        out = []
        for leg in LEG_NAMES:
            fid = self.pin_model.getFrameId(f"{leg}_rod")
            out.append(self.pin_data.oMf[fid].translation[[0, 2]])
        return np.array(out)

    def pinocchio_mass_matrix(self, q_dart: np.ndarray) -> np.ndarray:
        """pinocchio's mass matrix mapped into DART's coordinates: S^T M S."""
        m = pin.crba(self.pin_model, self.pin_data, self.pinocchio_configuration(q_dart))
        m = np.triu(m) + np.triu(m, 1).T
        s = self.pinocchio_velocity_map(q_dart)
        return s.T @ m @ s
