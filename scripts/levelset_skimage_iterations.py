#!/usr/bin/env python3
"""How scikit-image's chan_vese evolves with more iterations and with two initialisations, beside
toolframe's level set at its own convergence, on the first --max of the detector's windows
(docs/levelset.md, "skimage run longer"). Needs the dataset and debug folder of compare_levelset.py.

  scripts/levelset_skimage_iterations.py --dataset D --debug DBG \
      --bin build/ci/tests/bench/toolframe_levelset_compare [--max 4]

Per window: the initial contour's IoU with the tool and its energy (eq. A.1 in skimage's units),
toolframe's, and skimage's after 200 / 1000 / 3000 iterations (tol 0) from the signed distance of
the initial mask (compare_levelset.py's initialisation) and from phi = +1 inside / -1 outside
(the paper's initialisation, sign flipped to skimage's).
"""
import argparse
import importlib.util
import os
import sys
import time

import numpy as np
from scipy import ndimage
from skimage.segmentation import chan_vese

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("cl", os.path.join(here, "compare_levelset.py"))
cl = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cl)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", required=True)
    p.add_argument("--debug", required=True)
    p.add_argument("--bin", required=True)
    p.add_argument("--max", type=int, default=4)
    p.add_argument("--tmp", default="/tmp")
    a = p.parse_args()
    a.margin, a.dilate, a.repeat = 32, 8, 1
    for i, grey, init, truth in cl.windows(a):
        g = grey.astype(float)
        span = max(1.0, g.max() - g.min())
        g01 = (g - g.min()) / span
        mu = 10.0 / span ** 2
        paths = [os.path.join(a.tmp, f"lvl_iter_{k}.png") for k in ("grey", "init", "out")]
        cl.Image.fromarray(grey).save(paths[0])
        cl.Image.fromarray(init.astype(np.uint8) * 255).save(paths[1])
        ours, ms, n, _ = cl.run_toolframe(a, paths[0], paths[1], paths[2], [])
        print("%s initial IoU %.3f E %.0f | toolframe %d iterations %.1f ms IoU %.3f E %.0f"
              % (i, cl.iou(init, truth), cl.energy(g01, init, mu), n, ms, cl.iou(ours, truth),
                 cl.energy(g01, ours, mu)))
        for kind in ("distance", "binary"):
            phi0 = (ndimage.distance_transform_edt(init) - ndimage.distance_transform_edt(~init)
                    if kind == "distance" else np.where(init, 1.0, -1.0))
            for its in (200, 1000, 3000):
                t0 = time.perf_counter()
                sk = chan_vese(g, mu=mu, lambda1=1, lambda2=1, tol=0, max_num_iter=its, dt=0.5,
                               init_level_set=phi0)
                t = 1000 * (time.perf_counter() - t0)
                print("   skimage from the %s, %d iterations: %.0f ms IoU %.3f E %.0f"
                      % (kind, its, t, cl.iou(sk, truth), cl.energy(g01, sk, mu)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
