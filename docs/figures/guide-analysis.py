"""The analysis of docs/guide.md: read edmd's outputs with pandas and ASE, plot with matplotlib.

Run from the folder where the guide's `edmd run` commands wrote box-thermo.csv and box.xyz:

    python3 guide-analysis.py            # writes guide-thermo.png and guide-velocities.png
"""
import ase.io
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
import pandas as pd

# The thermo log: one row per interval.
thermo = pd.read_csv("box-thermo.csv")
print(thermo.describe().loc[["mean", "std"]].T)

fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
ax[0].plot(thermo.time, thermo.pressure, lw=0.6, label="interval pressure")
ax[0].plot(thermo.time, thermo.pressure.expanding().mean(), lw=2, label="running mean")
ax[0].axhline(10 / 11, color="k", ls="--", label="Tonks gas N T/(L - N σ) = 10/11")
ax[0].set_xlabel("time t")
ax[0].set_ylabel("wall force (1D pressure)")
ax[0].legend(fontsize=8)
ax[1].plot(thermo.time, thermo.kinetic_energy, lw=1)
ax[1].set_xlabel("time t")
ax[1].set_ylabel("kinetic energy")
ax[1].ticklabel_format(useOffset=False)
for a in ax:
    a.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
fig.tight_layout()
fig.savefig("guide-thermo.png", dpi=110)

# The trajectory: every frame with ASE.
frames = ase.io.read("box.xyz", index=":")
times = np.array([a.info["Time"] for a in frames])
v = np.concatenate([a.arrays["velo"][:, 0] for a in frames])
x = np.concatenate([a.positions[:, 0] for a in frames])
print(f"{len(frames)} frames from t = {times[0]} to {times[-1]}; <v^2> = {np.mean(v**2):.4f}")

fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
# With walls and equal masses, speeds are only exchanged: each bead keeps visiting the same
# ten speeds, so the histogram over time is a set of spikes at ±|v_k|.
ax[0].hist(v, bins=200, density=True)
ax[0].set_xlabel("velocity v")
ax[0].set_ylabel("probability density")
ax[0].set_title("velocities over all frames", fontsize=9)
# Densities of the ten point beads over the box: the first bead lives near the left wall.
for k in [0, 4, 9]:
    ax[1].hist([a.positions[k, 0] for a in frames], bins=60, histtype="step", density=True, label=f"bead {k}")
ax[1].set_xlabel("position x")
ax[1].set_ylabel("density")
ax[1].legend(fontsize=8)
fig.tight_layout()
fig.savefig("guide-velocities.png", dpi=110)
