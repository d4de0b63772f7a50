"""Quick look at a run: COG x and speed, pitch (measured and compensated), knee medium values,
and per-leg loaded/commanded stance over time."""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cosim.records import Record
from cosim import gait

name = sys.argv[1]
r = Record.from_csv(f"study/runs/{name}/record.csv")
t = r.time
fig, ax = plt.subplots(5, 1, figsize=(11, 11), sharex=True)
ax[0].plot(t, r["cog.x"]); ax[0].set_ylabel("cog x (m)")
v = np.convolve(np.gradient(r["cog.x"], t), np.ones(200) / 200, mode="same")
ax[1].plot(t, v); ax[1].axhline(0, color="k", lw=.5); ax[1].set_ylabel("cog vx, 1 s mean")
ax[2].plot(t, r["pitch"], label="pitch"); ax[2].plot(t, r["roll"], label="roll")
if "compensationPitch" in r:
    ax[2].plot(t, r["compensationPitch"], label="comp")
ax[2].legend(); ax[2].set_ylabel("rad")
for leg in gait.LEGS:
    ax[3].plot(t, r[f"{leg}.hip.medium"], label=f"{leg} hip med")
    ax[3].plot(t, r[f"{leg}.knee.medium"], "--", label=f"{leg} knee med")
ax[3].legend(fontsize=6, ncol=4)
for i, leg in enumerate(gait.LEGS):
    fn = r[f"{leg}.footForce"]
    ax[4].plot(t, np.clip(fn, -200, 800) / 1000 + i, lw=.6)
    ax[4].fill_between(t, i, i + 0.3 * r[f"{leg}.stance"], alpha=.3)
ax[4].set_yticks(range(4)); ax[4].set_yticklabels(gait.LEGS)
ax[-1].set_xlabel("t (s)")
fig.tight_layout()
fig.savefig(f"study/runs/{name}/overview.png", dpi=80)
