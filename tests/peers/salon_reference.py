"""Independent references for salon_costmap's unit tests (JSON on stdin, JSON on stdout).

`gp`:    scikit-learn GaussianProcessRegressor, ConstantKernel(s2, fixed) * RBF(l, fixed), alpha = noise variance,
         optimizer=None, fitted to y - mean(y) (the node's prior mean is the buffer mean): mean and std at x_test.
`welch`: scipy.signal.welch(x, fs, nperseg) with its defaults (Hann, noverlap = nperseg // 2, detrend
         'constant', density); each band's power = sum of Pxx * df over frequencies in [low, high].
"""

import json
import sys

import numpy as np


def gp(req):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    x = np.asarray(req["x_train"], float)
    y = np.asarray(req["y_train"], float)
    kernel = ConstantKernel(req["signal_variance"], "fixed") * RBF(req["lengthscale"], "fixed")
    model = GaussianProcessRegressor(kernel, alpha=req["noise_variance"], optimizer=None, normalize_y=False)
    model.fit(x, y - y.mean())
    mean, std = model.predict(np.asarray(req["x_test"], float), return_std=True)
    return {"mean": (mean + y.mean()).tolist(), "std": std.tolist()}


def welch(req):
    from scipy.signal import welch as scipy_welch

    f, pxx = scipy_welch(np.asarray(req["x"], float), fs=req["fs"], nperseg=req["nperseg"])
    df = f[1] - f[0]
    return {"band_power": [float(pxx[(f >= lo) & (f <= hi)].sum() * df) for lo, hi in req["bands"]]}


if __name__ == "__main__":
    mode = sys.argv[1]
    print(json.dumps({"gp": gp, "welch": welch}[mode](json.load(sys.stdin))))
