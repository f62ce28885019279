#!/usr/bin/env python3
"""Reference cup finder for the side-by-side benchmark: OpenCV's adaptive threshold +
findContours + moments on the frames `cargo bench -p host --bench cup_side_by_side` writes.

Install (not a test dependency):  pip install opencv-python-headless numpy
Run by hand:                      python3 benches/opencv_cup.py DIR [--passes N]

DIR holds the frames (PGM grey, PNG colour) and truth.csv. Prints one JSON object: per frame
size, the median time per frame of detection (the frame already loaded as grey; OpenCV's own
grey conversion uses the same BT.601 weights), and the frames with the centroid found
(error in px, and per file in `per_file`), missed and false cups, judged like the Rust side (a
cup more than 3 px from the truth, or on a bare green, is false).
"""

import argparse
import csv
import json
import os
import sys
import time

try:
    import cv2
    import numpy as np
except ImportError:  # pragma: no cover
    print(json.dumps({"error": "needs: pip install opencv-python-headless numpy"}))
    sys.exit(2)


def find_cup(grey):
    """The darkest solid, near-horizontal ellipse among the adaptive threshold's blobs."""
    h, w = grey.shape
    # A neighbourhood a little larger than the nearest cup (about 1/6 of the width), odd.
    block = max(3, (w // 6) | 1)
    binary = cv2.adaptiveThreshold(
        grey, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, block, 25
    )
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    best = None
    for c in contours:
        m = cv2.moments(c)
        area = m["m00"]
        if area < 6:
            continue
        x, y, bw, bh = cv2.boundingRect(c)
        if x <= 0 or y <= 0 or x + bw >= w or y + bh >= h:
            continue
        if bw < 4 or bh > bw:
            continue
        hull = cv2.contourArea(cv2.convexHull(c))
        if hull <= 0 or area / hull < 0.85:
            continue
        if len(c) >= 5 and bh >= 4:
            (_, _), (ea, eb), ang = cv2.fitEllipse(c)
            # Major axis within 20 degrees of horizontal.
            major_ang = ang if ea >= eb else ang - 90.0
            major_ang = (major_ang + 90.0) % 180.0 - 90.0
            if abs(abs(major_ang) - 90.0) > 20.0 and abs(major_ang) > 20.0:
                continue
        # Darkness against a ring of green around the box.
        pad = max(2, bh // 2)
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(w, x + bw + pad), min(h, y + bh + pad)
        patch = grey[y0:y1, x0:x1]
        mask = np.zeros(patch.shape, np.uint8)
        cv2.drawContours(mask, [c - [x0, y0]], -1, 255, -1)
        inside = cv2.mean(patch, mask)[0]
        outside = cv2.mean(patch, 255 - mask)[0]
        if outside <= 0 or inside / outside > 0.5:
            continue
        score = 1.0 - inside / outside
        if best is None or score > best[0]:
            best = (score, m["m10"] / area, m["m01"] / area)
    if best is None:
        return None
    return best[1], best[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--passes", type=int, default=5)
    args = ap.parse_args()
    rows = list(csv.DictReader(open(os.path.join(args.dir, "truth.csv"))))
    frames = []
    for r in rows:
        g = cv2.imread(os.path.join(args.dir, r["file"]), cv2.IMREAD_GRAYSCALE)
        if g is None:
            print(json.dumps({"error": "cannot read " + r["file"]}))
            sys.exit(1)
        frames.append((r, g))
    out = {"opencv": cv2.__version__, "sizes": {}}
    for r, g in frames:
        key = "%sx%s" % (r["width"], r["height"])
        s = out["sizes"].setdefault(
            key, {
                "frames": 0,
                "times": [],
                "errors": [],
                "per_file": {},
                "missed": 0,
                "false": 0,
                "missed_to_6m": 0,
            },
        )
        s["frames"] += 1
        times = []
        found = None
        for _ in range(args.passes):
            t0 = time.perf_counter_ns()
            found = find_cup(g)
            times.append((time.perf_counter_ns() - t0) / 1000.0)
        times.sort()
        s["times"].append(times[len(times) // 2])
        has = r["has_cup"] == "1"
        if has and found is not None:
            e = ((found[0] - float(r["true_i"])) ** 2 + (found[1] - float(r["true_j"])) ** 2) ** 0.5
            if e > 3.0:
                s["false"] += 1
                s["missed"] += 1
                if float(r["distance_mm"]) <= 6000.0:
                    s["missed_to_6m"] += 1
            else:
                s["errors"].append(e)
                s["per_file"][r["file"]] = e
        elif has:
            s["missed"] += 1
            if float(r["distance_mm"]) <= 6000.0:
                s["missed_to_6m"] += 1
        elif found is not None:
            s["false"] += 1
    for s in out["sizes"].values():
        t = sorted(s.pop("times"))
        s["median_us"] = t[len(t) // 2]
        e = sorted(s.pop("errors"))
        s["found"] = len(e)
        s["median_error_px"] = e[len(e) // 2] if e else None
    print(json.dumps(out))


if __name__ == "__main__":
    main()
