#!/usr/bin/env python3
"""Open a Rerun recording in the native viewer under Xvfb, take a screenshot, and print
pixel statistics of its 3-D view as JSON:

    {"png": "shot.png", "width": 2400, "height": 1520,
     "region": [x0, y0, x1, y1],       # the 3-D view's part of the window (the layout's)
     "distinct_colours": 1234,          # in the region, quantised to 5 bits a channel
     "background_share": 0.71,          # pixels of the region's most common colour
     "vehicle_pixels": 5120}            # pixels of the vehicle's colours (surfaces, rotors, thrust)

The viewer is the `rerun` binary of the rerun-sdk wheel (what `python -m rerun` runs),
rendered with Mesa's Vulkan software driver (`xvfb-run`, Debian's xvfb and
mesa-vulkan-drivers):

    xvfb-run -a -s "-screen 0 1280x800x24" rerun FILE.rrd --new --renderer vulkan \\
        --window-size 1200x760 --screenshot-to shot.png

Rerun 0.36.3 exits 102 after writing the screenshot ("Failed to take store hub"): the PNG is
judged, not the exit code. Exit 3 when no PNG was written (no Xvfb, no Vulkan driver).

    python3 tools/rrd_screenshot.py flight.rrd --out shot.png [--timeout 240]
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys

# The layout (src/view/blueprint.rs): the 3-D view is the left 3/5 of the viewport, the
# upper 4/5 of that column; the viewer's own top bar and time panel take the rest.
SCENE = (0.0, 0.06, 0.60, 0.62)


def vehicle_colour(r, g, b):
    """The surfaces' orange, the rotors' blue and the thrust arrows' red, lit or not."""
    orange = r > 150 and 60 < g < 190 and b < 90 and r - b > 100
    blue = b > 150 and r < 150 and b - r > 60
    red = r > 150 and g < 110 and b < 110
    return orange or blue or red


def viewer():
    """The viewer binary of the rerun-sdk wheel (`python -m rerun` runs it as a child,
    which a kill of the Python would leave running)."""
    import rerun_cli

    return os.path.join(os.path.dirname(rerun_cli.__file__), "rerun")


def stats(png):
    from PIL import Image

    im = Image.open(png).convert("RGB")
    w, h = im.size
    box = (int(SCENE[0] * w), int(SCENE[1] * h), int(SCENE[2] * w), int(SCENE[3] * h))
    region = im.crop(box)
    counts = {}
    vehicle = 0
    for r, g, b in region.getdata():
        key = (r >> 3, g >> 3, b >> 3)
        counts[key] = counts.get(key, 0) + 1
        if vehicle_colour(r, g, b):
            vehicle += 1
    total = max(1, region.size[0] * region.size[1])
    return {"png": png, "width": w, "height": h, "region": list(box),
            "distinct_colours": len(counts),
            "background_share": max(counts.values()) / total if counts else 1.0,
            "vehicle_pixels": vehicle}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rrd")
    ap.add_argument("--out", required=True, help="the PNG to write")
    ap.add_argument("--timeout", type=float, default=240.0)
    ap.add_argument("--stats-only", action="store_true", help="only measure --out, an existing PNG")
    args = ap.parse_args()
    if not args.stats_only:
        if shutil.which("xvfb-run") is None:
            print("rrd_screenshot: no xvfb-run (apt-get install xvfb mesa-vulkan-drivers)",
                  file=sys.stderr)
            sys.exit(3)
        if os.path.exists(args.out):
            os.remove(args.out)
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x800x24", viewer(), args.rrd, "--new",
               "--renderer", "vulkan", "--window-size", "1200x760", "--screenshot-to", args.out]
        env = dict(os.environ, RERUN_ANALYTICS="false")
        # a session of its own, so that a timeout ends Xvfb and the viewer with xvfb-run
        p = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            p.wait(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"rrd_screenshot: the viewer did not finish in {args.timeout} s", file=sys.stderr)
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
        if not os.path.exists(args.out):
            print("rrd_screenshot: the viewer wrote no screenshot (no Vulkan driver? "
                  "apt-get install mesa-vulkan-drivers)", file=sys.stderr)
            sys.exit(3)
    json.dump(stats(args.out), sys.stdout)
    print()


if __name__ == "__main__":
    main()
