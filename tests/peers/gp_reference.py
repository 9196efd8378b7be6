"""Independent references for farsight_gp's tests and bench (JSON on stdin, JSON on stdout).

Kernel throughout: ConstantKernel(s2) * RBF(l) with a vector l (ARD), scikit-learn GaussianProcessRegressor,
fitted to y - mean(y) with normalize_y=False (the crate's prior mean is the target mean). Hyperparameter vectors
are in the crate's order, theta = [log l_1 .. log l_D, log s2, log noise]; scikit-learn's own order for
C * RBF + White is [log s2, log l_1 .. log l_D, log noise].

`predict`: alpha = noise, fixed kernel, optimizer=None: mean (+ mean(y)) and std at x_test.
`lml`:     C * RBF + WhiteKernel(noise), alpha = 0 (so K = s2 RBF + noise I exactly): for each of `thetas`,
           log_marginal_likelihood(theta, eval_gradient=True), the gradient reordered to the crate's theta
           (the value only if "gradient" is false).
`fit`:     the same kernel with free hyperparameters (default bounds 1e-5..1e5), fmin_l_bfgs_b with
           n_restarts_optimizer restarts: the optimum theta and its log marginal likelihood.
`sample`:  a draw from the GP prior plus noise at uniform random inputs (numpy seed): x, y.
`time`:    wall time of predict(return_std=True) on x_test with the fixed-kernel model of `predict`.
"""

import json
import sys
import time

import numpy as np


def _split(req):
    x = np.asarray(req["x_train"], float)
    y = np.asarray(req["y_train"], float)
    return x, y, y.mean()


def _fixed(req):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    kernel = ConstantKernel(req["signal_variance"], "fixed") * RBF(np.asarray(req["lengthscale"], float), "fixed")
    return GaussianProcessRegressor(kernel, alpha=req["noise_variance"], optimizer=None, normalize_y=False)


def _with_noise(lengthscale, s2, noise):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    return ConstantKernel(s2) * RBF(np.asarray(lengthscale, float)) + WhiteKernel(noise)


def _to_crate(theta):
    # scikit-learn [log s2, log l..., log noise] -> crate [log l..., log s2, log noise]
    return [*theta[1:-1], theta[0], theta[-1]]


def _from_crate(theta):
    return np.array([theta[-2], *theta[:-2], theta[-1]], float)


def predict(req):
    x, y, mean = _split(req)
    model = _fixed(req).fit(x, y - mean)
    mu, std = model.predict(np.asarray(req["x_test"], float), return_std=True)
    return {"mean": (mu + mean).tolist(), "std": std.tolist()}


def lml(req):
    from sklearn.gaussian_process import GaussianProcessRegressor

    x, y, mean = _split(req)
    dim = x.shape[1]
    model = GaussianProcessRegressor(_with_noise(np.ones(dim), 1.0, 1.0), alpha=0.0, optimizer=None)
    model.fit(x, y - mean)
    values = []
    for theta in req["thetas"]:
        if req.get("gradient", True):
            value, grad = model.log_marginal_likelihood(_from_crate(theta), eval_gradient=True)
            values.append({"lml": float(value), "gradient": _to_crate(grad.tolist())})
        else:
            # The gradient builds an n x n x (D + 2) tensor: skip it where only the value is wanted.
            values.append({"lml": float(model.log_marginal_likelihood(_from_crate(theta)))})
    return values


def fit(req):
    from sklearn.gaussian_process import GaussianProcessRegressor

    x, y, mean = _split(req)
    dim = x.shape[1]
    var = float(np.var(y))
    model = GaussianProcessRegressor(
        _with_noise(np.ones(dim), var, 0.1 * var),
        alpha=0.0,
        n_restarts_optimizer=req["restarts"],
        random_state=req.get("seed", 0),
    )
    model.fit(x, y - mean)
    return {"theta": _to_crate(model.kernel_.theta.tolist()), "lml": float(model.log_marginal_likelihood_value_)}


def sample(req):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    rng = np.random.default_rng(req["seed"])
    n, dim = req["n"], len(req["lengthscale"])
    x = rng.uniform(0.0, 1.0, (n, dim))
    k = (ConstantKernel(req["signal_variance"]) * RBF(np.asarray(req["lengthscale"], float)))(x)
    f = np.linalg.cholesky(k + 1e-9 * np.eye(n)) @ rng.standard_normal(n)
    y = f + np.sqrt(req["noise_variance"]) * rng.standard_normal(n) + req.get("mean", 0.0)
    return {"x": x.ravel().tolist(), "y": y.tolist()}


def timing(req):
    x, y, mean = _split(req)
    model = _fixed(req).fit(x, y - mean)
    x_test = np.asarray(req["x_test"], float)
    start = time.perf_counter()
    model.predict(x_test, return_std=True)
    return {"seconds": time.perf_counter() - start}


if __name__ == "__main__":
    mode = sys.argv[1]
    modes = {"predict": predict, "lml": lml, "fit": fit, "sample": sample, "time": timing}
    print(json.dumps(modes[mode](json.load(sys.stdin))))
