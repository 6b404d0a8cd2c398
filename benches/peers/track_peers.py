#!/usr/bin/env python3
"""Time OpenCV's pyramidal Lucas-Kanade on vesta's `track_1000_corners` scenario.

Usage: env OMP_NUM_THREADS=1 ~/.cache/vesta-peers/venv/bin/python benches/peers/track_peers.py [tag]
(the shared kit's venv and data: bash ../shared/peers/setup.sh). Results go to
$PEERS_WORK/results/track_peers_<tag>.json.

The scenario is benches/features.rs's `track`: the kit's 1080p camera image, and a copy
moved by (1.3, -2.7) px (rows, cols) by bilinear resampling (cv2.warpAffine, INTER_LINEAR);
the 1,000 strongest corners (cv2.goodFeaturesToTrack with useHarrisDetector, k 0.04,
minDistance 10, as vesta's detector: the same kind of points, not the same list),
cv2.calcOpticalFlowPyrLK with winSize (21, 21), maxLevel 3 and its default criteria
(30 iterations, epsilon 0.01). OpenCV's LK takes 8-bit images only: the kit's
`camera_1080p_u8.png`. Timed with cv2.setNumThreads(1), given the two images (it builds
the pyramids; the Python binding takes no prebuilt pyramid). Median of 15 calls after a
warm-up.
"""
import json
import os
import statistics
import sys
import time

import cv2
import numpy as np

WORK = os.environ.get("PEERS_WORK", os.path.expanduser("~/.cache/vesta-peers"))


def median_ms(f, n=15):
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
    prev = cv2.imread(os.path.join(WORK, "data", "camera_1080p_u8.png"), cv2.IMREAD_GRAYSCALE)
    m = np.float32([[1, 0, -2.7], [0, 1, 1.3]])  # x (cols) by -2.7, y (rows) by 1.3
    nxt = cv2.warpAffine(prev, m, (prev.shape[1], prev.shape[0]), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    pts = cv2.goodFeaturesToTrack(prev, 1000, 0.01, 10, useHarrisDetector=True, k=0.04)
    lk = dict(winSize=(21, 21), maxLevel=3)
    res = {
        "points": int(len(pts)),
        "calcOpticalFlowPyrLK(images)": median_ms(lambda: cv2.calcOpticalFlowPyrLK(prev, nxt, pts, None, **lk)),
    }
    p1, st, _ = cv2.calcOpticalFlowPyrLK(prev, nxt, pts, None, **lk)
    ok = st.ravel() == 1
    d = (p1 - pts).reshape(-1, 2)[ok]
    res["tracked"] = int(ok.sum())
    res["median error px"] = float(np.median(np.hypot(d[:, 0] + 2.7, d[:, 1] - 1.3)))
    for k, v in res.items():
        print(f"{k:34s} {v}")
    path = os.path.join(WORK, "results", f"track_peers_{tag}.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        json.dump({"tag": tag, "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "results": res}, fh, indent=1)


if __name__ == "__main__":
    main()
