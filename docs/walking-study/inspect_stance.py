"""Inspect one run: friction utilisation while loaded, contact-point velocity, leg height
error across the stance (why the feet unload and slide)."""
import sys
import numpy as np
from cosim.records import Record
from cosim import gait

name = sys.argv[1]
r = Record.from_csv(f"study/runs/{name}/record.csv")
t = r.time
sel = t > 3
for leg in gait.LEGS:
    fn = r[f"{leg}.footForce"]
    ft = np.hypot(r[f"{leg}.footForce.x"], r[f"{leg}.footForce.y"])
    ld = (fn > 5) & sel
    st = (r[f"{leg}.stance"] > .5) & sel
    cp = gait.contact_point(r, leg)
    v = np.gradient(cp[:, 0], t)
    util = ft[ld] / fn[ld]
    # phase within the stance: hip command relative to medium
    print(f"{leg}: loaded: friction util mean {util.mean():.2f}, share >0.75: {(util > .75).mean():.2f}; "
          f"|vx| contact mean {np.abs(v[ld]).mean()*1e3:.1f} mm/s; mean Fn loaded {fn[ld].mean():.0f} N; "
          f"tensile min {fn[sel].min():.0f} N")
    # foot height (sphere bottom) vs phase of stance, binned
    z = cp[:, 2]
    runs = gait.intervals(st)
    prof = []
    for a, b in runs[1:-1]:
        ph = np.linspace(0, 1, b - a)
        prof.append(np.interp(np.linspace(0, 1, 11), ph, z[a:b]))
    print("   sphere-bottom height over the stance (mm, 0..100 %):", np.round(np.mean(prof, 0) * 1e3, 1))
    fprof = []
    for a, b in runs[1:-1]:
        ph = np.linspace(0, 1, b - a)
        fprof.append(np.interp(np.linspace(0, 1, 11), ph, fn[a:b]))
    print("   normal force over the stance (N):", np.round(np.mean(fprof, 0)))
    vprof = []
    for a, b in runs[1:-1]:
        ph = np.linspace(0, 1, b - a)
        vprof.append(np.interp(np.linspace(0, 1, 11), ph, v[a:b]))
    print("   contact vx over the stance (mm/s):", np.round(np.mean(vprof, 0) * 1e3))
