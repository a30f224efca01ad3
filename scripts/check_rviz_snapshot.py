#!/usr/bin/python3
"""check_rviz_snapshot.py PNG [--json OUT] [--num-uavs N]: rviz drew the flight's markers.

Reads a screenshot of rviz (scripts/rviz_snapshot.sh, config/swarm_teleop.rviz) and checks its
CONTENT, not that a file exists:
  1. the 3D render area: the largest rectangle that is not rviz's light-grey/white Qt chrome
     (at least 20 % of the screenshot);
  2. enough coloured pixels in it (>= 1 % of the area). The empty scene is neutral grey only:
     the background 48;48;48, the grid 160;160;164 at alpha 0.5 and the translucent grey floor;
  3. each UAV's colour from viz_node's palette (nodes/viz_node.cpp kPalette; disc, label, trail),
     >= 60 pixels each, and a solid patch of it (a 3x3 erosion leaves >= 4 pixels: the disc,
     not only the 1-2 px label strokes or the trail);
  4. the wall colour (viz_node's obstacles, 0.62;0.58;0.52 at alpha 0.85) on >= 0.5 % of the area.
Colours are matched by direction in RGB (the angle between the pixel's and the reference's
RGB vectors), which is unchanged by the lighting's brightness factor; each coloured pixel goes
to its nearest reference, the marker colours that are not checked (edges green/yellow/red,
tau magenta, f_h cyan) included, so that f_h's cyan (2.2 deg from uav4's) is not counted
for uav4.
Prints every figure; exits 0 when all checks pass, 1 when one fails (the empty scene must fail:
scripts/rviz_snapshot.sh --empty and test/scripts/test_ros_flight.sh), 2 on usage error.
"""
import argparse
import json
import sys

import numpy as np
from PIL import Image

# adapters::uavPaletteColour (src/adapters/viz_geometry.cpp; uav i = entry i-1), kept in step by hand: a changed palette makes
# this check fail, which is the point.
PALETTE = [(0.12, 0.47, 0.71), (1.00, 0.50, 0.05), (0.58, 0.40, 0.74), (0.09, 0.75, 0.81),
           (0.89, 0.47, 0.76), (0.55, 0.34, 0.29), (0.74, 0.74, 0.13), (0.22, 0.22, 0.58)]
WALL = (0.62, 0.58, 0.52)
# Other marker colours: references only so that their pixels are not given to a UAV.
DISTRACTORS = {"edge_green": (0.0, 1.0, 0.0), "edge_yellow": (1.0, 1.0, 0.0), "edge_red": (1.0, 0.0, 0.0),
               "edge_orange": (1.0, 0.5, 0.0), "tau_magenta": (0.9, 0.1, 0.9), "f_h_cyan": (0.1, 0.9, 0.9)}

MIN_AREA_FRAC = 0.20       # the render area, of the screenshot
MIN_CONTENT_FRAC = 0.01    # coloured pixels, of the render area
MIN_UAV_PX = 60            # pixels of each UAV colour
MIN_UAV_SOLID_PX = 4       # of them left by a 3x3 erosion
MIN_WALL_FRAC = 0.005      # wall-coloured pixels, of the render area
UAV_ANGLE_DEG = 5.0        # colour direction tolerance (shading, antialiasing)
UAV_MIN_CHROMA = 20        # max - min channel: the UAV colours are saturated
WALL_ANGLE_DEG = 2.5       # the wall's beige is only 4 deg from neutral grey
WALL_MIN_CHROMA = 6
CONTENT_MIN_CHROMA = 6     # "coloured": anything that is not neutral grey


def longest_run(mask):
    """(start, stop) of the longest run of True in a 1-D mask, (0, 0) if none."""
    best, start = (0, 0), None
    for i, v in enumerate(list(mask) + [False]):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    return best


def render_area(img):
    """Bounding box (x0, y0, x1, y1) of the 3D view: rviz's chrome (panels, toolbar, time bar)
    is light neutral grey or white with thin dark text; the render area is dark and coloured."""
    mn, mx = img.min(axis=2), img.max(axis=2)
    chrome = (mn >= 200) & (mx - mn < 12)
    rows = longest_run((~chrome).mean(axis=1) > 0.5)
    cols = longest_run((~chrome[rows[0]:rows[1]]).mean(axis=0) > 0.9)
    rows2 = longest_run((~chrome[:, cols[0]:cols[1]]).mean(axis=1) > 0.9)
    return cols[0], rows2[0], cols[1], rows2[1]


def erode3(mask):
    out = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out &= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    out[0, :] = out[-1, :] = False
    out[:, 0] = out[:, -1] = False
    return out


def analyse(path, num_uavs):
    img = np.asarray(Image.open(path).convert("RGB")).astype(np.int32)
    h, w, _ = img.shape
    x0, y0, x1, y1 = render_area(img)
    res = {"png": path, "size": [w, h], "render_area": [x0, y0, x1, y1], "checks": []}

    def check(name, value, limit, ok):
        res["checks"].append({"name": name, "value": value, "limit": limit, "ok": bool(ok)})

    area = (x1 - x0) * (y1 - y0)
    check("render_area_frac", round(area / float(w * h), 4), MIN_AREA_FRAC, area >= MIN_AREA_FRAC * w * h)
    if area < MIN_AREA_FRAC * w * h:
        res["ok"] = False
        return res
    sub = img[y0:y1, x0:x1]
    flat = sub.reshape(-1, 3)
    colours, counts = np.unique(flat, axis=0, return_counts=True)
    bg = colours[counts.argmax()]
    res["background"] = {"rgb": [int(c) for c in bg], "frac": round(counts.max() / float(area), 4)}

    mn, mx = sub.min(axis=2), sub.max(axis=2)
    chroma = mx - mn
    content = chroma >= CONTENT_MIN_CHROMA
    res["content_px"] = int(content.sum())
    check("content_frac", round(content.sum() / float(area), 4), MIN_CONTENT_FRAC,
          content.sum() >= MIN_CONTENT_FRAC * area)

    # Nearest reference colour by angle, for every pixel.
    names = ["uav%d" % (i + 1) for i in range(num_uavs)] + ["wall"] + list(DISTRACTORS)
    refs = [PALETTE[i % len(PALETTE)] for i in range(num_uavs)] + [WALL] + list(DISTRACTORS.values())
    ref = np.array(refs, dtype=float)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    v = sub.astype(float)
    norm = np.linalg.norm(v, axis=2)
    unit = v / np.maximum(norm, 1e-9)[..., None]
    ang = np.degrees(np.arccos(np.clip(np.einsum("hwc,kc->hwk", unit, ref), -1.0, 1.0)))
    nearest, nearest_ang = ang.argmin(axis=2), ang.min(axis=2)

    res["uavs"] = {}
    for i in range(num_uavs):
        m = (nearest == i) & (nearest_ang < UAV_ANGLE_DEG) & (chroma >= UAV_MIN_CHROMA) & (mx >= 40)
        px, solid = int(m.sum()), int(erode3(m).sum())
        entry = {"ref_rgb255": [int(round(255 * c)) for c in refs[i]], "px": px, "solid_px": solid}
        if px:
            ys, xs = np.nonzero(m)
            entry["centroid_xy"] = [int(xs.mean()) + x0, int(ys.mean()) + y0]
        res["uavs"][names[i]] = entry
        check("%s_px" % names[i], px, MIN_UAV_PX, px >= MIN_UAV_PX)
        check("%s_solid_px" % names[i], solid, MIN_UAV_SOLID_PX, solid >= MIN_UAV_SOLID_PX)
    k = num_uavs
    wall = (nearest == k) & (nearest_ang < WALL_ANGLE_DEG) & (chroma >= WALL_MIN_CHROMA) & \
           (sub[..., 0] >= sub[..., 1]) & (sub[..., 1] >= sub[..., 2])
    res["wall_px"] = int(wall.sum())
    check("wall_frac", round(wall.sum() / float(area), 4), MIN_WALL_FRAC, wall.sum() >= MIN_WALL_FRAC * area)
    res["other_px"] = {n: int(((nearest == j) & (nearest_ang < UAV_ANGLE_DEG) & (chroma >= UAV_MIN_CHROMA)).sum())
                       for j, n in enumerate(names) if j > k}
    res["ok"] = all(c["ok"] for c in res["checks"])
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--num-uavs", type=int, default=4)
    a = ap.parse_args()
    if not 1 <= a.num_uavs <= 64:
        ap.error("--num-uavs must be in [1, 64]")
    try:
        res = analyse(a.png, a.num_uavs)
    except (OSError, ValueError) as e:
        print("check_rviz_snapshot: cannot read %s: %s" % (a.png, e))
        return 1
    x0, y0, x1, y1 = res["render_area"]
    print("check_rviz_snapshot: %s %dx%d, render area x %d..%d y %d..%d (%dx%d)"
          % (a.png, res["size"][0], res["size"][1], x0, x1, y0, y1, x1 - x0, y1 - y0))
    if "background" in res:
        print("  background %s on %.1f %% of the area, coloured pixels %d, wall %d"
              % (tuple(res["background"]["rgb"]), 100 * res["background"]["frac"], res["content_px"], res["wall_px"]))
        for n, u in res["uavs"].items():
            print("  %-5s rgb %-15s %6d px, %5d solid, at %s" % (n, tuple(u["ref_rgb255"]), u["px"], u["solid_px"],
                                                                 u.get("centroid_xy", "-")))
        print("  other marker colours: %s" % ", ".join("%s %d" % kv for kv in res["other_px"].items()))
    for c in res["checks"]:
        print("  %-16s %10s  (limit >= %s)%s" % (c["name"], c["value"], c["limit"], "" if c["ok"] else "  <-- FAILED"))
    print("check_rviz_snapshot: %s" % ("OK" if res["ok"] else "FAILED"))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0 if res["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
