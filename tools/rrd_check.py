#!/usr/bin/env python3
"""Read a sixdof Rerun recording (`sixdof fly|run --rrd FILE`, `sixdof view LOG --rrd FILE`)
back with the Rerun SDK and print what it holds, as JSON on standard output:

    {"recordings": 1, "blueprints": 1,
     "entities": {"/vehicle/quadx/body": 1001, ...},   # rows on the sim_time timeline
     "static": ["/", "/world/ground", ...],              # entities logged once, static
     "position": [[t_ns, north, east, down], ...],       # /vehicle/<name>/series/position
     "quaternion": [[t_ns, q0, q1, q2, q3], ...],        # .../series/quaternion
     "body": [[t_ns, x, y, z, qx, qy, qz, qw], ...],     # .../body Transform3D (float32)
     "events": [[t_ns, "text"], ...]}                    # .../events TextLog

`sim_time` is in nanoseconds of simulated time. With --vehicle NAME the vehicle's entities
are those under /vehicle/NAME (default: the first vehicle found).

    python3 tools/rrd_check.py flight.rrd [--vehicle quadx] [--summary]

Exit 2 when the file holds no recording (or Rerun is not installed: pip install -r
tools/requirements.txt).
"""

import argparse
import json
import sys


def load(path):
    try:
        import pyarrow as pa
        from rerun.experimental import RrdReader
    except ImportError as exc:  # pragma: no cover - depends on the environment
        print(f"rrd_check: the Rerun SDK is not installed ({exc}); "
              "pip install -r tools/requirements.txt", file=sys.stderr)
        sys.exit(2)
    reader = RrdReader(path)
    recordings = reader.recordings()
    if not recordings:
        print(f"rrd_check: {path} holds no recording", file=sys.stderr)
        sys.exit(2)
    out = {"recordings": len(recordings), "blueprints": len(reader.blueprints()),
           "entities": {}, "static": [], "position": [], "quaternion": [], "body": [],
           "events": []}
    rows = {}
    for chunk in reader.stream(store=recordings[0]):
        path_ = chunk.entity_path
        batch = chunk.to_record_batch()
        if chunk.is_static or "sim_time" not in batch.schema.names:
            if path_ not in out["static"]:
                out["static"].append(path_)
            continue
        times = batch.column("sim_time").cast(pa.int64()).to_pylist()
        out["entities"][path_] = out["entities"].get(path_, 0) + len(times)
        names = batch.schema.names
        for k, t in enumerate(times):
            rows.setdefault(path_, []).append((t, {n: batch.column(n)[k].as_py()
                                                   for n in names
                                                   if n.split(":")[0] in
                                                   ("Scalars", "Transform3D", "TextLog")}))
    return out, rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rrd")
    ap.add_argument("--vehicle", help="the vehicle's name in /vehicle/NAME (default: the first)")
    ap.add_argument("--summary", action="store_true",
                    help="print one line per entity instead of the JSON")
    args = ap.parse_args()
    out, rows = load(args.rrd)
    vehicles = sorted({p.split("/")[2] for p in out["entities"] if p.startswith("/vehicle/")})
    name = args.vehicle or (vehicles[0] if vehicles else None)
    if name is not None:
        base = f"/vehicle/{name}"
        for t, r in sorted(rows.get(f"{base}/series/position", [])):
            out["position"].append([t] + list(r["Scalars:scalars"]))
        for t, r in sorted(rows.get(f"{base}/series/quaternion", [])):
            out["quaternion"].append([t] + list(r["Scalars:scalars"]))
        for t, r in sorted(rows.get(f"{base}/body", []), key=lambda x: x[0]):
            tr = r.get("Transform3D:translation") or [[float("nan")] * 3]
            q = r.get("Transform3D:quaternion") or [[float("nan")] * 4]
            out["body"].append([t] + list(tr[0]) + list(q[0]))
        for t, r in sorted(rows.get(f"{base}/events", []), key=lambda x: x[0]):
            for text in r.get("TextLog:text") or []:
                out["events"].append([t, text])
    if args.summary:
        print(f"{args.rrd}: {out['recordings']} recording(s), {out['blueprints']} blueprint(s)")
        for p in out["static"]:
            print(f"  static  {p}")
        for p, n in sorted(out["entities"].items()):
            print(f"  {n:7d}  {p}")
        for t, text in out["events"]:
            print(f"  event at {t / 1e9:.3f} s: {text}")
    else:
        json.dump(out, sys.stdout)
        print()


if __name__ == "__main__":
    main()
