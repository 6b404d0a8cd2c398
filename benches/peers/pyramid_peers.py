#!/usr/bin/env python3
"""Time OpenCV's pyramids on the peer kit's camera images, beside `benches/conv.rs`'s
`pyr_down` and `pyramid_3_levels` groups.

Usage (one thread, as the shared kit runs its peers):
  env OMP_NUM_THREADS=1 ~/.cache/vesta-peers/venv/bin/python benches/peers/pyramid_peers.py [tag]
It needs the shared kit's venv and data (bash ../shared/peers/setup.sh). Results go to
$PEERS_WORK/results/pyramid_peers_<tag>.json (PEERS_WORK defaults to ~/.cache/vesta-peers).

Inputs: the kit's `camera_1080p_f32.npy` and `camera_4k_f32.npy` (float32 in [0, 1]),
the images vesta's benchmarks make from `assets/camera.png` the same way. Timed, with
`cv2.setNumThreads(1)`:
- `cv2.pyrDown(img)` (BORDER_REFLECT_101, the default, as vesta's Reflect101 row);
- `cv2.pyrDown` three times (the images of a 3-level pyramid, as `Pyramid::build(.., 3, ..)`);
- `cv2.buildOpticalFlowPyramid(img8, (21, 21), 3, withDerivatives=False)` on the kit's
  8-bit image (`camera_<size>_u8.png`: OpenCV takes only CV_8U there; it also pads each
  level by the window for its tracker, which vesta does not).
Each: a warm-up call, then the median of 31 calls.
"""
import json
import os
import statistics
import sys
import time

import cv2
import numpy as np

WORK = os.environ.get("PEERS_WORK", os.path.expanduser("~/.cache/vesta-peers"))


def median_ms(f, n=31):
    f()
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e3


def main():
    tag = sys.argv[1] if len(sys.argv) > 1 else "run1"
    cv2.setNumThreads(1)
    out = {}
    for label in ("1080p", "4k"):
        img = np.load(os.path.join(WORK, "data", f"camera_{label}_f32.npy")).astype(np.float32)
        if img.ndim == 3:
            img = img[..., 0]
        img = np.ascontiguousarray(img)
        img8 = cv2.imread(os.path.join(WORK, "data", f"camera_{label}_u8.png"), cv2.IMREAD_GRAYSCALE)

        def three():
            a = cv2.pyrDown(img)
            b = cv2.pyrDown(a)
            return cv2.pyrDown(b)

        rows = {
            "cv2.pyrDown": median_ms(lambda: cv2.pyrDown(img)),
            "cv2.pyrDown x3 (3 levels)": median_ms(three),
            "cv2.buildOpticalFlowPyramid(u8, 21x21, maxLevel 3)": median_ms(
                lambda: cv2.buildOpticalFlowPyramid(img8, (21, 21), 3, withDerivatives=False)),
        }
        for k, v in rows.items():
            print(f"{label:6s} {k:48s} {v:8.3f} ms")
        out[label] = rows
    path = os.path.join(WORK, "results", f"pyramid_peers_{tag}.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        json.dump({"tag": tag, "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "results": out}, fh, indent=1)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
