#!/usr/bin/env python3
"""Flight campaigns: N SITL flights of one mission, each in a dispersed world, scheduled with
Ray, scored into one table (runs.parquet, runs.csv) and a report (report.html).

    tools/campaign.py SPEC.toml --out DIR [--jobs J | --address ADDR] [--only I[,I...]]
                      [--px4-build DIR] [--ardupilot DIR] [--sixdof BIN]
    tools/campaign.py batch CAMPAIGN.toml --shards N --out DIR [--jobs J | --address ADDR]
                      [--threads T] [--sixdof BIN]
    tools/campaign.py report DIR

Flights. The spec file (TOML; docs/campaigns.md lists every key with its unit) names the
runner, the mission options, the number of flights, the campaign seed and the dispersions
(uniform [lo, hi], normal {mean, sigma}, a list, or a fixed number) of simulation parameters
(docs/params.md) and vehicle keys (`mass_scale`). Flight i's values and plant seed are a pure
function of (campaign seed, i): SHA-256 of the two (docs/campaigns.md, Draws), so `--only I`
flies flight I again with the same world. Each flight has a directory DIR/runs/NNNN with its
world file (the base world plus the flight's `[params]` and `[vehicle] mass_scale`), the
flight script's output and logs. Runners:

* `px4`: tools/px4_sitl_flight.py (needs `--px4-build`), in a network and PID namespace of
  its own (`unshare`, only loopback): every PX4 sends its ground-station MAVLink to
  127.0.0.1:14550, so flights side by side each need their own loopback; the PID namespace
  takes PX4 and the plant down with the flight whatever way it ends. PX4 also takes a lock
  file and a socket named after its instance in /tmp, so each flight on a machine gets the
  lowest instance number no other flight there holds;
* `ardupilot`: tools/ardupilot_sitl_flight.py (needs `--ardupilot`), in the same namespaces;
* `standin`: `sixdof run --speed max` and tools/autopilot_standin.py's quad-X hover, on
  instance `instance_base + i` (TCP 4560 + that), scored from the plant's CSV (truth).

Every flight is one Ray task (`cpus_per_flight` CPUs): `ray.init()` on this machine with
`--jobs J` CPUs (default: all), or `--address ADDR` to join a running Ray cluster (`auto`:
the one `ray start` made here). A lone flight (`--only I`, no `--address`) is flown in this
process, without Ray. A flight that fails, times out or crashes is a row with its outcome;
the table is rewritten after every flight, so an interrupted campaign keeps what it flew.

Batch. `batch` runs `sixdof batch CAMPAIGN.toml --shard I/N --out DIR/shard-I [--jobs T]`
for I = 0..N-1 as Ray tasks (T CPUs each), then `sixdof batch CAMPAIGN.toml --merge
DIR/shard-0 ... --out DIR`: DIR/runs.parquet and DIR/runs.csv, sorted by `run`.

Modules beside this file: campaign_spec.py (the spec file, the draws, the world files),
campaign_flight.py (one flight, what a Ray task runs) and campaign_report.py (the table
and the report).

Exit codes: 0 every flight passed (batch: every shard exited 0 and the merge holds every
run), 1 some did not, 2 a bad spec or option (the message names file:line: key), 4 Ray or pyarrow missing.
"""

import argparse
import datetime
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from campaign_flight import _child_setup, fly, script_args  # noqa: E402
from campaign_report import write_report, write_table, report_again  # noqa: E402
from campaign_spec import (SpecError, check_world_with_plant, flight_seed,  # noqa: E402
                           flight_values, load_spec, world_text)


# ---- the campaign ----------------------------------------------------------------------------

def import_ray():
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
        import pyarrow  # noqa: F401
    except ImportError as exc:
        print(f"campaign: {exc}; pip install -r tools/requirements.txt", file=sys.stderr)
        sys.exit(4)
    return ray


def start_ray(ray, args):
    # A task's function goes to its worker by reference to its module (campaign_flight.fly,
    # and what campaign.py's own tasks call): the worker imports them from tools/, first on
    # its PYTHONPATH (the cluster's own after it).
    env = {"env_vars": {"PYTHONPATH": HERE + os.pathsep + "${PYTHONPATH}"}}
    if args.address:
        ray.init(address=args.address, log_to_driver=False, logging_level="warning",
                 runtime_env=env)
    else:
        ray.init(num_cpus=args.jobs or os.cpu_count(), include_dashboard=False,
                 log_to_driver=False, logging_level="warning",
                 object_store_memory=100 * 1024 * 1024, runtime_env=env)
    return ray.cluster_resources().get("CPU", 0)


def run_campaign(args):
    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        print(f"campaign: {exc}", file=sys.stderr)
        return 2
    runner = spec["runner"]
    sixdof = os.path.abspath(args.sixdof)
    if not os.path.isfile(sixdof):
        print(f"campaign: no sixdof binary at {sixdof} (cargo build --release)", file=sys.stderr)
        return 2
    if runner == "px4" and not args.px4_build:
        print("campaign: the px4 runner needs --px4-build DIR (build/px4_sitl_default)",
              file=sys.stderr)
        return 2
    if runner == "ardupilot" and not args.ardupilot:
        print("campaign: the ardupilot runner needs --ardupilot DIR (a SITL-built checkout)",
              file=sys.stderr)
        return 2
    if args.px4_build and not os.path.isfile(os.path.join(args.px4_build, "bin", "px4")):
        print(f"campaign: no PX4 build at {args.px4_build} (need bin/px4)", file=sys.stderr)
        return 2
    runs = list(range(spec["flights"]))
    if args.only:
        try:
            only = sorted({int(x) for x in args.only.split(",")})
        except ValueError:
            print(f"campaign: --only takes flight numbers (I or I,J,...), not {args.only!r}",
                  file=sys.stderr)
            return 2
        bad = [i for i in only if not 0 <= i < spec["flights"]]
        if bad:
            print(f"campaign: --only {bad[0]}: the campaign has flights 0..{spec['flights'] - 1}",
                  file=sys.stderr)
            return 2
        runs = only
    try:
        check_world_with_plant(spec, sixdof)
    except SpecError as exc:
        print(f"campaign: {exc}", file=sys.stderr)
        return 2
    out = os.path.abspath(args.out)
    os.makedirs(os.path.join(out, "runs"), exist_ok=True)
    meta = {"spec": spec["path"], "out": out, "runner": runner, "flights": spec["flights"],
            "seed": spec["seed"], "description": spec["description"],
            "columns": spec["columns"],
            "kinds": {n: d["kind"] for n, d in spec["dispersions"].items()},
            "forms": {n: list(map(str, d["form"])) for n, d in spec["dispersions"].items()},
            "px4_build": os.path.abspath(args.px4_build) if args.px4_build else None,
            "ardupilot": os.path.abspath(args.ardupilot) if args.ardupilot else None,
            "sixdof": sixdof, "only": runs if args.only else None,
            "started": datetime.datetime.now().isoformat(timespec="seconds")}
    jobs = []
    for i in runs:
        values = flight_values(spec, i)
        jobs.append({"run": i, "values": values, "seed": flight_seed(spec["seed"], i),
                     "world_text": world_text(spec, i, values), "runner": runner,
                     "mission": spec["mission"], "script_args": script_args(spec),
                     "run_dir": os.path.join(out, "runs", f"{i:04d}"),
                     "run_rel": os.path.join("runs", f"{i:04d}"),
                     "timeout_s": spec["timeout_s"], "sixdof": sixdof,
                     "px4_build": meta["px4_build"], "ardupilot": meta["ardupilot"],
                     "instance_base": spec["instance_base"],
                     "nice": os.getpriority(os.PRIO_PROCESS, 0)})
    if runner == "standin":
        m = spec["mission"]
        for j in jobs:
            j["script_args"] = script_args(spec) + [
                a for k, flag in (("target_alt_m", "--target-alt"), ("duration_s", "--duration"),
                                  ("tol_m", "--tol"))
                if k not in spec["mission"] for a in (flag, str(m[k]))]
    rows = []
    t0 = time.monotonic()

    def done(row):
        rows.append(row)
        print(f"campaign: flight {row['run']}: {row['outcome']} ({row['wall_s']:.0f} s) "
              + ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                          for k, v in row.items()
                          if k in ("hold_alt_err_max_m", "hold_pos_err_max_m",
                                   "att_err_rms_deg", "real_time_factor") and v is not None),
              flush=True)
        write_table(rows, meta, out)

    if len(jobs) == 1 and not args.address:
        import pyarrow  # noqa: F401  (the table needs it; fail before the flight, not after)
        meta["scheduler"] = "this process (one flight)"
        print(f"campaign: flight {jobs[0]['run']} alone, in this process", flush=True)
        done(fly(jobs[0]))
    else:
        ray = import_ray()
        cpus = start_ray(ray, args)
        at_once = int(cpus // spec["cpus_per_flight"])
        meta["scheduler"] = (f"Ray at {args.address}" if args.address else "Ray, local") + \
            f": {cpus:g} CPUs, {spec['cpus_per_flight']:g} per flight, {at_once} at once"
        print(f"campaign: {len(jobs)} {runner} flights; {meta['scheduler']}", flush=True)
        task = ray.remote(fly).options(num_cpus=spec["cpus_per_flight"], max_retries=0)
        pending = {task.remote(j): j for j in jobs}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                job = pending.pop(ref)
                try:
                    row = ray.get(ref)
                except Exception as exc:  # a lost worker or node: the row says so
                    row = {"run": job["run"], **job["values"], "outcome": "error",
                           "pass": False, "seed": job["seed"], "run_dir": job["run_rel"],
                           "message": f"Ray task failed: {type(exc).__name__}: "
                                      f"{str(exc).splitlines()[0][:300]}"}
                done(row)
        ray.shutdown()
    meta["wall_s"] = time.monotonic() - t0
    with open(os.path.join(out, "campaign.json"), "w") as f:
        json.dump(meta, f, indent=1)
    path = write_report(rows, meta, out)
    n_pass = sum(1 for r in rows if r.get("pass"))
    print(f"campaign: {n_pass}/{len(rows)} passed in {meta['wall_s']:.0f} s wall; "
          f"{os.path.join(out, 'runs.parquet')}, {path}", flush=True)
    return 0 if n_pass == len(rows) else 1


# ---- batch: `sixdof batch` in shards ---------------------------------------------------------

def run_shard(sixdof, spec, shard, shards, out, threads, extra, nice):
    """One shard; (shard, exit code, wall s, the tail of its stderr)."""
    t0 = time.monotonic()
    cmd = [sixdof, "batch", spec, "--shard", f"{shard}/{shards}", "--out",
           os.path.join(out, f"shard-{shard}")] + extra
    if threads:
        cmd += ["--jobs", str(threads)]
    r = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL,
                       preexec_fn=lambda: _child_setup(nice))
    return shard, r.returncode, time.monotonic() - t0, (r.stderr or "")[-2000:]


def run_batch(args):
    spec = os.path.abspath(args.spec)
    sixdof = os.path.abspath(args.sixdof)
    if not os.path.isfile(spec):
        print(f"campaign: no campaign file {spec}", file=sys.stderr)
        return 2
    if not os.path.isfile(sixdof):
        print(f"campaign: no sixdof binary at {sixdof} (cargo build --release)", file=sys.stderr)
        return 2
    if args.shards < 1 or args.threads < 0 or args.runs < 0:
        print("campaign: --shards must be >= 1, --threads and --runs >= 0", file=sys.stderr)
        return 2
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    ray = import_ray()
    cpus = start_ray(ray, args)
    print(f"campaign: sixdof batch in {args.shards} shards on Ray ({cpus:g} CPUs)", flush=True)
    t0 = time.monotonic()
    task = ray.remote(run_shard).options(num_cpus=max(args.threads, 1), max_retries=0)
    extra = (["--runs", str(args.runs)] if args.runs else []) + \
        (["--resume"] if args.resume else [])
    nice = os.getpriority(os.PRIO_PROCESS, 0)
    refs = [task.remote(sixdof, spec, i, args.shards, out, args.threads, extra, nice)
            for i in range(args.shards)]
    ok, failed = [], []
    for ref in refs:
        try:
            shard, rc, wall, err = ray.get(ref)
        except Exception as exc:
            print(f"campaign: a shard's Ray task failed: {exc}", file=sys.stderr)
            failed.append(None)
            continue
        print(f"campaign: shard {shard}/{args.shards}: exit {rc} in {wall:.1f} s", flush=True)
        if rc == 0:
            ok.append(shard)
        else:
            failed.append(shard)
            print(f"campaign: shard {shard} stderr:\n{err}", file=sys.stderr)
    ray.shutdown()
    if ok:
        # sixdof batch's own merge: it checks that every shard is of this campaign, writes
        # the table in run order (CSV and Parquet) and names the runs no shard holds
        cmd = [sixdof, "batch", spec, "--merge"] + [os.path.join(out, f"shard-{i}")
                                                     for i in sorted(ok)] + ["--out", out]
        if args.runs:
            cmd += ["--runs", str(args.runs)]
        r = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        print(f"campaign: {(r.stderr or r.stdout).strip()}", flush=True)
        if r.returncode != 0:
            return 1
        print(f"campaign: {len(ok)} shards merged into {os.path.join(out, 'runs.parquet')} and "
              f"runs.csv in {time.monotonic() - t0:.1f} s", flush=True)
    if failed:
        print(f"campaign: {len(failed)} of {args.shards} shards failed: their runs are missing",
              file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    sixdof_default = os.path.join(REPO, "target", "release", "sixdof")
    if argv[:1] == ["batch"]:
        ap = argparse.ArgumentParser(prog="campaign.py batch",
                                     description="sixdof batch in shards, as Ray tasks")
        ap.add_argument("spec", help="campaign file of `sixdof batch`")
        ap.add_argument("--shards", type=int, required=True)
        ap.add_argument("--out", required=True)
        ap.add_argument("--threads", type=int, default=1,
                        help="sixdof batch --jobs per shard (and the Ray CPUs each takes)")
        ap.add_argument("--jobs", type=int, default=0, help="local Ray CPUs (default: all)")
        ap.add_argument("--address", help="join this Ray cluster instead (auto: the local one)")
        ap.add_argument("--runs", type=int, default=0,
                        help="sixdof batch --runs: only runs 0 .. N-1 of the campaign")
        ap.add_argument("--resume", action="store_true",
                        help="sixdof batch --resume: each shard goes on from its journal")
        ap.add_argument("--sixdof", default=sixdof_default)
        return run_batch(ap.parse_args(argv[1:]))
    if argv[:1] == ["report"]:
        ap = argparse.ArgumentParser(prog="campaign.py report",
                                     description="write DIR/report.html again from its table")
        ap.add_argument("dir")
        return report_again(ap.parse_args(argv[1:]))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("spec", help="campaign spec file (TOML; docs/campaigns.md)")
    ap.add_argument("--out", required=True, help="directory of the table, report and runs")
    ap.add_argument("--jobs", type=int, default=0, help="local Ray CPUs (default: all)")
    ap.add_argument("--address", help="join this Ray cluster instead (auto: the local one)")
    ap.add_argument("--only", help="fly only these flights: I or I,J,...")
    ap.add_argument("--px4-build", help="PX4 build directory (build/px4_sitl_default)")
    ap.add_argument("--ardupilot", help="ArduPilot checkout built for SITL")
    ap.add_argument("--sixdof", default=sixdof_default)
    args = ap.parse_args(argv)
    if args.jobs < 0:
        ap.error("--jobs must be >= 0")
    return run_campaign(args)


if __name__ == "__main__":
    sys.exit(main())
