#!/usr/bin/env python3
"""Estimates a camera profile (field of view and OpenCV's radial k1, k2) from the ball labels of an
ImageTagger line export, for mesh scenes that look like the dataset's frames (issue 16).

How: a small sphere seen off the optical axis at angle theta is an ellipse whose radial and
tangential sizes are in the ratio  D'(rho) rho / D(rho) / cos(theta),  rho = tan(theta), where the lens
maps rho to rho D(rho) = rho (1 + k1 rho^2 + k2 rho^4) (times the focal length f, from the image
centre). A pinhole (k1 = k2 = 0) stretches balls radially towards the edges; a fisheye squeezes
them. Each labelled ball gives its box's radial/tangential ratio (its two sides solved for the
ellipse's axes, for balls within 30 degrees of the image's axes) at its distance from the centre; a
grid search over (f, k1, k2) minimises the median absolute log-ratio error. The balls' own shape
noise (hand-drawn boxes) is large, so the spread of the fit is printed with it.

  python3 scripts/estimate-camera-profile.py ../shared/data/robocup_ml.imagetagger.txt --size 608x800
"""
import argparse
import bisect
import json
import math
import statistics
import sys


def read_balls(path, min_side):
    balls = []
    for line in open(path):
        parts = line.rstrip("\n").split("|")
        if len(parts) < 3 or parts[1] != "ball" or not parts[2].startswith("{"):
            continue
        v = json.loads(parts[2])
        x1, y1, x2, y2 = v["x1"], v["y1"], v["x2"], v["y2"]
        w, h = abs(x2 - x1), abs(y2 - y1)
        if min(w, h) >= min_side:
            balls.append(((x1 + x2) / 2, (y1 + y2) / 2, w, h, parts[0]))
    return balls


def radial_ratios(balls, width, height):
    """(distance from the centre in px, measured radial/tangential ratio) per usable ball."""
    out = []
    for cx, cy, w, h, _ in balls:
        dx, dy = cx - width / 2, cy - height / 2
        r = math.hypot(dx, dy)
        if r < 40:  # too near the axis: no radial direction
            continue
        c2, s2 = (dx / r) ** 2, (dy / r) ** 2
        if abs(c2 - s2) < 0.5:  # within 30 degrees of a diagonal: the axes cannot be solved
            continue
        W, H = (w / 2) ** 2, (h / 2) ** 2
        a2 = (W * c2 - H * s2) / (c2 - s2)
        b2 = (H * c2 - W * s2) / (c2 - s2)
        if a2 > 0 and b2 > 0:
            out.append((r, math.sqrt(a2 / b2)))
    return out


def fit(samples, width):
    rhos = [i * 0.002 for i in range(1, 2001)]  # rho up to 4: theta up to 76 degrees
    best = None
    for k2 in (0.0, 0.01, 0.02, 0.04, 0.06, 0.08, 0.1):
        for k1_step in range(0, 101):
            k1 = -k1_step * 0.005
            table, ratio = [], []
            for rho in rhos:
                d = rho * (1 + k1 * rho ** 2 + k2 * rho ** 4)
                dd = 1 + 3 * k1 * rho ** 2 + 5 * k2 * rho ** 4
                if dd <= 0 or (table and d <= table[-1]):
                    break  # past where the lens folds over: the model ends here
                table.append(d)
                ratio.append(dd * rho / d * math.sqrt(1 + rho ** 2))
            for fov10 in range(400, 1501, 10):
                f = width / 2 / math.tan(math.radians(fov10 / 20))
                errors = []
                for r, measured in samples:
                    i = bisect.bisect_left(table, r / f)
                    if i >= len(table):
                        errors.append(2.0)  # beyond the model's reach: a large error
                        continue
                    errors.append(abs(math.log(measured / ratio[i])))
                score = statistics.median(errors)
                if best is None or score < best[0]:
                    best = (score, fov10 / 10, k1, k2, f, table, rhos)
    return best


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("export")
    p.add_argument("--size", default="608x800", help="the frames' WxH")
    p.add_argument("--min-side", type=int, default=12, help="smallest ball box side used, px")
    a = p.parse_args()
    width, height = map(int, a.size.split("x"))
    balls = read_balls(a.export, a.min_side)
    samples = radial_ratios(balls, width, height)
    if len(samples) < 20:
        sys.exit(f"{a.export}: only {len(samples)} usable ball labels; need 20")
    score, fov, k1, k2, f, table, rhos = fit(samples, width)
    edge = math.hypot(width / 2, height / 2) / f
    i = bisect.bisect_left(table, edge)
    reach = math.degrees(math.atan(rhos[min(i, len(rhos) - 1)]))
    # The pinhole's best, for comparison.
    f0_best = min(
        (statistics.median(abs(math.log(m / math.sqrt(1 + (r / (width / 2 / math.tan(math.radians(v / 2)))) ** 2)))
                           for r, m in samples), v)
        for v in range(40, 151))
    print(f"{len(balls)} ball labels, {len(samples)} usable (side >= {a.min_side} px, off-axis, off-diagonal)")
    print(f"fit: horizontal_fov_deg {fov}, k1 {k1:.3f}, k2 {k2:.3f} (focal {f:.1f} px); "
          f"median |log ratio error| {score:.3f}")
    print(f"the corners of the frame are {reach:.0f} degrees off the axis")
    print(f"best pinhole (k1 = k2 = 0): fov {f0_best[1]}, median |log ratio error| {f0_best[0]:.3f}")
    # The spread: the same fit on each recording year's balls alone.
    for year in sorted({b[4][:4] for b in balls}):
        part = radial_ratios([b for b in balls if b[4].startswith(year)], width, height)
        if len(part) >= 20:
            s, v, c1, c2, *_ = fit(part, width)
            print(f"  {year} alone ({len(part)} balls): fov {v}, k1 {c1:.3f}, k2 {c2:.3f}; error {s:.3f}")


if __name__ == "__main__":
    main()
