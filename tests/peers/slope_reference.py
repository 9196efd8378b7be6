"""Slope reference for farsight_prior (JSON on stdin, JSON on stdout).

numpy.gradient (central differences inside, first-order one-sided at the edges, its default edge_order=1)
over the DEM's rows and columns with the given cell sizes; nodata (null) is NaN and spreads as numpy spreads
it. `dx` is one east-west cell size per row (geographic DEMs shrink with latitude), `dy` one number.
Rows run north to south, so north is -row. Returns the slope angle in radians, NaN as null.
"""

import json
import sys

import numpy as np

req = json.load(sys.stdin)
z = np.array([[np.nan if v is None else v for v in row] for row in req["z"]], float)
dzdy = -np.gradient(z, req["dy"], axis=0)
dzdx = np.stack([np.gradient(z[r], dx) for r, dx in enumerate(req["dx"])])
slope = np.arctan(np.hypot(dzdx, dzdy))
print(json.dumps([[None if np.isnan(v) else float(v) for v in row] for row in slope]))
