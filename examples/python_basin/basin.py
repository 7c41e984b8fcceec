"""Synthesizes a controller for a two-dimensional spec and draws its basin with Matplotlib:
each cell of K coloured by the certified worst-case steps into H, the H box and J outlined.

    PYTHONPATH=build/python /usr/bin/python3 examples/python_basin/basin.py specs/double_integrator.json basin.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

import qsc

spec_path, out = sys.argv[1], sys.argv[2]
result = qsc.synthesize(spec_path)
certificate = result.certify()
spec = result.spec
if spec.n != 2:
    sys.exit("basin.py draws two-dimensional specs")

x_edges, y_edges = result.edges
steps = np.ma.masked_less(result.steps.astype(float), 0)  # -1: outside the basin (or no bound)
fig, ax = plt.subplots(figsize=(6.4, 5.2))
mesh = ax.pcolormesh(x_edges, y_edges, steps.T, cmap="viridis", shading="flat")
fig.colorbar(mesh, ax=ax, label="certified worst-case steps into H", ticks=MaxNLocator(integer=True))
outside = np.ma.masked_where(result.basin, np.ones(result.shape))
ax.pcolormesh(x_edges, y_edges, outside.T, cmap="Greys", vmin=0, vmax=2, shading="flat")
for (lower, upper), colour, label in ((spec.H, "red", "H"), (spec.J, "white", "J")):
    ax.add_patch(Rectangle(lower, *(upper - lower), fill=False, edgecolor=colour, linewidth=1.5, label=label))
ax.set_xlabel("x1")
ax.set_ylabel("x2")
ax.set_title(f"{spec.name}: basin of {int(result.basin.sum())} of {result.basin.size} K cells, "
             f"{'certified' if certificate['ok'] else 'NOT certified'}", fontsize=10)
handles = ax.get_legend_handles_labels()[0] + [Patch(color="grey", label="outside the basin")]
ax.legend(handles=handles, loc="upper right", fontsize=8, facecolor="lightgrey")
fig.savefig(out, dpi=120, bbox_inches="tight")
print(result.verdict)
