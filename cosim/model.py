"""Exudyn multibody model of the paper's quadruped robot (Wu, Shao, Wang, sec. IV).

The model is the Exudyn counterpart of the paper's MSC.Adams robot. It is built
without global state: every :class:`QuadrupedModel` owns its own Exudyn
``SystemContainer``; a master loop (or a notebook) drives it through
:meth:`QuadrupedModel.run` and a communication-point callback.

Conventions (the project's DESIGN.md)
----------------------------------------
* World frame x forward, y left, z up, gravity -z, ground plane z = 0. SI units,
  angles in radians.
* Every 8-vector (angles, velocities, commands, torques) is ordered
  ``[LF.hip, LF.knee, RF.hip, RF.knee, LH.hip, LH.knee, RH.hip, RH.knee]``
  (:data:`JOINT_NAMES`).
* Contract hip angle: the thigh's angle from the trunk's downward normal,
  positive when the foot moves forward (+x of the trunk). Contract knee angle:
  flexion from the straight leg, positive with the shank turned back under the
  thigh. Exudyn's ``RevoluteY`` turns a downward vector toward -x for a
  positive angle, hence ``hip_contract = -q_exudyn_hip`` and
  ``knee_contract = +q_exudyn_knee`` (:data:`JOINT_SIGN`); torques convert with
  the same signs (the power ``tau * qdot`` is invariant).
* Body attitude: Exudyn's floating base is ``PrismaticX, PrismaticY,
  PrismaticZ, RevoluteZ, RevoluteY, RevoluteX`` with the trunk as link 5, so the
  trunk rotation is ``Rz(yaw) Ry(q4) Rx(roll)`` (ZYX Tait-Bryan). ``q4`` is
  nose-down positive; the contract pitch is nose-up positive:
  ``pitch = -q4``, ``roll = q5`` (right-hand about x: left side up is
  positive), ``yaw = q3``.

Robot (paper sec. IV, with the choices the paper leaves open)
-------------------------------------------------------------
* Trunk: a box 1.05 m long (x), 0.72 m wide (y), 0.15 m thick (z, chosen),
  36 kg (chosen), uniform density. Its frame (Exudyn link 5) is at the box
  centre; the box is centred on the hip plane (hips at z = 0 in the trunk
  frame), so the trunk top is 0.075 m above the hip axes.
* Hips at x = +/-0.45 m, y = +/-0.30 m in the trunk frame (chosen). The legs
  move in vertical planes y = +/-0.30 m; with foot spheres of radius 0.03 m the
  whole robot is 0.72 m wide (the trunk's width): it fits through the 0.8 m hole.
* 12 DOF in the paper, hip yaw locked at 0 in all its experiments: the hip yaw
  joints are **not modelled** (rigidly locked). 8 driven joints remain: hip
  pitch and knee per leg, both Exudyn ``RevoluteY``.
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
* Foot/ground contact: one ``ObjectContactSphereTriangle`` per foot against one
  large ground triangle (``includeEdges=0``); linear penalty model
  k = 1e5 N/m, d = 2e3 N s/m, dynamic friction 0.8, friction proportional
  (regularisation) zone 0.01 m/s.
* Initial state: by default (``start_in_equilibrium=True``) the robot starts in
  an estimate of its static equilibrium under the initial position commands:
  foot loads from the moment balance, contact compression F/k, servo
  deflection tau/kp of every joint, trunk height and a small pitch (~1 mrad,
  the COG is 2 cm ahead of the hips' centre) from the front and hind foot
  heights. The commands stay the nominal posture; standing, the COG then moves
  by 0.012 mm in 5 s, from t = 0 (no settling period excluded).

Servo and actuation
-------------------
* Position mode (:meth:`QuadrupedModel.set_position_targets`): a PD servo with a
  torque limit, ``tau = clip(kp (q_cmd - q) + kd (qd_cmd - qd), -L, L)``,
  evaluated by an ``ObjectKinematicTree`` ``forceUserFunction`` at *every*
  evaluation of the equations of motion (implicitly, inside Newton), so the
  saturation is exact and the servo is as stable as Exudyn's built-in PD.
  Exudyn's built-in ``jointPControlVector``/``jointDControlVector`` PD has no
  limit; it is used only with ``servo='builtin'`` (about 25 % faster, torques
  above the limit: 430 N m seen in the test walk).
* Defaults kp = 3000 N m/rad, kd = 120 N m s/rad. In the open-loop test walk
  (T = 1 s, duty 0.75) kp >= 2000 with kd >= 80 walked reliably; kd <= 40 or
  kp <= 1000 made the trunk rock on the diagonals and the walk fail. The test
  gait moves the stance hip *linearly*; with a cosine-shaped stance (as a Hopf
  CPG's x gives) the stance feet move at different speeds, slip against each
  other and the same walk mostly failed (COG went backwards): see the report.
* Torque mode (:meth:`QuadrupedModel.set_joint_torques`): contract-sign torques
  (clipped to the torque limit) are held constant (zero-order hold) until the
  next call; no internal PD. A PD computed outside (e.g. by the FMU) at a 1 ms
  communication step is explicit: keep kd well below I/h (swing-leg knee
  inertia about 0.06 kg m^2, so kd < ~50 N m s/rad at 1 ms).

Solver
------
Generalized-alpha (``exu.SolveDynamic``, spectral radius 0.8) with maximum step
h = 1 ms, ``discontinuous.useRecommendedStepSize=False``,
``newton.relativeTolerance=1e-6``, adaptive step on. Additionally
``newton.absoluteTolerance=1e-6`` (the default 1e-10 cannot be met near rest:
Newton fails at relative errors ~1e-6 and the step is reduced to the minimum).
The contact data coordinates start with the true initial gap (a zero gap made
the first step fail four times). ``sys.exudynFast = True`` is set before the
first ``import exudyn`` (the fast build); if exudyn was imported before this
module, whatever build was loaded is used.

Communication grid: :meth:`QuadrupedModel.run` runs one ``SolveDynamic`` with a
pre-step function. The adaptive step control would leave the grid after a
rejected step (halving, then doubling after 10 good steps, ends off the grid),
so the pre-step function shortens any step that would jump over the next
communication point (writing the solver's ``it.currentStepSize`` and
``it.currentTime``) and restores the previous step size afterwards. The callback
is then called exactly at t = k h_comm with the state of that time.

Obstacle (second experiment)
----------------------------
:class:`Wall`: a 0.2 m thick wall whose face is 1.3 m ahead of the initial
front of the trunk (x = 0.525 + 1.3 = 1.825 m), with a 0.8 m wide, 0.4 m high
rectangular hole at ground level, centred on y = 0 (three boxes).
Trunk/wall contact (``wall_contact=True``) is an explicit penalty model in
Python: sample points every 5 cm on the 12 trunk-box edges are tested against
the wall's boxes, and points on the 6 hole edges against the trunk box; each
point inside gives k = 2e4 N/m, d = 200 N s/m along the nearest face normal plus
friction 0.3. The force and torque are evaluated at every step start and
applied through loads on a trunk-centre marker, held over the step (stable:
k h^2 / m << 1). Cost: nothing while the trunk is more than 0.65 m from the
wall, about 0.1 s per simulated s near it. Legs do not collide with the wall.
:func:`trunk_clearance` gives the exact geometric clearance of the trunk box to
the hole (top, left, right).

Notes on Exudyn 1.13.6
----------------------
* ``ObjectKinematicTree.linkForces`` did not act as documented (a force on the
  trunk link moved the robot the opposite way and rotated it); loads on a
  ``MarkerKinematicTreeRigid`` behave correctly and are used instead.
* The linear contact damping (d = 2e3) gives tensile (pulling) normal forces
  while a foot separates quickly; ``foot_forces`` reports them as they are.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace
from typing import Callable, Optional, Sequence

if "exudyn" not in sys.modules:
    sys.exudynFast = True  # select Exudyn's fast build (no range checks); must precede the import
import exudyn as exu  # noqa: E402
from exudyn import itemInterface as eii  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "LEGS",
    "JOINT_NAMES",
    "JOINT_SIGN",
    "RobotParams",
    "Wall",
    "Measurement",
    "Clearance",
    "QuadrupedModel",
    "trunk_clearance",
    "default_wall",
    "contract_foot_offset",
]

LEGS = ("LF", "RF", "LH", "RH")
JOINT_NAMES = tuple(f"{leg}.{j}" for leg in LEGS for j in ("hip", "knee"))
#: contract angle = JOINT_SIGN * Exudyn joint coordinate (and the same for torques)
JOINT_SIGN = np.array([-1.0, 1.0] * 4)
#: (front +1 / hind -1, left +1 / right -1) per leg, in LEGS order
LEG_SIDES = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
N_BASE = 6  # floating-base coordinates: x, y, z, yaw, q4 (nose down), roll
N_COORD = N_BASE + 8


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
    contact_stiffness: float = 1e5  #: N/m
    contact_damping: float = 2e3  #: N s/m
    friction: float = 0.8  #: dynamic friction coefficient
    friction_zone: float = 0.01  #: m/s, friction proportional zone (regularisation)
    kp: float = 3000.0  #: N m/rad, servo stiffness (position mode)
    kd: float = 120.0  #: N m s/rad, servo damping (position mode)
    torque_limit: float = 300.0  #: N m, |joint torque| limit (position and torque mode)
    servo: str = "limited"  #: "limited" (user-function PD with limit) or "builtin" (Exudyn PD, no limit)
    start_in_equilibrium: bool = True  #: start in the estimated static equilibrium
    step_size: float = 1e-3  #: s, maximum solver step
    min_step_size: float = 1e-6  #: s, adaptive step lower bound
    relative_tolerance: float = 1e-6  #: Newton relative tolerance
    absolute_tolerance: float = 1e-6  #: Newton absolute tolerance (residual units, N); the default 1e-10 fails at rest
    spectral_radius: float = 0.8  #: generalized-alpha rho_infinity (Exudyn default 0.8)
    wall_contact: bool = True  #: model trunk/wall contact when a wall is given
    wall_contact_stiffness: float = 2e4  #: N/m per penetrating sample point (spacing wall_sample_spacing)
    wall_contact_damping: float = 200.0  #: N s/m per penetrating sample point
    wall_friction: float = 0.3  #: trunk/wall friction coefficient
    wall_sample_spacing: float = 0.05  #: m, spacing of the contact sample points on trunk and hole edges

    @property
    def total_mass(self) -> float:
        """kg, whole robot."""
        return self.trunk_mass + 4 * (self.thigh_mass + self.shank_mass)


@dataclass
class Wall:
    """A wall with a rectangular hole at ground level (paper's second experiment).

    The wall occupies ``x_face <= x <= x_face + thickness``, ``|y - y_center| <= width/2``,
    ``0 <= z <= height``, minus the hole ``|y - hole_center_y| < hole_width/2``,
    ``z < hole_height``. Lengths in m.
    """

    x_face: float = 1.825  #: m, x of the face toward the robot
    thickness: float = 0.2  #: m
    hole_width: float = 0.8  #: m
    hole_height: float = 0.4  #: m
    hole_center_y: float = 0.0  #: m
    width: float = 3.0  #: m, overall wall width
    height: float = 1.2  #: m, overall wall height

    @property
    def x_back(self) -> float:
        """m, x of the back face."""
        return self.x_face + self.thickness

    @property
    def hole_y(self) -> tuple[float, float]:
        """m, (right, left) y limits of the hole."""
        return (self.hole_center_y - self.hole_width / 2, self.hole_center_y + self.hole_width / 2)


def default_wall(params: Optional[RobotParams] = None, distance: float = 1.3) -> Wall:
    """The paper's wall: face ``distance`` (m) ahead of the initial trunk front (x = L/2)."""
    p = params or RobotParams()
    return Wall(x_face=p.trunk_length / 2 + distance)


@dataclass
class Measurement:
    """State read at a communication point (contract conventions, SI units).

    Attributes:
        time: s
        trunk_position: m, trunk-box centre in the world (3)
        roll, pitch, yaw: rad; pitch nose up positive, roll about +x, yaw about +z
        trunk_velocity: m/s, trunk-centre velocity (3)
        q: rad, contract joint angles (8, JOINT_NAMES order)
        qd: rad/s, contract joint velocities (8)
        tau: N m, contract joint torques applied at this state (8): the saturated PD
            torque in position mode, the held torque in torque mode
        cog: m, whole-robot centre of gravity (3)
        feet: m, shank-tip positions in the world (4 x 3, LEGS order)
        foot_forces: N, ground normal force (world z) per foot (4)
        foot_contact_forces: N, full ground force per foot incl. friction (4 x 3)
        wall_force: N, trunk/wall contact force on the trunk (3; zeros without a wall)
        wall_penetration: m, largest trunk/wall penetration (0 = no contact)
    """

    time: float
    trunk_position: np.ndarray
    roll: float
    pitch: float
    yaw: float
    trunk_velocity: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    cog: np.ndarray
    feet: np.ndarray
    foot_forces: np.ndarray
    foot_contact_forces: np.ndarray
    wall_force: np.ndarray
    wall_penetration: float


@dataclass
class Clearance:
    """Geometric clearance of the trunk box to a wall's hole (m; negative = penetration).

    Attributes:
        top: hole_height minus the highest point of the trunk part inside the wall slab
        left: left hole edge minus that part's largest y
        right: that part's smallest y minus the right hole edge
        in_wall: True when part of the trunk box lies in the wall slab
            ``x_face <= x <= x_back``; otherwise all clearances are +inf
    """

    top: float
    left: float
    right: float
    in_wall: bool

    @property
    def side(self) -> float:
        """m, the smaller of the two side clearances."""
        return min(self.left, self.right)

    @property
    def minimum(self) -> float:
        """m, the smallest clearance."""
        return min(self.top, self.left, self.right)


def _rot_y(a: np.ndarray | float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _drot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])


def _rot_zyx(yaw: float, q4: float, roll: float) -> np.ndarray:
    """Trunk rotation Rz(yaw) Ry(q4) Rx(roll) (Exudyn base joint order)."""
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


def contract_foot_offset(hip: float, knee: float, l1: float = 0.35, l2: float = 0.38) -> tuple[float, float]:
    """Contract kinematics: shank tip relative to the hip in the trunk's x-z plane.

    Args:
        hip: rad, contract hip angle; knee: rad, contract knee angle; l1, l2: m.
    Returns:
        (dx, dz) in m: dx forward, dz up (negative below the hip).
    """
    dx = l1 * math.sin(hip) + l2 * math.sin(hip - knee)
    dz = -l1 * math.cos(hip) - l2 * math.cos(hip - knee)
    return dx, dz


def _box_corners(length: float, width: float, height: float) -> np.ndarray:
    s = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    return s * np.array([length, width, height]) / 2


_BOX_EDGES = np.array(
    [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
)  # 12 edges of _box_corners (corners differing in one coordinate)


def trunk_clearance(
    wall: Wall,
    trunk_position: Sequence[float],
    rotation: np.ndarray,
    params: Optional[RobotParams] = None,
) -> Clearance:
    """Exact minimal clearance of the trunk box to the hole edges of ``wall``.

    The part of the (convex) trunk box inside the wall slab ``x_face <= x <= x_back``
    is a convex polytope; its extreme z and y are attained at its vertices: the box
    corners inside the slab and the intersections of the 12 box edges with the two
    slab planes. Only the trunk box is checked (legs are not).

    Args:
        wall: the wall.
        trunk_position: m, trunk-box centre (3).
        rotation: trunk rotation matrix (3 x 3, trunk to world).
        params: robot dimensions (default RobotParams()).
    Returns:
        Clearance in m (negative = the box penetrates the wall around the hole).
    """
    p = params or RobotParams()
    corners = np.asarray(trunk_position, dtype=float) + _box_corners(
        p.trunk_length, p.trunk_width, p.trunk_height
    ) @ np.asarray(rotation).T
    x0, x1 = wall.x_face, wall.x_back
    pts = [corners[(corners[:, 0] >= x0) & (corners[:, 0] <= x1)]]
    a, b = corners[_BOX_EDGES[:, 0]], corners[_BOX_EDGES[:, 1]]
    dx = b[:, 0] - a[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        for xp in (x0, x1):
            s = (xp - a[:, 0]) / dx
            ok = np.isfinite(s) & (s >= 0.0) & (s <= 1.0)
            pts.append(a[ok] + s[ok, None] * (b[ok] - a[ok]))
    pts = np.concatenate(pts)
    if len(pts) == 0:
        return Clearance(math.inf, math.inf, math.inf, False)
    yr, yl = wall.hole_y
    return Clearance(
        top=float(wall.hole_height - pts[:, 2].max()),
        left=float(yl - pts[:, 1].max()),
        right=float(pts[:, 1].min() - yr),
        in_wall=True,
    )


def _sample_segment(a: np.ndarray, b: np.ndarray, spacing: float) -> np.ndarray:
    n = max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a + s * (b - a)


def _unique_rows(p: np.ndarray) -> np.ndarray:
    return np.unique(np.round(p, 9), axis=0)


def _omega_world(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """rad/s, trunk angular velocity in the world for base Rz(q3) Ry(q4) Rx(q5)."""
    cz, sz = math.cos(q[3]), math.sin(q[3])
    cy, sy = math.cos(q[4]), math.sin(q[4])
    ey = np.array([-sz, cz, 0.0])  # Rz e_y
    ex = np.array([cz * cy, sz * cy, -sy])  # Rz Ry e_x
    return qd[3] * np.array([0.0, 0.0, 1.0]) + qd[4] * ey + qd[5] * ex


class _WallContact:
    """Explicit penalty contact between the trunk box and one wall (see module docstring).

    Two sets of sample points (spacing ``wall_sample_spacing``): points on the 12 trunk-box
    edges tested against the wall's three blocks (axis-aligned boxes), and points on the
    hole's 6 edges tested against the trunk box. A point inside gives a spring-damper
    force along the normal of the nearest face (k, d per point) plus regularised Coulomb
    friction. Forces are evaluated once per solver step (pre-step) and held over the step.
    """

    def __init__(self, wall: Wall, p: RobotParams):
        self.wall = wall
        self.p = p
        yr, yl = wall.hole_y
        y0, y1 = wall.hole_center_y - wall.width / 2, wall.hole_center_y + wall.width / 2
        x0, x1 = wall.x_face, wall.x_back
        self.blocks = np.array(
            [
                [[x0, yl, 0.0], [x1, y1, wall.height]],  # left of the hole
                [[x0, y0, 0.0], [x1, yr, wall.height]],  # right of the hole
                [[x0, yr, wall.hole_height], [x1, yl, wall.height]],  # lintel
            ]
        )
        sp = p.wall_sample_spacing
        c = _box_corners(p.trunk_length, p.trunk_width, p.trunk_height)
        self.trunk_pts = _unique_rows(np.concatenate([_sample_segment(c[a], c[b], sp) for a, b in _BOX_EDGES]))
        hh = wall.hole_height
        edges = [
            ([x0, yr, hh], [x0, yl, hh]),
            ([x1, yr, hh], [x1, yl, hh]),
            ([x0, yr, 0.0], [x0, yr, hh]),
            ([x0, yl, 0.0], [x0, yl, hh]),
            ([x1, yr, 0.0], [x1, yr, hh]),
            ([x1, yl, 0.0], [x1, yl, hh]),
        ]
        self.wall_pts = _unique_rows(
            np.concatenate([_sample_segment(np.array(a), np.array(b), sp) for a, b in edges])
        )
        self.half = np.array([p.trunk_length, p.trunk_width, p.trunk_height]) / 2
        self.reach = float(np.linalg.norm(self.half))
        self.active = False

    def near(self, pos: np.ndarray) -> bool:
        return self.wall.x_face - self.reach <= pos[0] <= self.wall.x_back + self.reach

    def _penalty(self, depth, normal, vel):
        """Forces (n, 3) on the trunk for penetrations depth (n), normals (n, 3) pointing
        from the obstacle into free space (direction of the force on the trunk) and trunk
        point velocities vel (n, 3)."""
        p = self.p
        vn = np.einsum("ij,ij->i", vel, normal)
        fn = np.maximum(p.wall_contact_stiffness * depth - p.wall_contact_damping * vn, 0.0)
        vt = vel - vn[:, None] * normal
        sp = np.linalg.norm(vt, axis=1)
        ft = -(p.wall_friction * fn / np.maximum(sp, p.friction_zone))[:, None] * vt
        return fn[:, None] * normal + ft

    def forces(self, pos: np.ndarray, R: np.ndarray, v: np.ndarray, w: np.ndarray):
        """Total force and torque (about the trunk centre) on the trunk, world frame, N and N m;
        and the largest penetration (m)."""
        F = np.zeros(3)
        T = np.zeros(3)
        pen = 0.0
        # (a) trunk edge points inside wall blocks
        r = self.trunk_pts @ R.T
        P = pos + r
        for lo, hi in self.blocks:
            inside = np.all((P > lo) & (P < hi), axis=1)
            if not inside.any():
                continue
            Pi, ri = P[inside], r[inside]
            d = np.concatenate([Pi - lo, hi - Pi], axis=1)  # distances to the 6 faces
            k = np.argmin(d, axis=1)
            depth = d[np.arange(len(k)), k]
            normal = np.zeros((len(k), 3))
            normal[np.arange(len(k)), k % 3] = np.where(k < 3, -1.0, 1.0)
            f = self._penalty(depth, normal, v + np.cross(w, ri))
            F += f.sum(0)
            T += np.cross(ri, f).sum(0)
            pen = max(pen, float(depth.max()))
        # (b) hole edge points inside the trunk box
        rw = self.wall_pts - pos
        L = rw @ R  # trunk coordinates
        d = self.half - np.abs(L)
        inside = np.all(d > 0.0, axis=1)
        if inside.any():
            Li, di, ri = L[inside], d[inside], rw[inside]
            k = np.argmin(di, axis=1)
            depth = di[np.arange(len(k)), k]
            nl = np.zeros((len(k), 3))
            nl[np.arange(len(k)), k] = -np.sign(Li[np.arange(len(k)), k])  # push the trunk away
            normal = nl @ R.T
            f = self._penalty(depth, normal, v + np.cross(w, ri))
            F += f.sum(0)
            T += np.cross(ri, f).sum(0)
            pen = max(pen, float(depth.max()))
        return F, T, pen


class QuadrupedModel:
    """The quadruped as one Exudyn ``ObjectKinematicTree`` on a floating base.

    Coordinates of the ``NodeGenericODE2`` (Exudyn signs): ``[x, y, z, yaw, q4, roll,
    LF.hip, LF.knee, RF.hip, RF.knee, LH.hip, LH.knee, RH.hip, RH.knee]``; link ``i``
    belongs to coordinate ``i`` (links 0-4 massless, 5 trunk, then thigh/shank per leg).

    Typical use::

        model = QuadrupedModel(RobotParams())
        def cb(model, t):
            m = model.measure()
            model.set_position_targets(q_cmd, qd_cmd)
            return abs(m.pitch) < 0.5        # False stops the run
        model.run(5.0, cb, h_comm=1e-3)
    """

    def __init__(self, params: Optional[RobotParams] = None, obstacles: Optional[Sequence[Wall] | Wall] = None):
        """Build the Exudyn system.

        Args:
            params: robot parameters (default RobotParams()).
            obstacles: None (no obstacle), a Wall or a list of Walls.
        """
        self.params = replace(params) if params is not None else RobotParams()
        if isinstance(obstacles, Wall):
            obstacles = [obstacles]
        self.walls: list[Wall] = list(obstacles or [])
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        self.time = 0.0  # s, time of the current state
        self.mode = "position"
        self._q_cmd = JOINT_SIGN * self.initial_joint_angles()  # Exudyn signs
        self._qd_cmd = np.zeros(8)
        self._tau_hold = np.zeros(8)  # Exudyn signs (torque mode)
        self._f = np.zeros(N_COORD)
        self._wall_applied = False
        self.wall_force = np.zeros(3)  # N, trunk/wall contact force applied in the current step
        self.wall_penetration = 0.0  # m, largest trunk/wall penetration in the current step
        self.stats = {"callbacks": 0, "prestep_calls": 0, "late_points": 0, "max_lateness": 0.0, "snapped_steps": 0, "wall_contact_steps": 0, "max_wall_penetration": 0.0}
        self._build()

    # ------------------------------------------------------------------ kinematics helpers
    def initial_joint_angles(self) -> np.ndarray:
        """rad, the contract initial posture (8): hip = pi/6, knee = pi/3 per leg."""
        return np.array([self.params.hip0, self.params.knee0] * 4)

    def _foot_centre_local(self) -> np.ndarray:
        """m, foot-sphere centre in the shank link frame."""
        p = self.params
        c = np.array([0.0, 0.0, -p.shank_length])
        if p.foot_contact_at_tip:
            b0 = -p.hip0 + p.knee0  # Exudyn absolute shank angle in the initial posture
            c = c + p.foot_radius * np.array([-math.sin(b0), 0.0, math.cos(b0)])
        return c

    def _leg_points_local(self, qj: np.ndarray):
        """Trunk-frame points for Exudyn joint angles qj (8).

        Returns (hips, knees, tips, thigh_coms, shank_coms, foot_centres), each (4, 3)."""
        p = self.params
        hips = np.column_stack(
            [LEG_SIDES[:, 0] * p.hip_x, LEG_SIDES[:, 1] * p.hip_y, np.full(4, p.hip_z)]
        )
        a = qj[0::2]
        b = a + qj[1::2]
        d1 = np.column_stack([-np.sin(a), np.zeros(4), -np.cos(a)])
        d2 = np.column_stack([-np.sin(b), np.zeros(4), -np.cos(b)])
        knees = hips + p.thigh_length * d1
        tips = knees + p.shank_length * d2
        fc = self._foot_centre_local()
        # shank frame: x axis (cos b, 0, -sin b), z axis (sin b, 0, cos b) (rotation about y)
        centres = knees + fc[0] * np.column_stack([np.cos(b), np.zeros(4), -np.sin(b)]) + fc[2] * np.column_stack(
            [np.sin(b), np.zeros(4), np.cos(b)]
        )
        return hips, knees, tips, hips + 0.5 * p.thigh_length * d1, knees + 0.5 * p.shank_length * d2, centres

    def _equilibrium_state(self) -> np.ndarray:
        """Exudyn coordinates (14) of the estimated static equilibrium (see module docstring)."""
        p = self.params
        q_cmd = JOINT_SIGN * self.initial_joint_angles()
        qj = q_cmd.copy()
        W = p.total_mass * p.gravity
        loads = np.full(4, W / 4)
        for _ in range(4) if p.start_in_equilibrium else []:
            hips, knees, tips, cth, csh, cen = self._leg_points_local(qj)
            # the lowest sphere point is below the centre: contact x = centre x (level trunk)
            xf = cen[:, 0]
            cog_x = (p.thigh_mass * cth[:, 0].sum() + p.shank_mass * csh[:, 0].sum()) / p.total_mass
            front, hind = xf[0], xf[2]
            f_front = W * (cog_x - hind) / (front - hind)  # both front feet together
            loads = np.array([f_front / 2, f_front / 2, (W - f_front) / 2, (W - f_front) / 2])
            # joint torques (about +y, Exudyn sign) holding the load: tau = sum r_x F_z - r_x m g
            g = p.gravity
            tau_knee = (xf - knees[:, 0]) * loads - (csh[:, 0] - knees[:, 0]) * p.shank_mass * g
            tau_hip = (xf - hips[:, 0]) * loads - (csh[:, 0] - hips[:, 0]) * p.shank_mass * g - (
                cth[:, 0] - hips[:, 0]
            ) * p.thigh_mass * g
            tau = np.column_stack([tau_hip, tau_knee]).ravel()
            kp = np.broadcast_to(np.asarray(p.kp, dtype=float), q_cmd.shape)
            qj = np.where(kp > 0, q_cmd - tau / np.where(kp > 0, kp, 1.0), q_cmd)  # PD: tau = kp (q_cmd - q)
        hips, knees, tips, cth, csh, cen = self._leg_points_local(qj)
        penetration = loads / p.contact_stiffness if p.start_in_equilibrium else np.zeros(4)
        # sphere bottoms at -penetration for front and hind legs: solve for trunk height z0 and
        # pitch q4 (small angle): z0 - q4 * x_c + z_c - r = -pen
        cf, ch = cen[0], cen[2]
        A = np.array([[1.0, -cf[0]], [1.0, -ch[0]]])
        rhs = np.array([p.foot_radius - cf[2] - penetration[0], p.foot_radius - ch[2] - penetration[2]])
        z0, q4 = np.linalg.solve(A, rhs)
        for _ in range(3):  # exact rotation instead of the small-angle form
            R = _rot_y(q4)
            bottoms = z0 + cen @ R[2] - p.foot_radius + penetration
            J = np.array([[1.0, (cf @ _drot_y(q4)[2])], [1.0, (ch @ _drot_y(q4)[2])]])
            dz, dq = np.linalg.solve(J, -bottoms[[0, 2]])
            z0, q4 = z0 + dz, q4 + dq
        return np.concatenate([[0.0, 0.0, z0, 0.0, q4, 0.0], qj])

    # ------------------------------------------------------------------ build
    def _build(self) -> None:
        p = self.params
        mbs = self.mbs
        n_links = N_COORD
        jt = exu.JointType
        joint_types = [jt.PrismaticX, jt.PrismaticY, jt.PrismaticZ, jt.RevoluteZ, jt.RevoluteY, jt.RevoluteX]
        parents = [-1, 0, 1, 2, 3, 4]
        offsets = [[0.0, 0.0, 0.0]] * 6
        masses = [0.0] * 5 + [p.trunk_mass]
        coms = [[0.0, 0.0, 0.0]] * 6
        L, B, H = p.trunk_length, p.trunk_width, p.trunk_height
        m = p.trunk_mass
        inertias = [np.zeros((3, 3))] * 5 + [np.diag([m * (B**2 + H**2), m * (L**2 + H**2), m * (L**2 + B**2)]) / 12]

        def rod(mass: float, length: float) -> np.ndarray:
            r = p.link_radius
            it = mass * (length**2 / 12 + r**2 / 4)
            return np.diag([it, it, mass * r**2 / 2])

        hips, *_ = self._leg_points_local(np.zeros(8))
        for i in range(4):
            joint_types += [jt.RevoluteY, jt.RevoluteY]
            parents += [5, 6 + 2 * i]
            offsets += [list(hips[i]), [0.0, 0.0, -p.thigh_length]]
            masses += [p.thigh_mass, p.shank_mass]
            coms += [[0.0, 0.0, -p.thigh_length / 2], [0.0, 0.0, -p.shank_length / 2]]
            inertias += [rod(p.thigh_mass, p.thigh_length), rod(p.shank_mass, p.shank_length)]

        q0 = self._equilibrium_state()
        self.q0 = q0
        self.nKT = mbs.AddNode(
            eii.NodeGenericODE2(
                referenceCoordinates=[0.0] * n_links,
                initialCoordinates=list(q0),
                initialCoordinates_t=[0.0] * n_links,
                numberOfODE2Coordinates=n_links,
            )
        )
        builtin = p.servo == "builtin"
        if p.servo not in ("builtin", "limited"):
            raise ValueError(f"servo must be 'builtin' or 'limited', not {p.servo!r}")
        pvec = np.zeros(n_links)
        dvec = np.zeros(n_links)
        if builtin:
            pvec[N_BASE:] = p.kp
            dvec[N_BASE:] = p.kd
        gl = self._graphics_trunk()
        self.oKT = mbs.AddObject(
            eii.ObjectKinematicTree(
                nodeNumber=self.nKT,
                jointTypes=joint_types,
                linkParents=parents,
                jointTransformations=exu.Matrix3DList([np.eye(3)] * n_links),
                jointOffsets=exu.Vector3DList(offsets),
                linkInertiasCOM=exu.Matrix3DList(inertias),
                linkCOMs=exu.Vector3DList(coms),
                linkMasses=masses,
                gravity=[0.0, 0.0, -p.gravity],
                jointForceVector=[0.0] * n_links,
                jointPositionOffsetVector=list(np.concatenate([np.zeros(N_BASE), self._q_cmd])),
                jointVelocityOffsetVector=[0.0] * n_links,
                jointPControlVector=list(pvec),
                jointDControlVector=list(dvec),
                forceUserFunction=0 if builtin else self._force_user_function,
                visualization=eii.VObjectKinematicTree(graphicsDataList=gl),
            )
        )
        # ground
        self.oGround = mbs.AddObject(eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
        self.mGround = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=self.oGround, localPosition=[0.0, 0.0, 0.0]))
        big = 100.0
        ground_tri = exu.Vector3DList([[-big, -big, 0.0], [3 * big, -big, 0.0], [-big, 3 * big, 0.0]])
        fc = self._foot_centre_local()
        # initial gap per foot (data[0] of the contact; a consistent value avoids a failing first step)
        cen = self._leg_points_local(q0[N_BASE:])[5]
        gaps0 = q0[2] + cen[:, 2] - p.foot_radius
        self.foot_markers = []
        self.foot_contacts = []
        self.foot_data = []
        for i in range(4):
            mk = mbs.AddMarker(eii.MarkerKinematicTreeRigid(objectNumber=self.oKT, linkNumber=7 + 2 * i, localPosition=list(fc)))
            nd = mbs.AddNode(eii.NodeGenericData(initialCoordinates=[float(gaps0[i]), 0.0, 0.0, 0.0], numberOfDataCoordinates=4))
            oc = mbs.AddObject(
                eii.ObjectContactSphereTriangle(
                    markerNumbers=[mk, self.mGround],
                    nodeNumber=nd,
                    sphereRadius=p.foot_radius,
                    trianglePoints=ground_tri,
                    includeEdges=0,
                    dynamicFriction=p.friction,
                    frictionProportionalZone=p.friction_zone,
                    contactStiffness=p.contact_stiffness,
                    contactDamping=p.contact_damping,
                    visualization=eii.VObjectContactSphereTriangle(show=False),
                )
            )
            self.foot_markers.append(mk)
            self.foot_data.append(nd)
            self.foot_contacts.append(oc)
        # verification markers (not used by the simulation): hip joints and shank tips
        self.hip_markers = [mbs.AddMarker(eii.MarkerKinematicTreeRigid(objectNumber=self.oKT, linkNumber=6 + 2 * i, localPosition=[0.0, 0.0, 0.0])) for i in range(4)]
        self.tip_markers = [mbs.AddMarker(eii.MarkerKinematicTreeRigid(objectNumber=self.oKT, linkNumber=7 + 2 * i, localPosition=[0.0, 0.0, -p.shank_length])) for i in range(4)]
        self._wall_contacts: list[_WallContact] = []
        for w in self.walls:
            self._add_wall(w)
        if self._wall_contacts:
            # trunk/wall contact force and torque: loads on a marker at the trunk centre (global
            # frame). Note: ObjectKinematicTree.linkForces did not act as documented in 1.13.6
            # (opposite sign, wrong point of application), hence the marker loads.
            mt = mbs.AddMarker(eii.MarkerKinematicTreeRigid(objectNumber=self.oKT, linkNumber=5, localPosition=[0.0, 0.0, 0.0]))
            self._wall_load_f = mbs.AddLoad(eii.LoadForceVector(markerNumber=mt, loadVector=[0.0, 0.0, 0.0], bodyFixed=False))
            self._wall_load_t = mbs.AddLoad(eii.LoadTorqueVector(markerNumber=mt, loadVector=[0.0, 0.0, 0.0], bodyFixed=False))
        mbs.Assemble()

    def _graphics_trunk(self) -> list:
        """Graphics per link (trunk box, rods, foot spheres); not needed for simulation."""
        try:
            import exudyn.graphics as graphics
        except Exception:  # pragma: no cover
            return []
        p = self.params
        gl = [[] for _ in range(N_COORD)]
        gl[5] = [graphics.Brick(size=[p.trunk_length, p.trunk_width, p.trunk_height], color=graphics.color.steelblue)]
        for i in range(4):
            gl[6 + 2 * i] = [
                graphics.Cylinder(pAxis=[0, 0, 0], vAxis=[0, 0, -p.thigh_length], radius=p.link_radius, color=graphics.color.orange)
            ]
            gl[7 + 2 * i] = [
                graphics.Cylinder(pAxis=[0, 0, 0], vAxis=[0, 0, -p.shank_length], radius=0.8 * p.link_radius, color=graphics.color.grey),
                graphics.Sphere(point=list(self._foot_centre_local()), radius=p.foot_radius, color=graphics.color.red, nTiles=12),
            ]
        return gl

    def _add_wall(self, w: Wall) -> None:
        """Wall graphics (bricks on the ground) and, if enabled, trunk/wall contact."""
        import exudyn.graphics as graphics

        mbs = self.mbs
        yr, yl = w.hole_y
        y_min, y_max = w.hole_center_y - w.width / 2, w.hole_center_y + w.width / 2
        xc = (w.x_face + w.x_back) / 2
        bricks = [
            ([xc, (yl + y_max) / 2, w.height / 2], [w.thickness, y_max - yl, w.height]),
            ([xc, (y_min + yr) / 2, w.height / 2], [w.thickness, yr - y_min, w.height]),
            ([xc, w.hole_center_y, (w.hole_height + w.height) / 2], [w.thickness, w.hole_width, w.height - w.hole_height]),
        ]
        g = [graphics.Brick(centerPoint=c, size=s, color=graphics.color.lightgrey) for c, s in bricks]
        mbs.AddObject(eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0], visualization=eii.VObjectGround(graphicsData=g)))
        if self.params.wall_contact:
            self._add_wall_contact(w)

    def _add_wall_contact(self, w: Wall) -> None:
        """Trunk/wall contact: an explicit penalty model evaluated in the pre-step."""
        self._wall_contacts.append(_WallContact(w, self.params))

    # ------------------------------------------------------------------ servo
    def _force_user_function(self, mbs, t, itemNumber, q, q_t):
        """Generalized joint forces (Exudyn signs, 14): saturated PD or held torques."""
        f = self._f
        if self.mode == "position":
            p = self.params
            tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - q_t[N_BASE:])
            np.clip(tau, -p.torque_limit, p.torque_limit, out=f[N_BASE:])
        else:
            f[N_BASE:] = self._tau_hold
        return f

    def set_position_targets(self, q_cmd: Sequence[float], qd_cmd: Optional[Sequence[float]] = None) -> None:
        """Position mode: PD servo toward contract angles q_cmd (rad, 8) and velocities qd_cmd (rad/s, 8).

        The torque is ``clip(kp (q_cmd - q) + kd (qd_cmd - qd), -torque_limit, torque_limit)``
        (servo='limited'); with servo='builtin', Exudyn's PD without limit.
        Holds until the next call.
        """
        self._q_cmd = JOINT_SIGN * np.asarray(q_cmd, dtype=float)
        self._qd_cmd = JOINT_SIGN * (np.zeros(8) if qd_cmd is None else np.asarray(qd_cmd, dtype=float))
        if self.mode != "position":
            self.mode = "position"
            self._tau_hold[:] = 0.0
            if self.params.servo == "builtin":
                self._set_builtin_gains(True)
                self.mbs.SetObjectParameter(self.oKT, "jointForceVector", np.zeros(N_COORD))
        if self.params.servo == "builtin":
            mbs = self.mbs
            mbs.SetObjectParameter(self.oKT, "jointPositionOffsetVector", np.concatenate([np.zeros(N_BASE), self._q_cmd]))
            mbs.SetObjectParameter(self.oKT, "jointVelocityOffsetVector", np.concatenate([np.zeros(N_BASE), self._qd_cmd]))

    def _set_builtin_gains(self, on: bool) -> None:
        p = self.params
        pv = np.zeros(N_COORD)
        dv = np.zeros(N_COORD)
        if on:
            pv[N_BASE:] = p.kp
            dv[N_BASE:] = p.kd
        self.mbs.SetObjectParameter(self.oKT, "jointPControlVector", pv)
        self.mbs.SetObjectParameter(self.oKT, "jointDControlVector", dv)

    def set_joint_torques(self, tau: Sequence[float]) -> None:
        """Torque mode: contract-sign joint torques (N m, 8), clipped to the torque limit,
        held constant until the next call (no internal PD)."""
        p = self.params
        self._tau_hold = np.clip(JOINT_SIGN * np.asarray(tau, dtype=float), -p.torque_limit, p.torque_limit)
        if self.mode != "torque":
            self.mode = "torque"
            if p.servo == "builtin":
                self._set_builtin_gains(False)
        if p.servo == "builtin":
            self.mbs.SetObjectParameter(self.oKT, "jointForceVector", np.concatenate([np.zeros(N_BASE), self._tau_hold]))

    # ------------------------------------------------------------------ measurement
    def coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """Exudyn coordinates and velocities (14 each) of the current state."""
        mbs = self.mbs
        return (
            mbs.GetNodeOutput(self.nKT, exu.OutputVariableType.Coordinates),
            mbs.GetNodeOutput(self.nKT, exu.OutputVariableType.Coordinates_t),
        )

    def trunk_rotation(self, q: Optional[np.ndarray] = None) -> np.ndarray:
        """Trunk rotation matrix (trunk to world, 3 x 3) for Exudyn coordinates q (default: current)."""
        if q is None:
            q = self.coordinates()[0]
        return _rot_zyx(q[3], q[4], q[5])

    def joint_torques(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """N m, contract-sign joint torques (8) the model applies at Exudyn state (q, qd)."""
        p = self.params
        if self.mode == "torque":
            tau = self._tau_hold
        else:
            tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - qd[N_BASE:])
            if p.servo != "builtin":
                tau = np.clip(tau, -p.torque_limit, p.torque_limit)
        return JOINT_SIGN * tau

    def measure(self) -> Measurement:
        """Read the current state (see Measurement; contract conventions, SI units)."""
        p = self.params
        q, qd = self.coordinates()
        R = _rot_zyx(q[3], q[4], q[5])
        pos = q[:3]
        hips, knees, tips, cth, csh, cen = self._leg_points_local(q[N_BASE:])
        cog_local = (p.thigh_mass * cth.sum(0) + p.shank_mass * csh.sum(0)) / p.total_mass
        cog = pos + R @ cog_local
        feet = pos + tips @ R.T
        fvec = np.array([self.mbs.GetObjectOutput(oc, exu.OutputVariableType.Force) for oc in self.foot_contacts])
        return Measurement(
            time=self.time,
            trunk_position=pos.copy(),
            roll=float(q[5]),
            pitch=float(-q[4]),
            yaw=float(q[3]),
            trunk_velocity=qd[:3].copy(),
            q=JOINT_SIGN * q[N_BASE:],
            qd=JOINT_SIGN * qd[N_BASE:],
            tau=self.joint_torques(q, qd),
            cog=cog,
            feet=feet,
            foot_forces=fvec[:, 2].copy(),
            foot_contact_forces=fvec,
            wall_force=self.wall_force.copy(),
            wall_penetration=self.wall_penetration,
        )

    def _update_wall_contact(self) -> None:
        """Evaluate the trunk/wall penalty contact at the current state and apply it to the
        trunk (force and torque loads on a trunk-centre marker) for the coming solver step."""
        q, qd = self.coordinates()
        pos = q[:3]
        active = [wc for wc in self._wall_contacts if wc.near(pos)]
        F = np.zeros(3)
        T = np.zeros(3)
        pen = 0.0
        if active:
            R = _rot_zyx(q[3], q[4], q[5])
            w = _omega_world(q, qd)
            for wc in active:
                f, t, pn = wc.forces(pos, R, qd[:3], w)
                F += f
                T += t
                pen = max(pen, pn)
        touching = bool(np.any(F) or np.any(T))
        if touching or self._wall_applied:
            self.mbs.SetLoadParameter(self._wall_load_f, "loadVector", list(F))
            self.mbs.SetLoadParameter(self._wall_load_t, "loadVector", list(T))
            self._wall_applied = touching
        if touching:
            self.stats["wall_contact_steps"] += 1
            self.stats["max_wall_penetration"] = max(self.stats["max_wall_penetration"], pen)
        self.wall_force = F
        self.wall_penetration = pen

    def reset_state(
        self,
        trunk_position: Optional[Sequence[float]] = None,
        rpy: Optional[Sequence[float]] = None,
        q: Optional[Sequence[float]] = None,
        qd: Optional[Sequence[float]] = None,
        trunk_velocity: Optional[Sequence[float]] = None,
        time: Optional[float] = None,
    ) -> None:
        """Overwrite the state before the next run (contract conventions; None keeps the value).

        Args:
            trunk_position: m, trunk centre (3).
            rpy: rad, (roll, pitch nose-up positive, yaw).
            q: rad, joint angles (8); qd: rad/s, joint velocities (8).
            trunk_velocity: m/s (3); the angular velocity is set to zero when rpy is given.
            time: s, model time of the state.
        """
        mbs = self.mbs
        x, v = (np.array(a, dtype=float) for a in self.coordinates())
        if trunk_position is not None:
            x[:3] = trunk_position
        if rpy is not None:
            x[3], x[4], x[5] = rpy[2], -rpy[1], rpy[0]
            v[3:6] = 0.0
        if q is not None:
            x[N_BASE:] = JOINT_SIGN * np.asarray(q, dtype=float)
        if qd is not None:
            v[N_BASE:] = JOINT_SIGN * np.asarray(qd, dtype=float)
        if trunk_velocity is not None:
            v[:3] = trunk_velocity
        if time is not None:
            self.time = float(time)
        mbs.SetNodeParameter(self.nKT, "initialCoordinates", list(x))
        mbs.SetNodeParameter(self.nKT, "initialCoordinates_t", list(v))
        R = _rot_zyx(x[3], x[4], x[5])
        cen = self._leg_points_local(x[N_BASE:])[5]
        gaps = x[2] + cen @ R[2] - self.params.foot_radius
        for nd, g in zip(self.foot_data, gaps):
            mbs.SetNodeParameter(nd, "initialCoordinates", [float(g), 0.0, 0.0, 0.0])
        mbs.Assemble()

    def clearance(self, wall: Optional[Wall] = None) -> Clearance:
        """Trunk clearance to ``wall`` (default: the first obstacle) at the current state, m."""
        w = wall or self.walls[0]
        q = self.coordinates()[0]
        return trunk_clearance(w, q[:3], self.trunk_rotation(q), self.params)

    # ------------------------------------------------------------------ simulation
    def simulation_settings(self, t_end: float) -> "exu.SimulationSettings":
        """Solver settings for a run from the current time to t_end (s)."""
        p = self.params
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.startTime = self.time
        ti.endTime = t_end
        n = max(1, int(round((t_end - self.time) / p.step_size)))
        ti.numberOfSteps = n
        ti.adaptiveStep = True
        ti.minimumStepSize = p.min_step_size
        ti.verboseMode = 0
        ti.newton.relativeTolerance = p.relative_tolerance
        ti.newton.absoluteTolerance = p.absolute_tolerance
        ti.generalizedAlpha.spectralRadius = p.spectral_radius
        ti.discontinuous.useRecommendedStepSize = False
        s.solution.file.write = False
        s.solution.sensors.writePeriod = 1e9
        s.show.computationTime = False
        s.show.statistics = False
        return s

    def run(
        self,
        t_end: float,
        on_communication_point: Optional[Callable[["QuadrupedModel", float], Optional[bool]]] = None,
        h_comm: float = 1e-3,
        settings: Optional["exu.SimulationSettings"] = None,
    ) -> bool:
        """Simulate from the current time to ``t_end`` (s) in one ``exu.SolveDynamic``.

        ``on_communication_point(model, t)`` is called at t = k * h_comm (and at the start
        time) with the state of time t: it may call measure(), set_position_targets() or
        set_joint_torques(); the commands hold until the next communication point. It is
        not called for solver steps off the grid (steps after rejected adaptive steps).
        Returning False stops the run (after the current solver step, so the model time
        ends one step later). Solver steps are shortened so that none jumps over a grid
        point (module docstring, "Communication grid"); grid points are matched with a
        tolerance of 1e-6 h_comm. ``stats`` counts callbacks, pre-step calls, shortened
        steps and (as a guard, expected 0) late grid points.

        Args:
            t_end: s, end time (absolute, the model time continues across runs).
            on_communication_point: callback, or None (commands stay).
            h_comm: s, communication step (a multiple of params.step_size is best).
            settings: optional exu.SimulationSettings overriding simulation_settings().
        Returns:
            True if the run reached t_end, False if stopped by the callback.
        """
        mbs = self.mbs
        tol = 1e-6 * h_comm
        state = {"k_next": int(math.ceil(self.time / h_comm - 1e-6)), "stopped": False, "restore": None, "t0": -1.0, "it": None}
        stats = self.stats
        start_of_step = exu.ConfigurationType.StartOfStep
        current = exu.ConfigurationType.Current

        def pre_step(mbs_, t_step_end):
            stats["prestep_calls"] += 1
            t0 = mbs_.systemData.GetTime(start_of_step)
            h = t_step_end - t0
            # --- keep the communication grid: no solver step may jump over a grid point.
            # The step size of this step is shortened to end on the next grid point; the
            # solver's step size before shortening is restored for the following step.
            if state["restore"] is not None and t0 > state["t0"] + tol:
                h = max(h, state["restore"])
            state["restore"] = None
            g = (math.floor((t0 + tol) / h_comm) + 1) * h_comm
            h_new = h
            if t0 + h > g - tol:
                h_new = g - t0
                if t0 + h > g + tol:
                    state["restore"] = h
            if h_new != t_step_end - t0:
                it = state["it"]
                if it is None:
                    it = state["it"] = mbs_.sys["dynamicSolver"].it
                it.currentStepSize = h_new
                it.currentTime = t0 + h_new
                mbs_.systemData.SetTime(t0 + h_new, current)
                stats["snapped_steps"] += 1
            state["t0"] = t0
            if self._wall_contacts:
                self._update_wall_contact()
            # --- communication point?
            k = state["k_next"]
            tk = k * h_comm
            self.time = t0
            if t0 < tk - tol:
                return True
            if t0 > tk + tol:  # cannot happen with the snapping above; kept as a guard
                stats["late_points"] += 1
                stats["max_lateness"] = max(stats["max_lateness"], t0 - tk)
            else:
                self.time = tk
            state["k_next"] = int(math.floor((t0 + tol) / h_comm)) + 1
            if on_communication_point is None:
                return True
            stats["callbacks"] += 1
            if on_communication_point(self, tk) is False:
                state["stopped"] = True
                return False
            return True

        mbs.SetPreStepUserFunction(pre_step)
        s = settings or self.simulation_settings(t_end)
        try:
            exu.SolveDynamic(mbs, s, solverType=exu.DynamicSolverType.GeneralizedAlpha, updateInitialValues=True)
        finally:
            mbs.SetPreStepUserFunction(0)
        self.time = mbs.systemData.GetTime(exu.ConfigurationType.Current)
        return not state["stopped"]
