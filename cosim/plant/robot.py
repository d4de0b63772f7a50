"""The paper's quadruped robot (Wu, Shao, Wang, sec. IV): its parameters, its
generalized coordinates and its kinematics, without any simulator.

Robot (with the choices the paper leaves open)
----------------------------------------------
* Trunk: a box 1.05 m long (x), 0.72 m wide (y), 0.15 m thick (z, chosen),
  36 kg (chosen), uniform density. Its frame is at the box centre; the box is
  centred on the hip plane (hips at z = 0 in the trunk frame), so the trunk top
  is 0.075 m above the hip axes.
* Hips at x = +/-0.45 m, y = +/-0.30 m in the trunk frame (chosen). The legs
  move in vertical planes y = +/-0.30 m; with foot spheres of radius 0.03 m the
  whole robot is 0.72 m wide (the trunk's width): it fits through the 0.8 m hole.
* 12 DOF in the paper, hip yaw locked at 0 in all its experiments: the hip yaw
  joints are **not modelled** (rigidly locked). 8 driven joints remain: hip
  pitch and knee per leg, both rotations about the trunk's y axis.
* Thigh 0.35 m, 1.8 kg; shank 0.38 m, 1.2 kg (chosen); each a uniform rod of
  radius ``link_radius`` (0.03 m) for the inertia, COM at mid-length.
  Total mass 36 + 4 * (1.8 + 1.2) = 48 kg.
* Initial posture hip = pi/6, knee = pi/3 (trunk-thigh pi/3, thigh-shank
  2 pi/3): the shank tip is 0.632 m below and 0.015 m behind the hip.
* Foot: a sphere of radius 0.03 m. **Choice**: with ``foot_contact_at_tip=True``
  (default) the sphere centre is fixed in the shank 0.03 m *above the shank tip
  in the initial posture* (i.e. shank tip + r * world-up at the initial posture,
  expressed in the shank frame). The ground contact point of the initial
  posture is then exactly the shank tip, the hip height is exactly the
  contract's 0.632 m and the foot is exactly 0.015 m behind the hip. When the
  shank turns by ``d`` from its initial direction the contact point moves by
  about ``r * d`` (< 1 cm for the gait's +/-0.3 rad) from the tip: the foot is a
  small "heel ball". With ``foot_contact_at_tip=False`` the sphere centre is the
  shank tip and the hip height of the initial posture is 0.662 m.
* Initial state: by default (``start_in_equilibrium=True``) the robot starts in
  an estimate of its static equilibrium under the initial position commands
  (:func:`equilibrium_coordinates`): foot loads from the moment balance, contact
  compression F/k, servo deflection tau/kp of every joint, trunk height and a
  small pitch (~1 mrad, the COG is 2 cm ahead of the hips' centre) from the
  front and hind foot heights.

Generalized coordinates (the floating-base tree; "tree signs")
-------------------------------------------------------------
``[x, y, z, yaw, q4, roll, LF.hip, LF.knee, RF.hip, ..., RH.knee]``: a floating
base of three translations and the rotations ``Rz(yaw) Ry(q4) Rx(roll)`` (ZYX
Tait-Bryan), then every joint as a right-handed rotation about the trunk's +y
axis, in the contract's joint order (:data:`cosim.fmi.contract.JOINT_NAMES`).
``q4`` is nose-down positive; the contract pitch is nose-up positive:
``pitch = -q4``, ``roll = q5`` (left side up positive), ``yaw = q3``. A positive
rotation about +y turns a downward vector toward -x, hence the contract hip
angle is ``-q_hip`` and the contract knee angle ``+q_knee`` (:data:`JOINT_SIGN`);
torques convert with the same signs (the power ``tau * qdot`` is invariant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..fmi.contract import FRONT_LEGS, HIND_LEGS, JOINT_NAMES, JOINTS, LEGS, is_front, is_left

# Indices of the floating base in the generalized coordinates.
X, Y, Z, YAW, PITCH_DOWN, ROLL = range(6)
N_BASE = 6  #: floating-base coordinates
N_JOINTS = len(JOINT_NAMES)  #: driven joints (8)
N_COORD = N_BASE + N_JOINTS
N_LEGS = len(LEGS)
JOINTS_PER_LEG = len(JOINTS)
HIP, KNEE = JOINTS.index("hip"), JOINTS.index("knee")  #: a joint's index within its leg

#: contract angle = JOINT_SIGN * tree joint coordinate (and the same for torques)
JOINT_SIGN = np.array([-1.0 if joint == "hip" else 1.0 for _ in LEGS for joint in JOINTS])
#: (front +1 / hind -1, left +1 / right -1) per leg, in LEGS order
LEG_SIDES = np.array([[1.0 if is_front(leg) else -1.0, 1.0 if is_left(leg) else -1.0] for leg in LEGS])
IS_FRONT = np.array([is_front(leg) for leg in LEGS])
#: one front and one hind leg (indices into LEGS): the equilibrium's moment balance about y
A_FRONT_LEG, A_HIND_LEG = LEGS.index(FRONT_LEGS[0]), LEGS.index(HIND_LEGS[0])


@dataclass
class RobotParams:
    """All model parameters (SI units; defaults as documented in the module docstring)."""

    trunk_length: float = 1.05  #: m, along x
    trunk_width: float = 0.72  #: m, along y
    trunk_height: float = 0.15  #: m, thickness along z (chosen)
    hip_x: float = 0.45  #: m, |x| of the hip axes in the trunk frame
    hip_y: float = 0.30  #: m, |y| of the leg planes in the trunk frame
    hip_z: float = 0.0  #: m, z of the hip axes in the trunk frame (trunk centred on them)
    thigh_length: float = 0.35  #: m
    shank_length: float = 0.38  #: m
    link_radius: float = 0.03  #: m, rod radius for thigh/shank inertia and drawing
    trunk_mass: float = 36.0  #: kg
    thigh_mass: float = 1.8  #: kg
    shank_mass: float = 1.2  #: kg
    gravity: float = 9.81  #: m/s^2
    hip0: float = math.pi / 6  #: rad, initial contract hip angle
    knee0: float = math.pi / 3  #: rad, initial contract knee angle
    foot_radius: float = 0.03  #: m
    foot_contact_at_tip: bool = True  #: see module docstring ("Foot")
    # The foot contact's defaults: a floor that cannot pull, the rubber-soled foot of
    # cosim.experiments.presets.RUBBER_FOOT (docs/model.md, "A floor that cannot pull"): a solid rubber
    # sphere's Hertz spring (Shore A 60, 3 cm), its damping ramped from zero at zero depth as MSC Adams'
    # IMPACT ramps it (the paper's plant), rubber's friction on concrete. The adhesive spring-damper of
    # earlier results is the named contact "linear" (cosim.experiments.presets.CONTACTS).
    #: N/m^contact_exponent: the rubber sphere's Hertz stiffness 4/3 E* sqrt(R), 1.11e6, rounded
    contact_stiffness: float = 1.1e6
    #: N s/m: a restitution of 0.5 at the static load's stiffness (RUBBER_FOOT.damping, 508, rounded)
    contact_damping: float = 500.0
    friction: float = 0.8  #: dynamic friction coefficient: rubber on dry concrete, 0.6-0.85
    #: m/s, friction proportional zone (regularisation): a friction bounded by friction times the normal
    #: force sticks only by it; over 1 mm/s the stance feet slid 16.6 mm per stance (docs/model.md)
    friction_zone: float = 0.01
    #: Exudyn impactModel of the foot contact: 0 spring-damper, 1 Hunt-Crossley, 2 Gonthier (damping
    #: proportional to the penetration); contact_damping is added in every model (set it to 0 with 1 or 2)
    contact_impact_model: int = 0
    contact_restitution: float = 1.0  #: coefficient of restitution of impactModel 1 and 2 (> 0)
    contact_min_impact_velocity: float = 0.0  #: m/s, lower bound of the impact velocity in impactModel 1 and 2
    #: exponent e of the spring contact_stiffness * depth^e (1.5: Hertz's sphere on a plane; 1: Exudyn's
    #: linear spring, contact_stiffness then in N/m); other than 1 only with foot_contact_solver="linearized"
    contact_exponent: float = 1.5
    #: m, depth at which contact_damping is reached, from zero at zero depth by MSC Adams IMPACT's cubic step
    #: (0: contact_damping at any depth, Exudyn's); other than 0 only with foot_contact_solver="linearized".
    #: A fifth of the static depth (2.7 mm): full damping over most of a stance
    contact_damping_depth: float = 5e-4
    #: a floor that cannot pull: the normal force max(0, law), the friction at most friction times it (False:
    #: Exudyn's law, which pulls a lifting foot); True only with foot_contact_solver="linearized"
    contact_no_tension: bool = True
    #: how the foot/ground contact is solved: "linearized" (Exudyn's sphere/triangle law expanded at every
    #: solver step, integrated as an ObjectGenericODE2: 2.4x faster walks, 5.5x on Hunt-Crossley;
    #: cosim.plant.foot_contact) or "exudyn" (an ObjectContactSphereTriangle per foot inside Exudyn's Newton)
    foot_contact_solver: str = "linearized"
    kp: float = 3000.0  #: N m/rad, servo stiffness (position mode)
    kd: float = 120.0  #: N m s/rad, servo damping (position mode)
    #: N m s/rad, the joints' own viscous damping (a geared drive's gearbox and motor), acting in torque mode;
    #: in position mode the servo's kd stands for the drive's whole damping and contains it. The same drive
    #: in both modes: kd = 120 = the FMU's held PD (its kd, 40 by default: about all a PD held over 1 ms
    #: can add) + this 80 (docs/model.md, "Torque mode")
    joint_damping: float = 80.0
    torque_limit: float = 300.0  #: N m, |joint torque| limit (position and torque mode)
    #: "limited" (Exudyn's PD, limited by a user function on the steps near the limit), "python" (a
    #: user-function PD with the limit on every step) or "builtin" (Exudyn's PD, no limit): cosim.plant.model
    servo: str = "limited"
    servo_limit_margin: float = 150.0  #: N m, servo='limited': limit on for a step starting this close to it
    #: m, foot_contact_solver="exudyn": a foot's ground contact is switched off for a solver step that starts
    #: with the foot sphere higher than this above the ground (0: always on); exact while the foot cannot
    #: fall this far in a step
    foot_contact_margin: float = 0.005
    start_in_equilibrium: bool = True  #: start in the estimated static equilibrium
    step_size: float = 1e-3  #: s, maximum solver step
    min_step_size: float = 1e-6  #: s, adaptive step lower bound
    #: Newton relative tolerance (its error is ~5 % of the 1 ms step's; cosim.plant.model)
    relative_tolerance: float = 1e-3
    absolute_tolerance: float = 1e-6  #: Newton absolute tolerance (residual units, N); the default 1e-10 fails at rest
    spectral_radius: float = 0.8  #: generalized-alpha rho_infinity (Exudyn default 0.8)
    wall_contact: bool = True  #: model the collision of trunk and legs with a wall when one is given
    wall_contact_stiffness: float = 1e5  #: N/m per penetrating trunk or hole-edge sample point
    wall_contact_damping: float = 1e3  #: N s/m per penetrating trunk or hole-edge sample point
    wall_leg_stiffness: float = 1e5  #: N/m per penetrating leg sphere (cosim.plant.wall_contact)
    wall_leg_damping: float = 200.0  #: N s/m per penetrating leg sphere
    wall_friction: float = 0.3  #: robot/wall friction coefficient
    wall_sample_spacing: float = 0.05  #: m, spacing of the contact sample points on trunk and hole edges
    wall_contact_step: float = 2.5e-4  #: s, longest solver step while a body touches a wall

    @property
    def total_mass(self) -> float:
        """kg, whole robot."""
        return self.trunk_mass + N_LEGS * (self.thigh_mass + self.shank_mass)


# ---------------------------------------------------------------------- rotations
def rot_y(a: np.ndarray | float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def drot_y(a: float) -> np.ndarray:
    """d rot_y / da."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])


def rot_zyx(yaw: float, q4: float, roll: float) -> np.ndarray:
    """Trunk rotation Rz(yaw) Ry(q4) Rx(roll) (the floating base's joint order)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(q4), math.sin(q4)
    cx, sx = math.cos(roll), math.sin(roll)
    return np.array(
        [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx],
        ]
    )


def trunk_rotation(q: np.ndarray) -> np.ndarray:
    """Trunk rotation matrix (trunk to world, 3 x 3) of generalized coordinates q."""
    return rot_zyx(q[YAW], q[PITCH_DOWN], q[ROLL])


def base_rotation_axes(q: np.ndarray) -> np.ndarray:
    """The world axes (rows: yaw, pitch, roll) of the floating base's rotation joints
    Rz(q3) Ry(q4) Rx(q5): world z, Rz e_y and Rz Ry e_x."""
    cz, sz = math.cos(q[YAW]), math.sin(q[YAW])
    cy, sy = math.cos(q[PITCH_DOWN]), math.sin(q[PITCH_DOWN])
    return np.array([[0.0, 0.0, 1.0], [-sz, cz, 0.0], [cz * cy, sz * cy, -sy]])


def omega_world(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """rad/s, trunk angular velocity in the world for base Rz(q3) Ry(q4) Rx(q5)."""
    ez, ey, ex = base_rotation_axes(q)
    return qd[YAW] * ez + qd[PITCH_DOWN] * ey + qd[ROLL] * ex


# ---------------------------------------------------------------------- legs
class LegPoints(NamedTuple):
    """Trunk-frame points of the four legs, each (4, 3) in LEGS order, m."""

    hips: np.ndarray
    knees: np.ndarray
    tips: np.ndarray  #: shank tips
    thigh_coms: np.ndarray
    shank_coms: np.ndarray
    foot_centres: np.ndarray  #: foot-sphere centres


def initial_joint_angles(p: RobotParams) -> np.ndarray:
    """rad, the contract initial posture (8): hip = hip0, knee = knee0 per leg."""
    return np.array([p.hip0, p.knee0] * N_LEGS)


def foot_centre_local(p: RobotParams) -> np.ndarray:
    """m, foot-sphere centre in the shank's frame (module docstring, "Foot")."""
    c = np.array([0.0, 0.0, -p.shank_length])
    if p.foot_contact_at_tip:
        b0 = -p.hip0 + p.knee0  # absolute shank angle (tree signs) in the initial posture
        c = c + p.foot_radius * np.array([-math.sin(b0), 0.0, math.cos(b0)])
    return c


def leg_points(p: RobotParams, qj: np.ndarray) -> LegPoints:
    """Trunk-frame leg points for tree joint angles qj (8)."""
    hips = np.column_stack(
        [LEG_SIDES[:, 0] * p.hip_x, LEG_SIDES[:, 1] * p.hip_y, np.full(N_LEGS, p.hip_z)]
    )
    a = qj[HIP::JOINTS_PER_LEG]  # thigh angle about +y
    b = a + qj[KNEE::JOINTS_PER_LEG]  # shank angle about +y
    zero = np.zeros(N_LEGS)
    d1 = np.column_stack([-np.sin(a), zero, -np.cos(a)])
    d2 = np.column_stack([-np.sin(b), zero, -np.cos(b)])
    knees = hips + p.thigh_length * d1
    tips = knees + p.shank_length * d2
    fc = foot_centre_local(p)
    # shank frame: x axis (cos b, 0, -sin b), z axis (sin b, 0, cos b) (rotation about y)
    centres = knees + fc[0] * np.column_stack([np.cos(b), zero, -np.sin(b)]) + fc[2] * np.column_stack(
        [np.sin(b), zero, np.cos(b)]
    )
    return LegPoints(hips, knees, tips, hips + 0.5 * p.thigh_length * d1, knees + 0.5 * p.shank_length * d2, centres)


class LegKinematics:
    """The leg points a measurement needs, in the world, for one robot's parameters: the
    values of :func:`leg_points` and :func:`trunk_rotation` (to rounding), with the
    constants computed once and scalar floats instead of numpy (a measurement at every
    1 ms step: numpy calls on 4-vectors cost about a microsecond each)."""

    def __init__(self, p: RobotParams):
        self.hips = [tuple(h) for h in leg_points(p, np.zeros(N_JOINTS)).hips.tolist()]
        self.thigh = p.thigh_length
        self.shank = p.shank_length
        self.centre_x, _, self.centre_z = foot_centre_local(p).tolist()
        m1, m2 = p.thigh_mass / p.total_mass, p.shank_mass / p.total_mass  # one thigh's, one shank's share
        self.cog_thigh = (0.5 * m1 + m2) * p.thigh_length  # COG moment per unit thigh direction
        self.cog_shank = 0.5 * m2 * p.shank_length  # ... per unit shank direction
        hips = np.array(self.hips)
        self.cog_hips = ((m1 + m2) * hips.sum(0)).tolist()  # the legs' masses all at their hips

    def _sagittal(self, hx: float, hz: float, sa: float, ca: float, sb: float, cb: float) -> tuple:
        """Trunk-frame (x, z) of a leg's knee, shank tip and foot-sphere centre (in its plane y = the hip's)
        for the hip at (hx, hz) and the sines and cosines of the thigh's angle a and the shank's b about +y."""
        l1, l2, fx, fz = self.thigh, self.shank, self.centre_x, self.centre_z
        kx, kz = hx - l1 * sa, hz - l1 * ca
        return kx, kz, kx - l2 * sb, kz - l2 * cb, kx + fx * cb + fz * sb, kz - fx * sb + fz * cb

    def link_ends(self, pos: list, rot: list, qj: list) -> list[tuple[tuple, tuple, tuple, tuple]]:
        """Per leg (LEGS order), the world hip, knee, shank tip and foot-sphere centre (3-tuples) for the
        trunk centre at ``pos`` with rotation rows ``rot`` (3 x 3) and joint angles ``qj`` (8, tree signs),
        all lists of floats."""
        px, py, pz = pos
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot

        def world(x, y, z):
            return (px + r00 * x + r01 * y + r02 * z, py + r10 * x + r11 * y + r12 * z,
                    pz + r20 * x + r21 * y + r22 * z)

        out = []
        for leg, (hx, hy, hz) in enumerate(self.hips):
            a = qj[JOINTS_PER_LEG * leg + HIP]
            b = a + qj[JOINTS_PER_LEG * leg + KNEE]
            kx, kz, tx, tz, fcx, fcz = self._sagittal(hx, hz, math.sin(a), math.cos(a), math.sin(b), math.cos(b))
            out.append((world(hx, hy, hz), world(kx, hy, kz), world(tx, hy, tz), world(fcx, hy, fcz)))
        return out

    def world(self, q: list) -> tuple[list, list, list, list]:
        """(trunk rotation rows (3 x 3), shank tips (4 x 3), foot-sphere centres (4 x 3),
        COG (3)) in the world for generalized coordinates q (14, a list of floats)."""
        x, y, z, yaw, q4, roll = q[:N_BASE]
        cz, sz, cy, sy = math.cos(yaw), math.sin(yaw), math.cos(q4), math.sin(q4)
        cx, sx = math.cos(roll), math.sin(roll)
        r00, r01, r02 = cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx
        r10, r11, r12 = sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx
        r20, r21, r22 = -sy, cy * sx, cy * cx
        tips, centres = [], []
        gx, gy, gz = self.cog_hips
        for leg in range(N_LEGS):
            a = q[N_BASE + JOINTS_PER_LEG * leg + HIP]  # thigh angle about +y
            b = a + q[N_BASE + JOINTS_PER_LEG * leg + KNEE]  # shank angle about +y
            sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
            hx, hy, hz = self.hips[leg]
            _, _, tx, tz, fcx, fcz = self._sagittal(hx, hz, sa, ca, sb, cb)
            for px, pz, out in ((tx, tz, tips), (fcx, fcz, centres)):
                out.append([x + r00 * px + r01 * hy + r02 * pz, y + r10 * px + r11 * hy + r12 * pz,
                            z + r20 * px + r21 * hy + r22 * pz])
            gx -= self.cog_thigh * sa + self.cog_shank * sb
            gz -= self.cog_thigh * ca + self.cog_shank * cb
        rot = [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]
        cog = [
            x + r00 * gx + r01 * gy + r02 * gz,
            y + r10 * gx + r11 * gy + r12 * gz,
            z + r20 * gx + r21 * gy + r22 * gz,
        ]
        return rot, tips, centres, cog


def equilibrium_coordinates(p: RobotParams) -> np.ndarray:
    """Generalized coordinates (14) of the estimated static equilibrium under the
    initial position commands (module docstring, "Initial state"); with
    ``start_in_equilibrium=False`` the nominal posture with its feet on the ground."""
    q_cmd = JOINT_SIGN * initial_joint_angles(p)
    qj = q_cmd.copy()
    W = p.total_mass * p.gravity
    loads = np.full(N_LEGS, W / N_LEGS)
    for _ in range(4) if p.start_in_equilibrium else []:
        pts = leg_points(p, qj)
        knees, cth, csh = pts.knees, pts.thigh_coms, pts.shank_coms
        # the lowest sphere point is below the centre: contact x = centre x (level trunk)
        xf = pts.foot_centres[:, 0]
        cog_x = (p.thigh_mass * cth[:, 0].sum() + p.shank_mass * csh[:, 0].sum()) / p.total_mass
        front, hind = xf[A_FRONT_LEG], xf[A_HIND_LEG]
        f_front = W * (cog_x - hind) / (front - hind)  # both front feet together
        loads = np.where(IS_FRONT, f_front / len(FRONT_LEGS), (W - f_front) / len(HIND_LEGS))
        # joint torques (about +y, tree signs) holding the load: tau = sum r_x F_z - r_x m g
        g = p.gravity
        tau_knee = (xf - knees[:, 0]) * loads - (csh[:, 0] - knees[:, 0]) * p.shank_mass * g
        tau_hip = (xf - pts.hips[:, 0]) * loads - (csh[:, 0] - pts.hips[:, 0]) * p.shank_mass * g - (
            cth[:, 0] - pts.hips[:, 0]
        ) * p.thigh_mass * g
        tau = np.column_stack([tau_hip, tau_knee]).ravel()
        kp = np.broadcast_to(np.asarray(p.kp, dtype=float), q_cmd.shape)
        qj = np.where(kp > 0, q_cmd - tau / np.where(kp > 0, kp, 1.0), q_cmd)  # PD: tau = kp (q_cmd - q)
    cen = leg_points(p, qj).foot_centres
    # the spring's depth under each foot's static load: load = k depth^e
    penetration = (
        (np.maximum(loads, 0.0) / p.contact_stiffness) ** (1.0 / p.contact_exponent)
        if p.start_in_equilibrium else np.zeros(N_LEGS)
    )
    # sphere bottoms at -penetration for front and hind legs: solve for trunk height z0 and
    # pitch q4 (small angle): z0 - q4 * x_c + z_c - r = -pen
    cf, ch = cen[A_FRONT_LEG], cen[A_HIND_LEG]
    pf, ph = penetration[A_FRONT_LEG], penetration[A_HIND_LEG]
    A = np.array([[1.0, -cf[0]], [1.0, -ch[0]]])
    rhs = np.array([p.foot_radius - cf[2] - pf, p.foot_radius - ch[2] - ph])
    z0, q4 = np.linalg.solve(A, rhs)
    for _ in range(3):  # exact rotation instead of the small-angle form
        R = rot_y(q4)
        bottoms = z0 + cen @ R[2] - p.foot_radius + penetration
        J = np.array([[1.0, (cf @ drot_y(q4)[2])], [1.0, (ch @ drot_y(q4)[2])]])
        dz, dq = np.linalg.solve(J, -bottoms[[A_FRONT_LEG, A_HIND_LEG]])
        z0, q4 = z0 + dz, q4 + dq
    return np.concatenate([[0.0, 0.0, z0, 0.0, q4, 0.0], qj])
