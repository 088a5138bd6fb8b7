#!/usr/bin/env python3
"""Compare the path a sixdof recording holds (`sixdof run --rrd`: the plant's true position,
local NED at home) with PX4's EKF2 estimate in the same flight's ULog
(`vehicle_local_position`: x, y, z in NED from the EKF's origin), and print the figures.

Times: PX4 in lockstep takes its clock from the plant's HIL_SENSOR time, so the ULog's
`timestamp` (us) is the plant's simulated time of the session; the recording's `sim_time`
is the same clock. Each ULog sample is compared with the recording's sample nearest in time
(50 per second by default: within 10 ms), over the samples where the EKF's position is
valid (`xy_valid`, `z_valid`). The EKF's origin is its first GPS fix: at home for a vehicle
that starts there, so x and y compare directly; the vertical is compared also with its
mean offset removed (the EKF's origin height is the baro's, not the truth's).

    python3 tools/rrd_vs_ulog.py flight.rrd flight.ulg [--json]

Prints the pairs compared, the horizontal and vertical RMS and maximum differences, m.
"""

import argparse
import bisect
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def rrd_path(rrd, vehicle=None):
    """[(t_s, north, east, down)] from tools/rrd_check.py."""
    cmd = [sys.executable, os.path.join(HERE, "rrd_check.py"), rrd]
    if vehicle:
        cmd += ["--vehicle", vehicle]
    doc = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return [(p[0] / 1e9, p[1], p[2], p[3]) for p in doc["position"]]


def ulog_path(ulg):
    """[(t_s, x, y, z)] of vehicle_local_position where the EKF says it is valid."""
    from pyulog import ULog

    log = ULog(ulg, ["vehicle_local_position"])
    d = log.get_dataset("vehicle_local_position").data
    out = []
    for k in range(len(d["timestamp"])):
        if d["xy_valid"][k] and d["z_valid"][k]:
            out.append((d["timestamp"][k] / 1e6, float(d["x"][k]), float(d["y"][k]),
                        float(d["z"][k])))
    return out


def compare(rrd, ulg, vehicle=None, tol_s=0.011):
    truth = rrd_path(rrd, vehicle)
    ekf = ulog_path(ulg)
    times = [t for t, *_ in truth]
    pairs = []
    for t, x, y, z in ekf:
        i = bisect.bisect_left(times, t)
        best = min((j for j in (i - 1, i) if 0 <= j < len(times)),
                   key=lambda j: abs(times[j] - t), default=None)
        if best is not None and abs(times[best] - t) <= tol_s:
            _, n, e, dn = truth[best]
            pairs.append((x - n, y - e, z - dn))
    if not pairs:
        return {"pairs": 0, "rrd_samples": len(truth), "ekf_samples": len(ekf)}
    h = [math.hypot(a, b) for a, b, _ in pairs]
    v = [c for _, _, c in pairs]
    mean_v = sum(v) / len(v)
    return {
        "pairs": len(pairs),
        "rrd_samples": len(truth),
        "ekf_samples": len(ekf),
        "horizontal_rms_m": math.sqrt(sum(x * x for x in h) / len(h)),
        "horizontal_max_m": max(h),
        "vertical_rms_m": math.sqrt(sum(x * x for x in v) / len(v)),
        "vertical_max_m": max(abs(x) for x in v),
        "vertical_mean_offset_m": mean_v,
        "vertical_rms_about_offset_m": math.sqrt(sum((x - mean_v) ** 2 for x in v) / len(v)),
        "path_length_m": sum(math.dist(truth[k][1:], truth[k + 1][1:])
                             for k in range(len(truth) - 1)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rrd")
    ap.add_argument("ulg")
    ap.add_argument("--vehicle", help="the vehicle's name in /vehicle/NAME (default: the first)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = compare(args.rrd, args.ulg, args.vehicle)
    if args.json:
        print(json.dumps(r))
    else:
        for k, v in r.items():
            print(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}")
    return 0 if r["pairs"] > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
