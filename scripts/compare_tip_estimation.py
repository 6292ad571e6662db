#!/usr/bin/env python3
"""toolframe's maximum-likelihood tip (paper 2, eqs. 1-2; docs/tip-estimation.md) against SciPy's
Nelder-Mead on the identical objective, in one run.

  scripts/compare_tip_estimation.py --bin build/te/tests/bench/toolframe_tip_estimation_compare

Generates a seeded synthetic wrist sweep (the geometry of tests/tip_estimation/scene.h: camera at
the origin, 640 x 480, f = 550 px, mild k1 k2 p1 p2 k3 distortion, hand 0.45 m in front swinging
+-35 deg about x and +-45 deg about y, tip 0.152 m from the hand's origin; Gaussian detection noise
and a share of false detections uniform over the image), writes it as JSON with fixed sigma_t,
sigma_f and m, runs the C++ program (EstimateTip with Ceres, the default, and with toolframe's
Nelder-Mead; median time over --repetitions runs), then minimises the same negative log posterior
(the same mixture, the same prior and wall, the same behind-the-camera rule) with
scipy.optimize.minimize(method="Nelder-Mead") from the linear initialisation (the point nearest to
the back-projected rays) and prints both optima, both objective values (each evaluated by this
script's objective and by the C++ one), the distance between them, the truth error of each, both
median times and the speed ratio. --json FILE also writes everything.

Timing: the C++ figure is one whole EstimateTip call (input checks, linear initialisation and the
spread starts, 4 Ceres solves, covariance); the SciPy figure is the linear initialisation plus one
Nelder-Mead run from it (xatol = fatol = 1e-10, the C++ Nelder-Mead's tolerances, initial simplex
1 cm along each axis as in C++).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

MIN_DEPTH_M = 1e-3  # estimator.cpp kMinDepthM
FAR_RESIDUAL = 1e6  # estimator.cpp kFarResidual
WALL_SMOOTHING_M = 1e-4  # estimator.cpp kWallSmoothingM


def make_scene(seed, views, noise_px, outlier_fraction):
    rng = np.random.default_rng(seed)
    cam = dict(width=640, height=480, fx=550.0, fy=550.0, cx=322.0, cy=237.5,
               distortion=[-0.12, 0.05, 0.001, -0.0005, -0.01])
    tip = np.array([0.02, -0.015, -0.15])
    false = np.zeros(views, bool)
    false[rng.permutation(views)[: int(round(outlier_fraction * views))]] = True
    obs = []
    for i in range(views):
        phase = 2 * math.pi * i / views
        ax = math.radians(35) * math.sin(phase) + math.radians(1) * rng.normal()
        ay = math.radians(45) * math.sin(2 * phase + 0.4) + math.radians(1) * rng.normal()
        r = Rotation.from_rotvec([ax, 0, 0]).as_matrix() @ Rotation.from_rotvec([0, ay, 0]).as_matrix()
        t = np.array([0.01, 0.02, 0.45]) + 0.005 * rng.normal(size=3)
        truth = project(cam, (r @ tip + t)[None, :])[0]
        if false[i]:
            d = np.array([640 * rng.uniform() - 0.5, 480 * rng.uniform() - 0.5])
        else:
            d = truth + noise_px * rng.normal(size=2)
        obs.append(dict(detection=d.tolist(), rotation=r.tolist(), translation=t.tolist()))
    return cam, obs, tip


def coefficients(cam):
    k = list(cam.get("distortion", [])) + [0.0] * 14
    return k[:14]


def project(cam, p):
    """Pixels of points p (n, 3) in the camera frame (z > 0): camera/pinhole.cpp's arithmetic."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4, tx, ty = coefficients(cam)
    if tx or ty:
        raise ValueError("tilted sensors are not implemented here")
    x = p[:, 0] / p[:, 2]
    y = p[:, 1] / p[:, 2]
    r2 = x * x + y * y
    r4 = r2 * r2
    r6 = r4 * r2
    a1 = 2 * x * y
    a2 = r2 + 2 * x * x
    a3 = r2 + 2 * y * y
    cdist = 1 + k1 * r2 + k2 * r4 + k3 * r6
    icdist2 = 1.0 / (1 + k4 * r2 + k5 * r4 + k6 * r6)
    dx = x * cdist * icdist2 + p1 * a1 + p2 * a2 + s1 * r2 + s2 * r4
    dy = y * cdist * icdist2 + p1 * a3 + p2 * a1 + s3 * r2 + s4 * r4
    return np.stack([dx * cam["fx"] + cam["cx"], dy * cam["fy"] + cam["cy"]], axis=1)


class Objective:
    """NegativeLogPosterior of estimator.h, vectorised over the observations."""

    def __init__(self, cam, obs, sigma_t, sigma_f, mixing, prior):
        self.cam = cam
        self.R = np.array([o["rotation"] for o in obs])
        self.t = np.array([o["translation"] for o in obs])
        self.d = np.array([o["detection"] for o in obs])
        self.sigma_t = sigma_t
        self.prior = prior
        centre = np.array([0.5 * (cam["width"] - 1), 0.5 * (cam["height"] - 1)])
        q = ((self.d - centre) ** 2).sum(axis=1)
        self.constant = -math.log((1 - mixing) / (2 * math.pi * sigma_t ** 2))
        if mixing > 0:
            self.log_a = math.log(mixing / (1 - mixing)) + 2 * math.log(sigma_t / sigma_f) - q / (2 * sigma_f ** 2)
        else:
            self.log_a = np.full(len(obs), -np.inf)

    def penalty(self, x):
        p = self.prior
        depths = [np.linalg.norm(x) - p["max_distance_m"]]
        depths += [s["radius"] - np.linalg.norm(x - np.array(s["centre"])) for s in p["spheres"]]
        for b in p["boxes"]:
            lo, hi = np.array(b["min"]), np.array(b["max"])
            depths.append(min((x - lo).min(), (hi - x).min()))
        total = 0.0
        for v in depths:
            if v > 0:
                total += p["wall_per_m"] * (math.sqrt(v * v + WALL_SMOOTHING_M ** 2) - WALL_SMOOTHING_M)
        return total

    def __call__(self, x):
        x = np.asarray(x, float)
        p = np.einsum("nij,j->ni", self.R, x) + self.t
        s = np.full(len(p), FAR_RESIDUAL ** 2)
        ok = p[:, 2] >= MIN_DEPTH_M
        if ok.any():
            e = project(self.cam, p[ok]) - self.d[ok]
            s_ok = (e ** 2).sum(axis=1) / self.sigma_t ** 2
            s[ok] = np.where(np.isfinite(s_ok), s_ok, FAR_RESIDUAL ** 2)
        lse = np.logaddexp(-0.5 * s, self.log_a)
        return float(np.sum(self.constant - lse)) + self.penalty(x)


def undistort(cam, px):
    """Normalised coordinates of pixels (n, 2): OpenCV's fixed-point iteration (mild distortion)."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4, _, _ = coefficients(cam)
    x0 = (px[:, 0] - cam["cx"]) / cam["fx"]
    y0 = (px[:, 1] - cam["cy"]) / cam["fy"]
    x, y = x0.copy(), y0.copy()
    for _ in range(50):
        r2 = x * x + y * y
        icdist = (1 + ((k6 * r2 + k5) * r2 + k4) * r2) / (1 + ((k3 * r2 + k2) * r2 + k1) * r2)
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r2 * r2
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r2 * r2
        x = (x0 - dx) * icdist
        y = (y0 - dy) * icdist
    return np.stack([x, y], axis=1)


def linear_start(cam, obs):
    """The point nearest in least squares to the back-projected rays, in the hand frame."""
    n = undistort(cam, np.array([o["detection"] for o in obs]))
    a = np.zeros((3, 3))
    b = np.zeros(3)
    for o, ni in zip(obs, n):
        r = np.array(o["rotation"])
        t = np.array(o["translation"])
        u = r.T @ (np.array([ni[0], ni[1], 1.0]) / np.linalg.norm([ni[0], ni[1], 1.0]))
        origin = -r.T @ t
        proj = np.eye(3) - np.outer(u, u)
        a += proj
        b += proj @ origin
    return np.linalg.solve(a, b)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", required=True, help="toolframe_tip_estimation_compare")
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--views", type=int, default=100)
    p.add_argument("--noise-px", type=float, default=2.0)
    p.add_argument("--outliers", type=float, default=0.2, help="share of false detections")
    p.add_argument("--sigma-t", type=float, default=2.0)
    p.add_argument("--mixing", type=float, default=0.2)
    p.add_argument("--repetitions", type=int, default=50, help="C++ runs (median)")
    p.add_argument("--scipy-repetitions", type=int, default=5, help="SciPy runs (median)")
    p.add_argument("--json", default="")
    a = p.parse_args()

    cam, obs, tip = make_scene(a.seed, a.views, a.noise_px, a.outliers)
    sigma_f = 0.5 * math.hypot(cam["width"], cam["height"])
    prior = dict(max_distance_m=1.0, wall_per_m=1e4, spheres=[], boxes=[])
    data = dict(camera=cam, sigma_t_px=a.sigma_t, sigma_f_px=sigma_f, mixing=a.mixing, prior=prior,
                observations=obs)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "observations.json")
        with open(path, "w") as f:
            json.dump(data, f)
        run = subprocess.run([a.bin, path, str(a.repetitions)], capture_output=True, text=True)
    if run.returncode != 0:
        print(f"error: {a.bin} failed ({run.returncode}): {run.stderr.strip()}", file=sys.stderr)
        return 1
    cpp = json.loads(run.stdout)

    objective = Objective(cam, obs, a.sigma_t, sigma_f, a.mixing, prior)
    times = []
    for _ in range(a.scipy_repetitions):
        start = time.perf_counter()
        x0 = linear_start(cam, obs)
        result = minimize(objective, x0, method="Nelder-Mead",
                          options=dict(xatol=1e-10, fatol=1e-10, maxfev=20000, maxiter=20000,
                                       initial_simplex=np.vstack([x0, x0 + 0.01 * np.eye(3)])))
        times.append(time.perf_counter() - start)
    scipy_ms = 1e3 * float(np.median(times))

    ceres_x = np.array(cpp["ceres"]["tip_in_hand_m"])
    nm_x = np.array(cpp["nelder_mead"]["tip_in_hand_m"])
    sp_x = result.x
    ceres_ms = cpp["ceres"]["median_ms"]
    nm_ms = cpp["nelder_mead"]["median_ms"]

    def fmt(x):
        return "(" + ", ".join(f"{v:.9f}" for v in x) + ")"

    print(f"data: seed {a.seed}, {a.views} views, {a.noise_px} px noise, {a.outliers:.0%} false detections; "
          f"fixed sigma_t {a.sigma_t} px, sigma_f {sigma_f:.1f} px, m {a.mixing}")
    print(f"truth tip_in_hand_m        {fmt(tip)}")
    print(f"toolframe Ceres   optimum  {fmt(ceres_x)}  objective {objective(ceres_x):.9f} "
          f"(C++: {cpp['ceres']['objective']:.9f})  truth error {1e3 * np.linalg.norm(ceres_x - tip):.4f} mm")
    print(f"toolframe NM      optimum  {fmt(nm_x)}  objective {objective(nm_x):.9f} "
          f"(C++: {cpp['nelder_mead']['objective']:.9f})  truth error {1e3 * np.linalg.norm(nm_x - tip):.4f} mm")
    print(f"SciPy Nelder-Mead optimum  {fmt(sp_x)}  objective {objective(sp_x):.9f}  "
          f"truth error {1e3 * np.linalg.norm(sp_x - tip):.4f} mm  ({result.nfev} evaluations, "
          f"{'converged' if result.success else 'NOT converged: ' + result.message})")
    print(f"distance Ceres - SciPy {np.linalg.norm(ceres_x - sp_x):.3e} m, objective difference "
          f"{objective(ceres_x) - objective(sp_x):+.3e}; toolframe NM - SciPy {np.linalg.norm(nm_x - sp_x):.3e} m")
    print(f"median time: toolframe Ceres {ceres_ms:.3f} ms (EstimateTip, 4 starts, {a.repetitions} runs), "
          f"toolframe NM {nm_ms:.3f} ms, SciPy Nelder-Mead {scipy_ms:.3f} ms (1 start, {a.scipy_repetitions} runs)")
    print(f"speed ratio SciPy / toolframe Ceres {scipy_ms / ceres_ms:.1f}x, SciPy / toolframe NM {scipy_ms / nm_ms:.1f}x")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(cpp=cpp, scipy=dict(tip_in_hand_m=sp_x.tolist(), objective=objective(sp_x),
                                               nfev=int(result.nfev), median_ms=scipy_ms),
                           truth=tip.tolist()), f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
