"""Exudyn multibody model of the paper's quadruped robot (Wu, Shao, Wang, sec. IV).

The model is the Exudyn counterpart of the paper's MSC.Adams robot: it builds
the robot (:mod:`cosim.plant.robot`) and, if given, walls (:mod:`cosim.plant.obstacle`)
into its own Exudyn ``SystemContainer`` (no global state), takes actuation,
measures the state, and solves over a time span. It does not own a loop: the
caller (:mod:`cosim.coupling.master`, a test, a notebook) steps it through
:meth:`QuadrupedModel.solve` and a hook called before every solver step.

Conventions (the project's DESIGN.md)
-------------------------------------
* World frame x forward, y left, z up, gravity -z, ground plane z = 0. SI units,
  angles in radians.
* Every 8-vector (angles, velocities, commands, torques) is in the contract's
  joint order (:data:`cosim.fmi.contract.JOINT_NAMES`) and sign; the generalized
  coordinates and their signs are those of :mod:`cosim.plant.robot`.
* The tree: ``ObjectKinematicTree`` on a ``NodeGenericODE2`` whose coordinates
  are the robot's generalized coordinates; link ``k`` moves with coordinate
  ``k``: links 0-4 of the floating base are massless (``PrismaticX, PrismaticY,
  PrismaticZ, RevoluteZ, RevoluteY, RevoluteX``), :data:`TRUNK_LINK` is the
  trunk, then :func:`thigh_link` and :func:`shank_link` per leg (``RevoluteY``).

Contact
-------
* Foot/ground: Exudyn's ``ObjectContactSphereTriangle`` law for each foot sphere
  on the ground plane; linear penalty model k = 1e5 N/m, d = 2e3 N s/m, dynamic
  friction 0.8, friction proportional (regularisation) zone 0.01 m/s. Solved
  (``foot_contact_solver``) by default as one ``ObjectGenericODE2`` on the tree's
  node, the law expanded at every solver step and the step solved again where
  Exudyn's contact would iterate (:mod:`cosim.plant.foot_contact`, the native
  ``contact/`` crate; 2.4x faster walks, the same walks within the path
  sensitivity of Exudyn's own settings, docs/model.md); with ``"exudyn"``
  one ``ObjectContactSphereTriangle`` per foot against one large ground triangle
  (``includeEdges=0``), its data coordinates starting with the true initial gap
  (a zero gap made the first step fail four times).
* Robot/wall (``wall_contact=True``): :class:`cosim.plant.wall_contact.WallContact`,
  the trunk box and the legs (capsules of spheres) against the wall's boxes,
  evaluated at every solver step start and applied as the tree's generalized
  forces (:func:`cosim.plant.wall_contact.generalized_forces`, added to its joint
  force vector only on steps with contact), held over the step; while a body
  touches, solver steps are at most
  ``wall_contact_step`` (0.25 ms) long, which lets the contact be stiff
  (1e5 N/m per point) and stable.

Servo and actuation
-------------------
* Position mode (:meth:`QuadrupedModel.set_position_targets`): a PD servo with a
  torque limit, ``tau = clip(kp (q_cmd - q) + kd (qd_cmd - qd), -L, L)``,
  evaluated implicitly (inside Newton), so the saturation is exact and the servo
  is as stable as Exudyn's built-in PD. Three implementations (``servo``):

  - ``'limited'`` (default): Exudyn's built-in ``jointPControlVector``/
    ``jointDControlVector`` PD (C++), plus, only for a solver step that starts
    with some joint's PD torque within ``servo_limit_margin`` (150 N m) of the
    limit, a ``forceUserFunction`` adding ``clip(tau) - tau`` at every
    evaluation of that step. A step run without it that ends beyond the limit is
    counted (``servo_limit_misses``; 0 in the walks). In the 8 s walk 6 % of the
    steps run with the correction; same results as ``'python'`` to 1e-6 m.
  - ``'python'``: the same servo as a Python ``forceUserFunction`` at every
    evaluation of every step (the servo before issue 11; a third of the walk's
    computing).
  - ``'builtin'``: Exudyn's PD without limit (torques above the limit: 430 N m
    seen in the test walk).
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
  inertia about 0.06 kg m^2, so kd < ~50 N m s/rad at 1 ms). The joints' own
  viscous damping ``joint_damping`` (80 N m s/rad, the part of the drive's
  damping that the position servo's kd contains and a held PD cannot give) acts
  implicitly, inside the solver: without it the FMU's PD (kp 5000, kd 40) at
  a hip amplitude of 0.128 rad hopped on 1-5 kN foot impacts and walked
  backwards at 2-3.5x its speed (any FMU kd of 80-100 did too; docs/model.md).
* Standing in the equilibrium start (:func:`cosim.plant.robot.equilibrium_coordinates`),
  the COG moves by 0.012 mm in 5 s, from t = 0 (no settling period excluded).

Solver
------
Generalized-alpha (``exu.SolveDynamic``, spectral radius 0.8) with maximum step
h = 1 ms, ``discontinuous.useRecommendedStepSize=False``,
``newton.relativeTolerance=1e-3``, adaptive step on, Exudyn's modified Newton
(its default: the Jacobian is kept over steps while Newton contracts; about 3.4
iterations and 0.15 Jacobians per step in the walk). The relative tolerance is
against the step's initial residual (zero accelerations: forces of the order of
the robot's weight). It was 1e-6 (6.4 iterations) until issue 11 measured what
it buys: over 3 s of the walk's commands, 1e-3 and 1e-9 end 0.1 mm apart, while
the 1 ms step and a 0.25 ms one end 1.4-2 mm apart (the step's own error; 0.5 ms
against 1 ms: 0.2 mm at 1.5 s, and the tolerance 4 % of that, a test). Most
Jacobians come at a foot's friction changing between sticking and sliding. Additionally
``newton.absoluteTolerance=1e-6`` (the default 1e-10 cannot be met near rest:
Newton fails at relative errors ~1e-6 and the step is reduced to the minimum).
The span of a solve is divided into whole steps of at least h (a largest step a
hair below a 1 ms grid made every grid interval two solver steps, one of them
tiny, with a Jacobian for nearly every step). ``sys.exudynFast = True`` is set
before the first ``import exudyn`` (the fast build); if exudyn was imported
before this module, whatever build was loaded is used. One ``SolveDynamic`` with
a pre-step hook is the cheapest way to step the model from outside (a solver
call per communication step forces a new Jacobian each time);
:class:`SolverStep` lets the hook shorten a step, which is how
:class:`cosim.coupling.master.CommunicationGrid` keeps the adaptive steps on its grid.

Cost (issue 11)
---------------
The state is read once per solver step (:meth:`QuadrupedModel.coordinates`
returns it during the hook) and the measurement's leg points come from
:class:`cosim.plant.robot.LegKinematics` in scalar floats. With Exudyn's contacts
(``foot_contact_solver="exudyn"``) most of the solver's own time is the four foot
contacts' marker Jacobians (the tree's transformations at every Newton
iteration, loaded or not; the reason for the linearized default): a foot's contact is switched off
(``activeConnector``) for a step that starts with its sphere more than
``foot_contact_margin`` (5 mm) above the ground, exact while no foot falls 5 mm
in 1 ms (a step that ends with a switched-off foot in the ground is counted,
``foot_contact_misses``). Exudyn's symbolic user functions
(``exudyn.symbolic``) were tried for the servo: in 1.13.6 indexing a symbolic
vector while recording crashed the process (heap corruption), so they are not
used.

Notes on Exudyn 1.13.6
----------------------
* ``ObjectKinematicTree.linkForces`` did not act as documented (a force on the
  trunk link moved the robot the opposite way and rotated it); loads on a
  ``MarkerKinematicTreeRigid`` behave correctly, but each costs its marker's
  Jacobian at every Newton iteration, loaded or not: the wall contact uses the
  joint force vector instead.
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
import numpy as np  # noqa: E402
from exudyn import itemInterface as eii  # noqa: E402

from ..fmi.contract import JOINT_NAMES, LEGS, contract_foot_offset  # noqa: E402
from .foot_contact import LinearizedFootContact, check_foot_contact  # noqa: E402
from .obstacle import Clearance, Wall, default_wall, trunk_clearance  # noqa: E402
from .robot import (  # noqa: E402
    HIP,
    JOINT_SIGN,
    JOINTS_PER_LEG,
    KNEE,
    N_BASE,
    N_COORD,
    N_JOINTS,
    N_LEGS,
    PITCH_DOWN,
    ROLL,
    YAW,
    LegKinematics,
    RobotParams,
    equilibrium_coordinates,
    foot_centre_local,
    initial_joint_angles,
    leg_points,
    rot_zyx,
    trunk_rotation,
)
from .wall_contact import BODIES, N_BODIES, WallContact, WallLoads, generalized_forces  # noqa: E402

__all__ = [
    "TRUNK_LINK",
    "thigh_link",
    "shank_link",
    "Measurement",
    "SolverStep",
    "SolverError",
    "QuadrupedModel",
    # defined elsewhere, kept importable from here
    "LEGS",
    "JOINT_NAMES",
    "JOINT_SIGN",
    "RobotParams",
    "Wall",
    "Clearance",
    "trunk_clearance",
    "default_wall",
    "contract_foot_offset",
]

_NO_FORCE = np.zeros(3)

#: what ``exu.SolveDynamic`` raises when its solver gives up on a step (the build's own class)
SolverError = exu.SolverError

#: RobotParams.servo values (module docstring, "Servo and actuation")
SERVOS = ("limited", "python", "builtin")

#: the trunk's link: the last link of the floating base (its roll joint)
TRUNK_LINK = N_BASE - 1


def thigh_link(leg: int) -> int:
    """The tree link of leg ``leg``'s thigh (index into LEGS), moved by its hip joint."""
    return N_BASE + JOINTS_PER_LEG * leg + HIP


def shank_link(leg: int) -> int:
    """The tree link of leg ``leg``'s shank, moved by its knee joint."""
    return N_BASE + JOINTS_PER_LEG * leg + KNEE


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
        wall_force: N, total wall contact force on the robot, trunk and legs (3; zeros without a wall)
        wall_penetration: m, largest robot/wall penetration (0 = no contact)
        foot_centres: m, foot-sphere centres in the world (4 x 3, LEGS order); the flat-ground
            contact point is the centre minus foot_radius along world z
        shank_pitch: rad, each shank's absolute pitch in the world (4): its rotation about
            world +y from pointing straight down, positive when the foot swings back (-x)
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
    foot_centres: np.ndarray
    shank_pitch: np.ndarray


class SolverStep:
    """The solver step about to be taken, as a pre-step hook sees it.

    ``start`` and ``end`` (s) are the step's times as the adaptive step control
    chose them; :meth:`resize` shortens (or lengthens) the step.
    """

    __slots__ = ("start", "end", "_mbs", "_it")

    def __init__(self, mbs):
        self.start = 0.0
        self.end = 0.0
        self._mbs = mbs
        self._it = None  # the solver's iteration data, fetched at the first resize

    def resize(self, size: float) -> None:
        """Makes this step ``size`` s long (ending at start + size); the solver's
        step size control continues from it."""
        it = self._it
        if it is None:
            it = self._it = self._mbs.sys["dynamicSolver"].it
        it.currentStepSize = size
        it.currentTime = self.start + size
        self._mbs.systemData.SetTime(self.start + size, exu.ConfigurationType.Current)
        self.end = self.start + size


class QuadrupedModel:
    """The quadruped as one Exudyn ``ObjectKinematicTree`` on a floating base.

    Typical use (the master does this on its communication grid)::

        model = QuadrupedModel(RobotParams())
        def before_step(step):
            m = model.measure()
            model.set_position_targets(q_cmd, qd_cmd)
            return abs(m.pitch) < 0.5        # False stops the run
        model.solve(5.0, before_step)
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
        self._legs = LegKinematics(self.params)
        p = self.params
        #: m, trunk centre to a corner
        self._trunk_reach = 0.5 * math.sqrt(p.trunk_length**2 + p.trunk_width**2 + p.trunk_height**2)
        self.time = 0.0  # s, time of the current state
        self.mode = "position"
        self._offsets = np.zeros((2, N_COORD))  # Exudyn's PD offsets: position and velocity targets
        self._q_cmd = self._offsets[0, N_BASE:]  # tree signs (a view)
        self._qd_cmd = self._offsets[1, N_BASE:]
        self._q_cmd[:] = JOINT_SIGN * self.initial_joint_angles()
        self._tau_hold = np.zeros(N_JOINTS)  # tree signs (torque mode)
        self._held_forces = np.zeros(N_COORD)  # the joint force vector's held torques (tree signs)
        self._wall_q = np.zeros(N_COORD)  # the wall contact's generalized forces of this step
        self._f = np.zeros(N_COORD)
        self._wall_applied = False  # the joint force vector holds wall forces from the last step
        self.wall_force = np.zeros(3)  # N, total robot/wall contact force applied in the current step
        self.wall_penetration = 0.0  # m, largest robot/wall penetration in the current step
        self.wall_contact_steps = 0  # solver steps with any robot/wall contact
        self.max_wall_penetration = 0.0  # m, over all steps and bodies
        #: solver steps with wall contact per body (cosim.plant.wall_contact.BODIES)
        self.wall_contact_body_steps = dict.fromkeys(BODIES, 0)
        #: m, largest penetration per body over all steps
        self.max_wall_body_penetration = dict.fromkeys(BODIES, 0.0)
        self._correcting = False  # servo='limited': the limit correction is on for this step
        self._step_state = None  # (q, qd, LegKinematics.world) during a pre-step hook
        self._foot_on = [True] * N_LEGS  # foot/ground contacts switched on (foot_contact_margin)
        self.foot_contact_off_steps = 0  #: foot-steps run with the foot's ground contact off
        self.foot_contact_misses = 0  #: steps that ended with a switched-off foot in the ground
        self.servo_corrected_steps = 0  #: servo='limited': solver steps run with the limit correction
        self.servo_limit_misses = 0  #: servo='limited': steps run without it that ended beyond the limit
        self._build()

    def initial_joint_angles(self) -> np.ndarray:
        """rad, the contract initial posture (8): hip = pi/6, knee = pi/3 per leg."""
        return initial_joint_angles(self.params)

    # ------------------------------------------------------------------ build
    def _build(self) -> None:
        p = self.params
        mbs = self.mbs
        jt = exu.JointType
        joint_types = [jt.PrismaticX, jt.PrismaticY, jt.PrismaticZ, jt.RevoluteZ, jt.RevoluteY, jt.RevoluteX]
        parents = [-1] + list(range(TRUNK_LINK))  # the base is a chain ending in the trunk
        offsets = [[0.0, 0.0, 0.0]] * N_BASE
        masses = [0.0] * TRUNK_LINK + [p.trunk_mass]
        coms = [[0.0, 0.0, 0.0]] * N_BASE
        L, B, H = p.trunk_length, p.trunk_width, p.trunk_height
        m = p.trunk_mass
        trunk_inertia = np.diag([m * (B**2 + H**2), m * (L**2 + H**2), m * (L**2 + B**2)]) / 12
        inertias = [np.zeros((3, 3))] * TRUNK_LINK + [trunk_inertia]

        def rod(mass: float, length: float) -> np.ndarray:
            r = p.link_radius
            it = mass * (length**2 / 12 + r**2 / 4)
            return np.diag([it, it, mass * r**2 / 2])

        hips = leg_points(p, np.zeros(N_JOINTS)).hips
        for i in range(N_LEGS):  # links in coordinate order: thigh_link(i), shank_link(i)
            joint_types += [jt.RevoluteY, jt.RevoluteY]
            parents += [TRUNK_LINK, thigh_link(i)]
            offsets += [list(hips[i]), [0.0, 0.0, -p.thigh_length]]
            masses += [p.thigh_mass, p.shank_mass]
            coms += [[0.0, 0.0, -p.thigh_length / 2], [0.0, 0.0, -p.shank_length / 2]]
            inertias += [rod(p.thigh_mass, p.thigh_length), rod(p.shank_mass, p.shank_length)]

        q0 = equilibrium_coordinates(p)
        self.q0 = q0
        self.nKT = mbs.AddNode(
            eii.NodeGenericODE2(
                referenceCoordinates=[0.0] * N_COORD,
                initialCoordinates=list(q0),
                initialCoordinates_t=[0.0] * N_COORD,
                numberOfODE2Coordinates=N_COORD,
            )
        )
        if p.servo not in SERVOS:
            raise ValueError(f"servo must be one of {', '.join(SERVOS)}, not {p.servo!r}")
        builtin_pd = p.servo != "python"  # Exudyn's PD ('limited': with the limit correction)
        pvec = np.zeros(N_COORD)
        dvec = np.zeros(N_COORD)
        if builtin_pd:
            pvec[N_BASE:] = p.kp
            dvec[N_BASE:] = p.kd
        self.oKT = mbs.AddObject(
            eii.ObjectKinematicTree(
                nodeNumber=self.nKT,
                jointTypes=joint_types,
                linkParents=parents,
                jointTransformations=exu.Matrix3DList([np.eye(3)] * N_COORD),
                jointOffsets=exu.Vector3DList(offsets),
                linkInertiasCOM=exu.Matrix3DList(inertias),
                linkCOMs=exu.Vector3DList(coms),
                linkMasses=masses,
                gravity=[0.0, 0.0, -p.gravity],
                jointForceVector=[0.0] * N_COORD,
                jointPositionOffsetVector=list(np.concatenate([np.zeros(N_BASE), self._q_cmd])),
                jointVelocityOffsetVector=[0.0] * N_COORD,
                jointPControlVector=list(pvec),
                jointDControlVector=list(dvec),
                forceUserFunction=0 if builtin_pd else self._force_user_function,
                visualization=eii.VObjectKinematicTree(graphicsDataList=self._link_graphics()),
            )
        )
        self._add_feet(q0)
        # verification markers (not used by the simulation): hip joints and shank tips
        self.hip_markers = [self._link_marker(thigh_link(i), [0.0, 0.0, 0.0]) for i in range(N_LEGS)]
        self.tip_markers = [self._link_marker(shank_link(i), [0.0, 0.0, -p.shank_length]) for i in range(N_LEGS)]
        self._wall_contacts: list[WallContact] = []
        for w in self.walls:
            self._add_wall(w)
        mbs.Assemble()

    def _link_marker(self, link: int, local_position) -> int:
        return self.mbs.AddMarker(
            eii.MarkerKinematicTreeRigid(objectNumber=self.oKT, linkNumber=link, localPosition=list(local_position))
        )

    def _add_feet(self, q0: np.ndarray) -> None:
        """Ground and one sphere/triangle contact per foot, starting with the gap of state q0."""
        p = self.params
        mbs = self.mbs
        self.oGround = mbs.AddObject(eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
        self.mGround = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=self.oGround, localPosition=[0.0, 0.0, 0.0]))
        big = 100.0
        ground_tri = exu.Vector3DList([[-big, -big, 0.0], [3 * big, -big, 0.0], [-big, 3 * big, 0.0]])
        fc = foot_centre_local(p)
        # initial gap per foot (data[0] of the contact; a consistent value avoids a failing first step)
        cen = leg_points(p, q0[N_BASE:]).foot_centres
        gaps0 = q0[2] + cen[:, 2] - p.foot_radius
        self.foot_markers = []
        self.foot_contacts = []
        self.foot_data = []
        check_foot_contact(p)
        linearized = p.foot_contact_solver == "linearized"
        self._linear_feet = LinearizedFootContact(mbs, self.nKT, p) if linearized else None
        for i in range(N_LEGS):
            mk = self._link_marker(shank_link(i), fc)
            self.foot_markers.append(mk)
            if linearized:
                continue
            nd = mbs.AddNode(
                eii.NodeGenericData(initialCoordinates=[float(gaps0[i]), 0.0, 0.0, 0.0], numberOfDataCoordinates=4)
            )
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
                    impactModel=p.contact_impact_model,
                    restitutionCoefficient=p.contact_restitution,
                    minimumImpactVelocity=p.contact_min_impact_velocity,
                    visualization=eii.VObjectContactSphereTriangle(show=False),
                )
            )
            self.foot_data.append(nd)
            self.foot_contacts.append(oc)

    def _link_graphics(self) -> list:
        """Graphics per link (trunk box, rods, foot spheres); not needed for simulation."""
        try:
            import exudyn.graphics as graphics
        except Exception:  # pragma: no cover
            return []
        p = self.params
        gl = [[] for _ in range(N_COORD)]
        gl[TRUNK_LINK] = [
            graphics.Brick(size=[p.trunk_length, p.trunk_width, p.trunk_height], color=graphics.color.steelblue)
        ]
        for i in range(N_LEGS):
            gl[thigh_link(i)] = [
                graphics.Cylinder(
                    pAxis=[0, 0, 0], vAxis=[0, 0, -p.thigh_length], radius=p.link_radius, color=graphics.color.orange
                )
            ]
            gl[shank_link(i)] = [
                graphics.Cylinder(
                    pAxis=[0, 0, 0],
                    vAxis=[0, 0, -p.shank_length],
                    radius=0.8 * p.link_radius,
                    color=graphics.color.grey,
                ),
                graphics.Sphere(
                    point=list(foot_centre_local(p)), radius=p.foot_radius, color=graphics.color.red, nTiles=12
                ),
            ]
        return gl

    def _add_wall(self, w: Wall) -> None:
        """Wall graphics (bricks on the ground) and, if enabled, the robot's collision with it."""
        import exudyn.graphics as graphics

        g = [
            graphics.Brick(centerPoint=list((lo + hi) / 2), size=list(hi - lo), color=graphics.color.lightgrey)
            for lo, hi in w.blocks()
        ]
        self.mbs.AddObject(
            eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0], visualization=eii.VObjectGround(graphicsData=g))
        )
        if self.params.wall_contact:
            self._wall_contacts.append(WallContact(w, self.params))

    # ------------------------------------------------------------------ servo and actuation
    def _force_user_function(self, mbs, t, itemNumber, q, q_t):
        """servo='python': generalized joint forces (tree signs, 14), saturated PD or held torques."""
        f = self._f
        if self.mode == "position":
            p = self.params
            tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - q_t[N_BASE:])
            np.clip(tau, -p.torque_limit, p.torque_limit, out=f[N_BASE:])
        else:
            f[N_BASE:] = self._tau_hold - self.params.joint_damping * q_t[N_BASE:]
        return f

    def _limit_correction(self, mbs, t, itemNumber, q, q_t):
        """servo='limited', on a step near the limit: generalized forces (tree signs, 14) that
        turn Exudyn's PD torque into the saturated one, clip(tau) - tau."""
        f = self._f
        p = self.params
        tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - q_t[N_BASE:])
        f[N_BASE:] = tau.clip(-p.torque_limit, p.torque_limit) - tau
        return f

    def _update_foot_contacts(self) -> None:
        """At a solver step start: switches a foot's ground contact off for the step while
        its sphere is more than ``foot_contact_margin`` above the ground, on otherwise (an
        unloaded contact costs as much as a loaded one: marker Jacobians at every Newton
        iteration); counts a miss if a step run with it off ended in the ground."""
        margin = self.params.foot_contact_margin
        radius = self.params.foot_radius
        centres = self._step_state[2][2]
        for leg, on in enumerate(self._foot_on):
            gap = centres[leg][2] - radius
            if not on and gap < 0.0:
                self.foot_contact_misses += 1
            off = gap > margin
            if off == on:
                self.mbs.SetObjectParameter(self.foot_contacts[leg], "activeConnector", not off)
                self._foot_on[leg] = not off
            self.foot_contact_off_steps += off

    def _update_limit_correction(self) -> None:
        """servo='limited', at a solver step start with the step's targets set: switches the
        limit correction on for the step if a joint's PD torque is within
        ``servo_limit_margin`` of the limit, off otherwise; counts a miss if a step run
        without it ended beyond the limit."""
        p = self.params
        q, qd = self.coordinates()
        tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - qd[N_BASE:])
        peak = float(abs(tau).max())
        if not self._correcting and peak > p.torque_limit:
            self.servo_limit_misses += 1
        near = peak > p.torque_limit - p.servo_limit_margin
        if near != self._correcting:
            self.mbs.SetObjectParameter(self.oKT, "forceUserFunction", self._limit_correction if near else 0)
            self._correcting = near
        if near:
            self.servo_corrected_steps += 1

    def set_position_targets(self, q_cmd: Sequence[float], qd_cmd: Optional[Sequence[float]] = None) -> None:
        """Position mode: PD servo toward contract angles q_cmd (rad, 8) and velocities qd_cmd (rad/s, 8).

        The torque is ``clip(kp (q_cmd - q) + kd (qd_cmd - qd), -torque_limit, torque_limit)``
        (servo='limited'); with servo='builtin', Exudyn's PD without limit.
        Holds until the next call.
        """
        # the tree-sign targets are the joint part of Exudyn's offset vectors (base part 0)
        np.multiply(JOINT_SIGN, q_cmd, out=self._q_cmd)
        if qd_cmd is None:
            self._qd_cmd[:] = 0.0
        else:
            np.multiply(JOINT_SIGN, qd_cmd, out=self._qd_cmd)
        builtin_pd = self.params.servo != "python"
        if self.mode != "position":
            self.mode = "position"
            self._tau_hold[:] = 0.0
            if builtin_pd:
                self._set_builtin_gains(True)
                self._held_forces[:] = 0.0
                self._apply_joint_forces()
        if builtin_pd:
            mbs = self.mbs
            mbs.SetObjectParameter(self.oKT, "jointPositionOffsetVector", self._offsets[0])
            mbs.SetObjectParameter(self.oKT, "jointVelocityOffsetVector", self._offsets[1])

    def _set_builtin_gains(self, on: bool) -> None:
        p = self.params
        pv = np.zeros(N_COORD)
        dv = np.zeros(N_COORD)
        if on:
            pv[N_BASE:] = p.kp
            dv[N_BASE:] = p.kd
        else:  # torque mode: the joints' own viscous damping (velocity offsets 0: toward rest)
            dv[N_BASE:] = p.joint_damping
            self.mbs.SetObjectParameter(self.oKT, "jointVelocityOffsetVector", np.zeros(N_COORD))
        self.mbs.SetObjectParameter(self.oKT, "jointPControlVector", pv)
        self.mbs.SetObjectParameter(self.oKT, "jointDControlVector", dv)

    def set_joint_torques(self, tau: Sequence[float]) -> None:
        """Torque mode: contract-sign joint torques (N m, 8), clipped to the torque limit,
        held constant until the next call (no internal PD)."""
        p = self.params
        self._tau_hold = np.clip(JOINT_SIGN * np.asarray(tau, dtype=float), -p.torque_limit, p.torque_limit)
        builtin_pd = p.servo != "python"
        if self.mode != "torque":
            self.mode = "torque"
            if builtin_pd:
                self._set_builtin_gains(False)
            if self._correcting:
                self.mbs.SetObjectParameter(self.oKT, "forceUserFunction", 0)
                self._correcting = False
        if builtin_pd:
            self._held_forces[N_BASE:] = self._tau_hold
            self._apply_joint_forces()

    def _apply_joint_forces(self) -> None:
        """The tree's joint force vector: the held torques (torque mode, Exudyn's PD servos)
        plus the wall contact's generalized forces of this step."""
        self.mbs.SetObjectParameter(self.oKT, "jointForceVector", self._held_forces + self._wall_q)

    # ------------------------------------------------------------------ measurement
    def coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """Generalized coordinates and velocities (14 each, tree signs) of the current state
        (read once per solver step: do not modify them)."""
        if self._step_state is not None:
            return self._step_state[0], self._step_state[1]
        mbs = self.mbs
        return (
            mbs.GetNodeOutput(self.nKT, exu.OutputVariableType.Coordinates),
            mbs.GetNodeOutput(self.nKT, exu.OutputVariableType.Coordinates_t),
        )

    def trunk_rotation(self, q: Optional[np.ndarray] = None) -> np.ndarray:
        """Trunk rotation matrix (trunk to world, 3 x 3) for coordinates q (default: current)."""
        if q is None:
            q = self.coordinates()[0]
        return trunk_rotation(q)

    def joint_torques(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """N m, contract-sign joint torques (8) the model applies at state (q, qd) (tree signs)."""
        p = self.params
        if self.mode == "torque":
            tau = self._tau_hold
        else:
            tau = p.kp * (self._q_cmd - q[N_BASE:]) + p.kd * (self._qd_cmd - qd[N_BASE:])
            if p.servo != "builtin":
                tau = tau.clip(-p.torque_limit, p.torque_limit)
        return JOINT_SIGN * tau

    def measure(self) -> Measurement:
        """Read the current state (see Measurement; contract conventions, SI units)."""
        q, qd = self.coordinates()
        _, tips, centres, cog = self._step_state[2] if self._step_state is not None else self._legs.world(q.tolist())
        if self._linear_feet is not None:
            if self._step_state is None:  # outside a step's hook: the forces of this state
                self._linear_feet.update(q, qd)
            fvec = self._linear_feet.forces.copy()
        else:
            force = exu.OutputVariableType.Force
            # a switched-off contact's foot is above the ground (foot_contact_margin): no force
            mbs = self.mbs
            on = zip(self.foot_contacts, self._foot_on)
            fvec = np.array([mbs.GetObjectOutput(oc, force) if active else _NO_FORCE for oc, active in on])
        return Measurement(
            time=self.time,
            trunk_position=q[:3].copy(),
            roll=float(q[ROLL]),
            pitch=float(-q[PITCH_DOWN]),
            yaw=float(q[YAW]),
            trunk_velocity=qd[:3].copy(),
            q=JOINT_SIGN * q[N_BASE:],
            qd=JOINT_SIGN * qd[N_BASE:],
            tau=self.joint_torques(q, qd),
            cog=np.array(cog),
            feet=np.array(tips),
            foot_forces=fvec[:, 2].copy(),
            foot_contact_forces=fvec,
            wall_force=self.wall_force.copy(),
            wall_penetration=self.wall_penetration,
            foot_centres=np.array(centres),
            # trunk (Exudyn's pitch, nose down) + hip + knee, all about +y in Exudyn's signs
            shank_pitch=q[PITCH_DOWN] + q[N_BASE + HIP :: 2] + q[N_BASE + KNEE :: 2],
        )

    def clearance(self, wall: Optional[Wall] = None) -> Clearance:
        """Trunk clearance to ``wall`` (default: the first obstacle) at the current state, m."""
        w = wall or self.walls[0]
        q = self.coordinates()[0]
        if q[0] + self._trunk_reach < w.x_face or q[0] - self._trunk_reach > w.x_back:
            return Clearance(math.inf, math.inf, math.inf, False)  # trunk_clearance's: no box point in the slab
        return trunk_clearance(w, q[:3], self.trunk_rotation(q), self.params)

    def _update_wall_contact(self) -> bool:
        """Evaluate the robot/wall contact at the current state and apply it (as generalized
        forces in the tree's joint force vector) for the coming solver step; True if a body
        touches."""
        q, qd = self.coordinates()
        loads = [wc.loads(q, qd) for wc in self._wall_contacts if wc.near(q[:3])]
        loads = [x for x in loads if x is not None]
        if loads:
            force = sum(x.force for x in loads)
            torque = sum(x.torque for x in loads)
            pen = np.max([x.penetration for x in loads], axis=0)
        else:
            force = torque = np.zeros((N_BODIES, 3))
            pen = np.zeros(N_BODIES)
        touching = pen > 0.0
        any_touch = bool(touching.any())
        if any_touch or self._wall_applied:
            self._wall_q = (
                generalized_forces(WallLoads(force, torque, pen), q, self.params)
                if any_touch
                else np.zeros(N_COORD)
            )
            self._apply_joint_forces()
        self._wall_applied = any_touch
        if any_touch:
            self.wall_contact_steps += 1
            self.max_wall_penetration = max(self.max_wall_penetration, float(pen.max()))
            for b in np.flatnonzero(touching):
                name = BODIES[b]
                self.wall_contact_body_steps[name] += 1
                self.max_wall_body_penetration[name] = max(self.max_wall_body_penetration[name], float(pen[b]))
        self.wall_force = force.sum(0)
        self.wall_penetration = float(pen.max())
        return any_touch

    def wall_contact_summary(self) -> dict:
        """The robot's wall contacts so far: steps with contact and largest penetration (m),
        in total and per body that touched."""
        return {
            "steps": self.wall_contact_steps,
            "max_penetration_m": self.max_wall_penetration,
            "bodies": {
                b: {"steps": n, "max_penetration_m": self.max_wall_body_penetration[b]}
                for b, n in self.wall_contact_body_steps.items()
                if n
            },
        }

    def reset_state(
        self,
        trunk_position: Optional[Sequence[float]] = None,
        rpy: Optional[Sequence[float]] = None,
        q: Optional[Sequence[float]] = None,
        qd: Optional[Sequence[float]] = None,
        trunk_velocity: Optional[Sequence[float]] = None,
        time: Optional[float] = None,
    ) -> None:
        """Overwrite the state before the next solve (contract conventions; None keeps the value).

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
            x[YAW], x[PITCH_DOWN], x[ROLL] = rpy[2], -rpy[1], rpy[0]
            v[YAW], v[PITCH_DOWN], v[ROLL] = 0.0, 0.0, 0.0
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
        R = rot_zyx(x[YAW], x[PITCH_DOWN], x[ROLL])
        cen = leg_points(self.params, x[N_BASE:]).foot_centres
        gaps = x[2] + cen @ R[2] - self.params.foot_radius
        for nd, g in zip(self.foot_data, gaps):
            mbs.SetNodeParameter(nd, "initialCoordinates", [float(g), 0.0, 0.0, 0.0])
        if self._linear_feet is not None:
            self._linear_feet.reset()
        for leg, on in enumerate(self._foot_on):  # the next step decides from the new state
            if not on:
                mbs.SetObjectParameter(self.foot_contacts[leg], "activeConnector", True)
                self._foot_on[leg] = True
        mbs.Assemble()

    # ------------------------------------------------------------------ simulation
    def simulation_settings(self, t_end: float) -> "exu.SimulationSettings":
        """Solver settings for a solve from the current time to t_end (s)."""
        p = self.params
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.startTime = self.time
        ti.endTime = t_end
        # Exudyn's largest step is the span over numberOfSteps. Whole steps of at least
        # step_size (floor, not round): a largest step a hair below a 1 ms grid would
        # make every grid interval two solver steps, one of them tiny (twice the steps
        # and a Jacobian for nearly every step: the traversal ran 3.6 s/s instead of 1).
        n = max(1, math.floor((t_end - self.time) / p.step_size + 1e-9))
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

    def solve(
        self,
        t_end: float,
        before_step: Optional[Callable[[SolverStep], Optional[bool]]] = None,
        settings: Optional["exu.SimulationSettings"] = None,
    ) -> bool:
        """Simulate from the current time to ``t_end`` (s) in one ``exu.SolveDynamic``.

        ``before_step(step)`` is called before every solver step, also the ones that
        follow a rejected adaptive step, with the state of ``step.start`` (model time
        ``self.time``): it may measure, set the actuation (it holds over the step) and
        resize the step. The wall contact is updated before it. Returning False stops
        the solve after the current solver step.

        Args:
            t_end: s, end time (absolute, the model time continues across solves).
            before_step: the hook, or None.
            settings: optional exu.SimulationSettings overriding simulation_settings().
        Returns:
            True if the solve reached t_end, False if stopped by the hook.
        Raises:
            SolverError: Exudyn's solver gave up on a step (``self.time`` is that step's start).
        """
        mbs = self.mbs
        step = SolverStep(mbs)
        start_of_step = exu.ConfigurationType.StartOfStep
        stopped = False
        limited = self.params.servo == "limited"

        def pre_step(mbs_, t_step_end):
            nonlocal stopped
            t0 = mbs_.systemData.GetTime(start_of_step)
            self.time = t0
            step.start, step.end = t0, t_step_end
            q, qd = self.coordinates()
            self._step_state = (q, qd, self._legs.world(q.tolist()))  # read once per step
            try:
                if self._wall_contacts and self._update_wall_contact():
                    h_contact = self.params.wall_contact_step
                    if t_step_end - t0 > h_contact:
                        step.resize(h_contact)  # a stiff contact held over the step needs a short one
                if self._linear_feet is not None:
                    self._linear_feet.update(q, qd)  # this step's linear contact
                elif self.params.foot_contact_margin > 0:
                    self._update_foot_contacts()
                if before_step is not None and before_step(step) is False:
                    stopped = True
                    return False
                if limited and self.mode == "position":
                    self._update_limit_correction()
                return True
            finally:
                self._step_state = None

        mbs.SetPreStepUserFunction(pre_step)
        s = settings or self.simulation_settings(t_end)
        feet = self._linear_feet
        if feet is not None:  # after each Newton solve: the contact's error, the step solved again above it
            tolerance = s.timeIntegration.discontinuous.iterationTolerance
            node = self.nKT
            coordinates, velocities = exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t

            def post_newton(mbs_, t):
                q, qd = mbs_.GetNodeOutput(node, coordinates), mbs_.GetNodeOutput(node, velocities)
                return [feet.end_step(q, qd, tolerance), -1.0]

            mbs.SetPostNewtonUserFunction(post_newton)
        try:
            exu.SolveDynamic(mbs, s, solverType=exu.DynamicSolverType.GeneralizedAlpha, updateInitialValues=True)
        finally:
            mbs.SetPreStepUserFunction(0)
            if feet is not None:
                mbs.SetPostNewtonUserFunction(0)
        self.time = mbs.systemData.GetTime(exu.ConfigurationType.Current)
        return not stopped
