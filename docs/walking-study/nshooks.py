"""Leg-length command hooks for the non-sticky-contact study (prototypes of controller features).

One hook ``legs(...)`` moves each leg's foot target by the leg's inverse kinematics, for the
foot x the CPG's hip angle gives with the knee at its medium value (the swing flexion rides on
top: the (hip, knee) offset is applied in stance and swing alike). Terms (z up, hip frame):

* ``ik``: stance-height compensation: the baseline foot path is held at the mid-stance height z0
  (study/hooks.py), i.e. the foot target is (x, z0) instead of (x, fk_z(h, k_medium)).
* ``search``: a stance-phase searching reflex (contact feedback): while the CPG says stance and
  the leg's normal foot force is below ``f_on`` N, the foot target is lowered at ``v_search`` m/s
  (up to ``d_max``); once loaded, the extension is held; in swing it returns to 0 with time
  constant ``tau_release`` s (continuous commands). Sensor: the foot's normal force (a foot load
  cell or the force estimated from joint torques).
* ``bias_gain``: the FMU's bias compensation (hip -= pitch) scaled to hip -= bias_gain * pitch.
* ``posture_ff``: a posture-pitch feed-forward in place of the measured-pitch compensation (use with
  biasCompensation off): every hip -= atan2(z_H - z_F, 2 hip_x), z_F/z_H the mean foot height below
  the front/hind hips for the medium values (eq. 6's outputs): the trunk pitch the posture implies on
  level ground, with no lag and no stride rocking in it.
* ``level``: a vestibular leg-length reflex: the stance legs lengthen on the low side,
  dz_i = k_level (-roll y_i + pitch_gain * pitch x_i) (y_i, x_i the hip's trunk coordinates),
  blended in/out over ``tau_blend`` s at the stance switches (so a swing leg is not pushed into
  the ground), clipped to +-d_level. Sensor: the trunk roll (and pitch) of an IMU.
"""
from __future__ import annotations

import math

import exudyn as exu
import numpy as np

from cosim.model import LEG_SIDES
from study.common import _Capture
from study.hooks import fk, ik as ik_solve


def legs(ik=True, search=False, level=False, v_search=0.15, d_max=0.025, f_on=20.0, tau_release=0.06,
         k_level=1.0, pitch_gain=0.0, d_level=0.03, tau_blend=0.03, bias_gain=1.0, search_early_only=False, posture_ff=False, log=None):
    def make(get_fmu, robot):
        l1, l2 = robot.thigh_length, robot.shank_length
        xs = LEG_SIDES[:, 0] * robot.hip_x
        ys = LEG_SIDES[:, 1] * robot.hip_y
        st = {"init": False, "prev": None, "t": None, "s": np.zeros(4), "w": np.zeros(4)}

        def on_step(t, cmd, rate, tau):
            fmu = get_fmu()
            if not st["init"]:
                v = fmu.variables
                names = [f"{leg}.{j}.medium" for leg in ("LF", "RF", "LH", "RH") for j in ("hip", "knee")] + ["compensationPitch"]
                st["vr"] = [v[n].value_reference for n in names]
                st["init"] = True
            out = np.asarray(fmu.slave.getReal(st["vr"]))
            hm, km, pc = out[0:8:2], out[1:8:2], out[8]
            dt = 1e-3 if st["t"] is None else max(t - st["t"], 1e-9)
            h = cmd[0::2] + pc  # hip angle in the levelled frame
            x, zb = fk(h, km, l1, l2)
            _, z0 = fk(hm, km, l1, l2)
            zt = z0.copy() if ik else zb.copy()
            stance = None
            if search or level:
                stance = fmu.stance()
            if search:
                model = _Capture.model
                f = np.array([model.mbs.GetObjectOutput(oc, exu.OutputVariableType.Force)[2] for oc in model.foot_contacts])
                s = st["s"]
                grow = stance & (f < f_on)
                if search_early_only:  # touch-down search only: the first half of the stance (foot ahead of mid-stance)
                    grow &= (h - hm) > 0
                s = np.where(grow, np.minimum(s + v_search * dt, d_max), s)
                s = np.where(stance, s, s * math.exp(-dt / tau_release))
                st["s"] = s
                zt = zt - s
                if log is not None:
                    log.append((t, *s))
            if level:
                model = _Capture.model
                q = model.coordinates()[0]
                roll, pitch = float(q[5]), float(-q[4])
                a = 1.0 - math.exp(-dt / tau_blend)
                st["w"] = st["w"] + a * (stance.astype(float) - st["w"])
                dz = np.clip(k_level * (-roll * ys + pitch_gain * pitch * xs), -d_level, d_level)
                zt = zt - st["w"] * dz
            hn, kn = ik_solve(x, zt, l1, l2)
            d = np.empty(8)
            d[0::2] = hn - h
            d[1::2] = kn - km
            if posture_ff:  # bias compensation on the pitch the medium values imply (feet on level ground)
                zF, zH = z0[:2].mean(), z0[2:].mean()
                d[0::2] -= math.atan2(zH - zF, 2.0 * robot.hip_x)
            if bias_gain != 1.0:
                d[0::2] += (1.0 - bias_gain) * pc  # bias compensation scaled: cmd = h_cpg - bias_gain * pitch
            cmd += d
            if st["prev"] is not None:
                rate += (d - st["prev"]) / dt
            st["prev"], st["t"] = d.copy(), t

        return on_step

    return make


def centre(delta: float, hip0: float = math.pi / 6) -> dict:
    """FMU start values that turn every hip's medium value forward by ``delta`` rad: the feet's
    centroid moves forward by about L delta (L = 0.632 m) under the body, so that the COG
    (5 cm ahead of the feet's centroid in the paper's posture) sits over the centre of the
    support pattern: delta = (x_COG - mean x_foot) / L."""
    return {f"{leg}.hip.target": hip0 + delta for leg in ("LF", "RF", "LH", "RH")}
