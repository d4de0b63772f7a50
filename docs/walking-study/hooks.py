"""Prototype command modifications (study only; the real ones belong in the Rust controller).

Each factory ``make(get_fmu, robot)`` returns an ``on_step(t, cmd, rate, tau)`` hook for
cosim.master.run_cosim that changes ``cmd``/``rate`` in place before they reach the servos.
Joint order: LF.hip, LF.knee, RF.hip, RF.knee, LH.hip, LH.knee, RH.hip, RH.knee (contract signs).
"""
from __future__ import annotations

import math

import numpy as np

LEGS = ("LF", "RF", "LH", "RH")


def fk(h, k, l1, l2):
    """Shank tip relative to the hip (x forward, z up) for contract hip h and knee k."""
    return l1 * np.sin(h) + l2 * np.sin(h - k), -l1 * np.cos(h) - l2 * np.cos(h - k)


def ik(x, z, l1, l2):
    """Contract (hip, knee) putting the shank tip at (x, z) relative to the hip (knee > 0)."""
    L2 = x * x + z * z
    c = np.clip((L2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
    k = np.arccos(c)
    gamma = np.arctan2(l2 * np.sin(k), l1 + l2 * np.cos(k))  # angle of the hip-foot line behind the thigh
    phi = np.arctan2(x, -z)  # hip-foot line from the downward vertical, + forward
    return phi + gamma, k


class _FmuReader:
    def __init__(self, fmu):
        v = fmu.variables
        names = [f"{leg}.{j}.medium" for leg in LEGS for j in ("hip", "knee")] + ["compensationPitch"]
        self.vr = [v[n].value_reference for n in names]
        self.fmu = fmu

    def read(self):
        out = np.asarray(self.fmu.slave.getReal(self.vr))
        return out[0:8:2], out[1:8:2], out[8]  # hip medium (4), knee medium (4), compensation pitch


def stance_height_compensation(gain: float = 1.0):
    """Keeps the foot's baseline path (the knee at its medium value) at the height of mid-stance
    by the leg's inverse kinematics: for the hip oscillation's foot x, the leg is lengthened so
    that the foot stays at z0 = the foot height of the medium posture (in the frame the bias
    compensation levels). Applied as a (hip, knee) offset in stance and in swing alike (the
    swing flexion rides on top), so the commands stay continuous at the switches. ``gain``
    scales the offset (1 = exact)."""

    def make(get_fmu, robot):
        l1, l2 = robot.thigh_length, robot.shank_length
        st = {"reader": None, "prev": None, "t": None}

        def on_step(t, cmd, rate, tau):
            if st["reader"] is None:
                st["reader"] = _FmuReader(get_fmu())
            hm, km, pc = st["reader"].read()
            h = cmd[0::2] + pc  # hip angle in the levelled frame
            x, _ = fk(h, km, l1, l2)  # the CPG's foot x with the knee at its medium value
            _, z0 = fk(hm, km, l1, l2)  # mid-stance height
            hn, kn = ik(x, z0, l1, l2)
            d = np.empty(8)
            d[0::2] = gain * (hn - h)
            d[1::2] = gain * (kn - km)
            cmd += d
            if st["prev"] is not None:
                rate += (d - st["prev"]) / max(t - st["t"], 1e-9)
            st["prev"], st["t"] = d.copy(), t

        return on_step

    return make


class _OscReader:
    def __init__(self, fmu):
        v = fmu.variables
        names = [f"{leg}.{s}" for s in ("x", "z") for leg in LEGS] + ["omegaStance"]
        self.vr = [v[n].value_reference for n in names]
        self.fmu = fmu

    def read(self):
        out = np.asarray(self.fmu.slave.getReal(self.vr))
        return out[0:4], out[4:8], out[8]


def linear_stance():
    """Replaces the hip's cosine stance sweep by a constant-speed one: with the oscillator's
    phase theta = atan2(z, x) (stance: 0 < theta < pi, uniform at omega_stance for large b),
    the stance hip oscillation r cos(theta) becomes r (1 - 2 theta / pi): every stance foot
    then moves back at the same speed 2 r / T_stance relative to the body (the cosine's
    speed varies from 0 at the extremes to pi/2 times the mean at mid-stance, so three
    stance legs at different phases ask for different body speeds and must slip). The
    swing keeps the cosine."""

    def make(get_fmu, robot):
        st = {"reader": None}

        def on_step(t, cmd, rate, tau):
            if st["reader"] is None:
                st["reader"] = _OscReader(get_fmu())
            x, z, w = st["reader"].read()
            r = np.hypot(x, z)
            th = np.arctan2(z, x)
            s = z > 0
            new = np.where(s, r * (1.0 - 2.0 * np.clip(th, 0.0, math.pi) / math.pi), x)
            new_rate = -2.0 * r * w / math.pi
            cmd[0::2] += new - x
            rate[0::2] = np.where(s, rate[0::2] - (-w * z) + new_rate, rate[0::2])  # dx/dt ~ -w z in stance

        return on_step

    return make


def compose(*factories):
    """Hooks applied in order (the later see the earlier ones' commands)."""

    def make(get_fmu, robot):
        hooks = [f(get_fmu, robot) for f in factories]

        def on_step(t, cmd, rate, tau):
            for h in hooks:
                h(t, cmd, rate, tau)

        return on_step

    return make
