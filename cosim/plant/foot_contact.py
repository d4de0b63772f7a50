"""The four foot/ground contacts linearized at every solver step (issue 11):
``RobotParams.foot_contact_solver = "linearized"``, the default.

Exudyn's ``ObjectContactSphereTriangle`` (``"exudyn"``) evaluates its marker
on the kinematic tree, the whole tree's transformations, at every Newton residual and 28
times more per Jacobian: about 60 % of the walk's solver time. This module applies the
same force law (the linear spring-damper, Hunt–Crossley or Gonthier, regularised Coulomb
friction; Exudyn 1.13's code) through one ``ObjectGenericODE2`` on the tree's node: at
each solver step's start the native library ``foot_contact`` (``contact/``, Rust) expands
the generalized contact force to first order in the step's change of coordinates and
velocities, ``Q ~ Q0 + A dq + B dqd``, which Exudyn integrates implicitly as
``K = -A``, ``D = -B``, ``f = Q0 + K q0 + D qd0``. As in Exudyn's contact, the feet that
touch and their friction mode (viscous within the proportional zone, or sliding) are
those of the step's start. After every Newton solve the model's post-Newton function
(:meth:`LinearizedFootContact.end_step`) measures the step's contact error against the
solver's tolerance: Exudyn's discontinuity error where the modes changed, a sliding foot
that stopped, else the expansion's own error at the step's end; above it the contact is
expanded at that end and the step solved again.

The library is built by ``make native`` (``cargo build --release -p foot-contact``).
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np

from ..fmi.description import REPO_ROOT
from .robot import N_COORD, N_LEGS, RobotParams, foot_centre_local, leg_points

#: RobotParams.foot_contact_solver values
FOOT_CONTACT_SOLVERS = ("exudyn", "linearized")

_SUFFIX = {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")
_PREFIX = "" if sys.platform == "win32" else "lib"
#: the native library (contact/, built by `make native`)
LIBRARY = REPO_ROOT / "target" / "release" / f"{_PREFIX}foot_contact{_SUFFIX}"

_Vec3 = ctypes.c_double * 3


class _Geometry(ctypes.Structure):
    _fields_ = [
        ("hips", _Vec3 * N_LEGS),
        ("thigh_length", ctypes.c_double),
        ("shank_length", ctypes.c_double),
        ("centre_x", ctypes.c_double),
        ("centre_z", ctypes.c_double),
    ]


class _ContactLaw(ctypes.Structure):
    _fields_ = [
        ("stiffness", ctypes.c_double),
        ("damping", ctypes.c_double),
        ("friction", ctypes.c_double),
        ("friction_zone", ctypes.c_double),
        ("radius", ctypes.c_double),
        ("impact_model", ctypes.c_int32),
        ("restitution", ctypes.c_double),
        ("min_impact_velocity", ctypes.c_double),
        ("exponent", ctypes.c_double),
        ("damping_depth", ctypes.c_double),
        ("no_tension", ctypes.c_int32),
    ]


class _FootState(ctypes.Structure):
    _fields_ = [
        ("impact_velocity", ctypes.c_double),
        ("in_contact", ctypes.c_uint8),
        ("regularised", ctypes.c_uint8),
        ("gap", ctypes.c_double),
        ("velocity", _Vec3),
        ("force", _Vec3),
        ("d_gap", _Vec3),
        ("d_velocity", _Vec3 * 3),
    ]


def check_foot_contact(p: RobotParams) -> None:
    """Refuses a foot contact solver or law that the model cannot apply, naming the field and its range
    (the model calls it before it builds either solver)."""
    if p.foot_contact_solver not in FOOT_CONTACT_SOLVERS:
        raise ValueError(
            f"foot_contact_solver must be one of {', '.join(FOOT_CONTACT_SOLVERS)}, not {p.foot_contact_solver!r}"
        )
    if p.contact_impact_model not in (0, 1, 2):
        raise ValueError(f"contact_impact_model must be 0, 1 or 2, not {p.contact_impact_model!r}")
    if not p.contact_exponent >= 1.0:
        raise ValueError(f"contact_exponent must be at least 1 (1 linear, 1.5 Hertz), not {p.contact_exponent!r}")
    if not p.contact_damping_depth >= 0.0:
        raise ValueError(f"contact_damping_depth must be >= 0 m, not {p.contact_damping_depth!r}")
    if p.foot_contact_solver == "exudyn":
        beyond = [name for name, value, exudyns in (
            ("contact_exponent", p.contact_exponent, 1.0),
            ("contact_damping_depth", p.contact_damping_depth, 0.0),
            ("contact_no_tension", bool(p.contact_no_tension), False),
        ) if value != exudyns]
        if beyond:
            raise ValueError(
                f"{', '.join(beyond)} need foot_contact_solver='linearized': Exudyn's ObjectContactSphereTriangle "
                "has a linear spring with constant damping and lets the floor pull (the adhesive contact, "
                "--contact linear, is the one it can solve)"
            )


def describe_foot_contact(p: RobotParams) -> str:
    """One line naming the foot contact's law and whether the floor can pull (for summaries)."""
    spring = (f"k {p.contact_stiffness:.3g} N/m" if p.contact_exponent == 1.0
              else f"k {p.contact_stiffness:.3g} N/m^{p.contact_exponent:g}")
    impact = {0: "", 1: f", Hunt-Crossley e {p.contact_restitution:g}", 2: f", Gonthier e {p.contact_restitution:g}"}
    damping = f"damping {p.contact_damping:g} N s/m" + (
        f" ramped over {p.contact_damping_depth * 1e3:g} mm" if p.contact_damping_depth > 0 else "")
    pulls = "cannot pull" if p.contact_no_tension else "can pull a lifting foot"
    return f"{spring}, {damping}{impact[p.contact_impact_model]}, friction {p.friction:g}; {pulls}"


_ERRORS = {-1: "a null pointer", -2: "a non-finite state", -3: "a panic in the computation"}
_library = None


def native_library() -> Path:
    """The native library's path, loaded: FileNotFoundError saying what to build when it is missing."""
    _load()
    return LIBRARY


def _load() -> ctypes.CDLL:
    global _library
    if _library is None:
        if not LIBRARY.is_file():
            raise FileNotFoundError(
                f"the linearized foot contact needs {LIBRARY}: build it with `make native` "
                "(cargo build --release -p foot-contact)"
            )
        lib = ctypes.CDLL(str(LIBRARY))
        pd = ctypes.POINTER(ctypes.c_double)
        head = [ctypes.POINTER(_Geometry), ctypes.POINTER(_ContactLaw), pd, pd, ctypes.POINTER(_FootState)]
        for name, tail in (("foot_contact_start_step", [pd] * 4), ("foot_contact_linearize", [pd] * 4),
                           ("foot_contact_end_step", [pd])):
            f = getattr(lib, name)
            f.argtypes = head + tail
            f.restype = ctypes.c_int32
        _library = lib
    return _library


class LinearizedFootContact:
    """The feet's contact for one model: :meth:`update` at every solver step start gives the
    step its linear contact (in the ``ObjectGenericODE2`` :attr:`object`) and the feet's
    forces at that state (:attr:`forces`, N, world, 4 x 3, LEGS order); :meth:`end_step`
    after every Newton solve. ``p`` is checked by :func:`check_foot_contact` (the model's)."""

    def __init__(self, mbs, node: int, p: RobotParams):
        import exudyn as exu
        from exudyn import itemInterface as eii

        lib = _load()
        self._start_step, self._linearize, self._end_step = (
            lib.foot_contact_start_step, lib.foot_contact_linearize, lib.foot_contact_end_step)
        self._exu = exu
        self.mbs = mbs
        hips = leg_points(p, np.zeros(2 * N_LEGS)).hips
        centre = foot_centre_local(p)
        self._geometry = _Geometry(
            (_Vec3 * N_LEGS)(*[_Vec3(*h) for h in hips.tolist()]),
            p.thigh_length, p.shank_length, float(centre[0]), float(centre[2]),
        )
        self._law = _ContactLaw(
            p.contact_stiffness, p.contact_damping, p.friction, p.friction_zone, p.foot_radius,
            p.contact_impact_model, p.contact_restitution, p.contact_min_impact_velocity,
            p.contact_exponent, p.contact_damping_depth, int(bool(p.contact_no_tension)),
        )
        self._state = (_FootState * N_LEGS)()
        self._q = np.zeros(N_COORD)
        self._qd = np.zeros(N_COORD)
        self.stiffness = np.zeros((N_COORD, N_COORD))  #: N/m (per coordinate unit), K of the step
        self.damping = np.zeros((N_COORD, N_COORD))  #: D of the step
        self.force_vector = np.zeros(N_COORD)  #: f of the step
        self.forces = np.zeros((N_LEGS, 3))  #: N, each foot's ground force at the step start
        self._q_end = np.zeros(N_COORD)  # a step's end (the solver's iterate)
        self._qd_end = np.zeros(N_COORD)
        self._forces_again = np.zeros((N_LEGS, 3))  # a redo's forces at the step start (not measured)
        self._error = ctypes.c_double(0.0)
        self.redone_steps = 0  #: steps solved again with the modes of their end
        pd = ctypes.POINTER(ctypes.c_double)
        law = [ctypes.byref(self._geometry), ctypes.byref(self._law)]
        matrices = [self.stiffness.ctypes.data_as(pd), self.damping.ctypes.data_as(pd),
                    self.force_vector.ctypes.data_as(pd)]
        start = [self._q.ctypes.data_as(pd), self._qd.ctypes.data_as(pd), self._state]
        self._start_args = law + start + matrices + [self.forces.ctypes.data_as(pd)]
        end = [self._q_end.ctypes.data_as(pd), self._qd_end.ctypes.data_as(pd), self._state]
        self._redo_args = law + end + matrices + [self._forces_again.ctypes.data_as(pd)]
        self._end_args = law + end + [ctypes.byref(self._error)]
        empty = exu.MatrixContainer(np.zeros((N_COORD, N_COORD)))
        self.object = mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=[node], massMatrix=exu.MatrixContainer(), stiffnessMatrix=empty,
            dampingMatrix=empty, forceVector=[0.0] * N_COORD,
            visualization=eii.VObjectGenericODE2(show=False),
        ))

    def update(self, q: np.ndarray, qd: np.ndarray) -> None:
        """The contact of the step starting at (q, qd) (14 each, tree signs)."""
        self._q[:] = q
        self._qd[:] = qd
        self._check(self._start_step(*self._start_args), q)
        self._apply()

    def end_step(self, q: np.ndarray, qd: np.ndarray, tolerance: float) -> float:
        """After a Newton solve ending at (q, qd): the error (N) of the step's contact (Exudyn's
        contact's for a change of modes, else the expansion's against the law at the end;
        ``contact/src/linearization.rs``, ``end_step``); above ``tolerance`` the contact is
        expanded anew at this end with its modes, for the solver to solve the step again
        (Exudyn's discontinuous iteration: a Newton iteration of the contact)."""
        self._q_end[:] = q
        self._qd_end[:] = qd
        self._check(self._end_step(*self._end_args), q)
        error = self._error.value
        if error > tolerance:
            self._check(self._linearize(*self._redo_args), q)
            self._apply()
            self.redone_steps += 1
        return error

    @staticmethod
    def _check(status: int, q: np.ndarray) -> None:
        if status != 0:
            raise FloatingPointError(f"foot contact: {_ERRORS.get(status, status)} at q={q.tolist()}")

    def _apply(self) -> None:
        exu, mbs = self._exu, self.mbs
        mbs.SetObjectParameter(self.object, "stiffnessMatrix", exu.MatrixContainer(self.stiffness))
        mbs.SetObjectParameter(self.object, "dampingMatrix", exu.MatrixContainer(self.damping))
        mbs.SetObjectParameter(self.object, "forceVector", self.force_vector)

    def reset(self) -> None:
        """Forget the feet's contact history (after the state was overwritten)."""
        ctypes.memset(self._state, 0, ctypes.sizeof(self._state))
