"""Static margin: signed distance (m, + inside) of the COG's ground projection from the support
polygon of the feet the CPG has in stance (foot centres), over t >= 3 s, per swinging leg."""
import sys

import numpy as np

from cosim.records import Record

LEGS = ("LF", "RF", "LH", "RH")


def margin(pts, p):
    """Signed distance of p from the convex polygon of pts (2 or 3+ points; + inside)."""
    n = len(pts)
    if n < 3:
        return np.nan
    c = pts.mean(0)
    ang = np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0])
    pts = pts[np.argsort(ang)]
    d = []
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        e = b - a
        nrm = np.array([-e[1], e[0]]) / np.linalg.norm(e)  # inward for CCW
        d.append(np.dot(p - a, nrm))
    return min(d)


def analyse(path, t0=3.0):
    rec = Record.from_csv(path)
    sel = np.asarray(rec["time"]) >= t0
    cols = {}
    out = {leg: [] for leg in LEGS}

    def col(n):
        if n not in cols:
            cols[n] = np.asarray(rec[n])[sel]
        return cols[n]

    names = ["cog.x", "cog.y"] + [f"{l}.{c}" for l in LEGS for c in ("stance", "footCentre.x", "footCentre.y")]
    rows = [dict(zip(names, vals)) for vals in zip(*[col(n) for n in names])]
    for row in rows:
        st = [bool(row[f"{l}.stance"]) for l in LEGS]
        if sum(st) != 3:
            continue
        sw = LEGS[st.index(False)]
        pts = np.array([[row[f"{l}.footCentre.x"], row[f"{l}.footCentre.y"]] for l, s in zip(LEGS, st) if s])
        out[sw].append(margin(pts, np.array([row["cog.x"], row["cog.y"]])))
    return {k: (np.min(v) if v else np.nan, np.median(v) if v else np.nan) for k, v in out.items()}


if __name__ == "__main__":
    for name in sys.argv[1:]:
        a = analyse(f"study/runs/{name}/record.csv")
        print(name, " ".join(f"{k}: min {1e2*v[0]:+.1f} med {1e2*v[1]:+.1f} cm" for k, v in a.items()))
