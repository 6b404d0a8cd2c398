#!/usr/bin/env python3
"""Time OpenCV on the peer kit's 8-bit images (CV_8U input), beside `benches/bytes.rs`'s
`bytes_<op>/direct` groups (vesta reading the same bytes as `v / 255`, `f32` out).

Usage (one thread, as the shared kit runs its peers):
  env OMP_NUM_THREADS=1 ~/.cache/vesta-peers/venv/bin/python benches/peers/u8_peers.py [tag]
It needs the shared kit's venv and data (bash ../shared/peers/setup.sh). Results go to
$PEERS_WORK/results/u8_peers_<tag>.json (PEERS_WORK defaults to ~/.cache/vesta-peers).

Inputs: the kit's `camera_<size>_u8.png` (its f32 image rounded to bytes, which is what
vesta's benchmarks make from `assets/camera.png`). Timed with `cv2.setNumThreads(1)`,
zero padding (BORDER_CONSTANT) throughout, each a warm-up call then the median of 31:
- the asymmetric 3x3 kernel: `cv2.filter2D(img8, CV_32F, flipped kernel)`;
- `gaussian3`: `cv2.GaussianBlur(img8, (3, 3), 0)` (8-bit out: OpenCV's fixed-point
  path) and `cv2.sepFilter2D(img8, CV_32F, [1,2,1]/4, [1,2,1]/4)` (float out, as vesta);
- σ = 2: `cv2.GaussianBlur(img8, (0, 0), 2)` (8-bit out) and `cv2.sepFilter2D(img8,
  CV_32F, g, g)` with OpenCV's own 17-tap σ = 2 kernel (float out);
- `cv2.Sobel(img8, CV_32F)` in both directions and `cv2.magnitude`;
- `cv2.cornerHarris(img8, 3, 3, 0.04)` (float out).
"""
import json
import os
import statistics
import sys
import time

import cv2
import numpy as np

WORK = os.environ.get("PEERS_WORK", os.path.expanduser("~/.cache/vesta-peers"))
BC = cv2.BORDER_CONSTANT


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
    asym = (np.arange(1, 10, dtype=np.float32).reshape(3, 3) / 45.0)[::-1, ::-1].copy()
    k121 = np.array([0.25, 0.5, 0.25], dtype=np.float32)
    g17 = cv2.getGaussianKernel(17, 2.0, cv2.CV_32F)
    out = {}
    for label in ("1080p", "4k"):
        img8 = cv2.imread(os.path.join(WORK, "data", f"camera_{label}_u8.png"), cv2.IMREAD_GRAYSCALE)
        assert img8 is not None and img8.dtype == np.uint8, label

        def sobel_mag():
            gx = cv2.Sobel(img8, cv2.CV_32F, 1, 0, ksize=3, borderType=BC)
            gy = cv2.Sobel(img8, cv2.CV_32F, 0, 1, ksize=3, borderType=BC)
            return cv2.magnitude(gx, gy)

        rows = {
            "conv3x3_zeropad_asym: cv2.filter2D(CV_8U -> CV_32F)":
                median_ms(lambda: cv2.filter2D(img8, cv2.CV_32F, asym, borderType=BC)),
            "gauss3x3_zeropad: cv2.GaussianBlur(CV_8U -> CV_8U)":
                median_ms(lambda: cv2.GaussianBlur(img8, (3, 3), 0, borderType=BC)),
            "gauss3x3_zeropad: cv2.sepFilter2D(CV_8U -> CV_32F)":
                median_ms(lambda: cv2.sepFilter2D(img8, cv2.CV_32F, k121, k121, borderType=BC)),
            "gauss_sigma2_zeropad: cv2.GaussianBlur(CV_8U -> CV_8U)":
                median_ms(lambda: cv2.GaussianBlur(img8, (0, 0), 2.0, borderType=BC)),
            "gauss_sigma2_zeropad: cv2.sepFilter2D(CV_8U -> CV_32F)":
                median_ms(lambda: cv2.sepFilter2D(img8, cv2.CV_32F, g17, g17, borderType=BC)),
            "sobel_magnitude_zeropad: cv2.Sobel x2 (CV_8U -> CV_32F) + magnitude": median_ms(sobel_mag),
            "harris_box3_zeropad: cv2.cornerHarris(CV_8U, 3, 3, 0.04)":
                median_ms(lambda: cv2.cornerHarris(img8, 3, 3, 0.04, borderType=BC)),
        }
        out[label] = rows
        for name, ms in rows.items():
            print(f"{label:6s} {name:70s} {ms:9.3f} ms")
    os.makedirs(os.path.join(WORK, "results"), exist_ok=True)
    with open(os.path.join(WORK, "results", f"u8_peers_{tag}.json"), "w") as fh:
        json.dump(dict(cv2=cv2.__version__, threads=cv2.getNumThreads(), results=out), fh, indent=1)


if __name__ == "__main__":
    main()
