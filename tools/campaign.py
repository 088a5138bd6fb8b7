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

Exit codes: 0 every flight passed (batch: every shard exited 0 and the merge holds every
run), 1 some did not, 2 a bad spec or option (the message names file:line: key), 4 Ray or pyarrow missing.
"""

import argparse
import base64
import csv
import ctypes
import datetime
import hashlib
import html
import io
import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
PARAMS_DOC = os.path.join(REPO, "docs", "params.md")
SCENARIO_DOC = os.path.join(REPO, "docs", "scenario.md")

RUNNERS = ("px4", "ardupilot", "standin")
# Column-name suffixes of the units in docs/params.md (the repository's naming: `_mps`, ...).
UNIT_SUFFIX = {"-": "", "m/s": "mps", "deg": "deg", "m": "m", "mGauss": "mgauss",
               "m/s^2": "mps2", "rad/s": "rps"}
HOME = (47.397742, 8.545594, 488.0)  # PX4's default SITL home, as the flight scripts'
SCORES = ["outcome", "pass", "flight_pass", "ulog_pass", "hold_alt_err_max_m",
          "hold_pos_err_max_m", "att_err_rms_deg", "horiz_err_rms_m", "failsafes",
          "real_time_factor", "wall_s", "exit_code", "seed", "instance", "message", "run_dir"]


class SpecError(Exception):
    """A refused spec or option; the message names file:line: key."""


# ---- the simulation parameters (docs/params.md, checked against the registry) -------------

def sim_params(path=PARAMS_DOC):
    """name -> (unit, min, max, kind) from the table of docs/params.md, which
    tests/params.rs checks row by row against the plant's registry."""
    out = {}
    with open(path) as f:
        for line in f:
            if not line.startswith("| `SIM_"):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            lo, hi = (float(x) for x in cells[3].split(" .. "))
            kind = "number" if cells[2] == "number" else "whole"
            out[cells[0].strip("`")] = (cells[1], lo, hi, kind)
    return out


def vehicle_keys(path=SCENARIO_DOC):
    """name -> (unit, min, max, "number"): the number keys of the `[vehicle]` table of
    docs/scenario.md (mass_scale, inertia_scale), which tests/scenario_docs.rs checks
    against the parser."""
    out, inside = {}, False
    with open(path) as f:
        for line in f:
            if line.startswith("## "):
                inside = line.strip() == "## `[vehicle]`"
            elif inside and line.startswith("| `"):
                cells = [c.strip() for c in line.strip().strip("|").split("|")]
                if cells[1] == "number" and " .. " in cells[4]:
                    lo, hi = (float(x) for x in cells[4].split(" .. "))
                    out[cells[0].strip("`")] = (cells[2], lo, hi, "number")
    return out


def column_name(name, unit):
    suffix = UNIT_SUFFIX.get(unit, re.sub(r"[^a-z0-9]", "", unit.lower()))
    return f"{name}_{suffix}" if suffix else name


# ---- spec file -----------------------------------------------------------------------------

class Locator:
    """Finds the line of a key in a TOML text (tomllib gives none): table headers set the
    current table, `key =` lines (dotted keys too) extend it; a key inside an inline table
    is looked for from its parent's line on."""

    HEADER = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
    KEY = re.compile(r"^\s*((?:[A-Za-z0-9_-]+|\"[^\"]*\")(?:\s*\.\s*(?:[A-Za-z0-9_-]+|\"[^\"]*\"))*)\s*=")

    def __init__(self, path, text):
        self.path = path
        self.lines = text.splitlines()

    @staticmethod
    def _parts(dotted):
        return [p.strip().strip('"') for p in dotted.split(".")]

    def line(self, keys):
        keys = [str(k) for k in keys]
        table = []
        for n, raw in enumerate(self.lines, 1):
            m = self.HEADER.match(raw)
            if m:
                table = self._parts(m.group(1))
                if table == keys:
                    return n
                continue
            m = self.KEY.match(raw)
            if not m:
                continue
            full = table + self._parts(m.group(1))
            if full == keys[:len(full)]:
                if len(full) == len(keys):
                    return n
                want = re.compile(r"(^|[\s{,])" + re.escape(keys[-1]) + r"\s*=")
                for k in range(n - 1, len(self.lines)):
                    if want.search(self.lines[k] if k > n - 1 else raw[m.end():]):
                        return k + 1
                return n
        if len(keys) > 1:
            return self.line(keys[:-1])
        return 1

    def error(self, keys, msg):
        return SpecError(f"{self.path}:{self.line(keys)}: {'.'.join(map(str, keys))}: {msg}")


def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# Mission options per runner: key -> (kind[:constraint], the flight script's flag or None)
MISSION = {
    "px4": {
        "vehicle": ("choice:quad,plane", "--vehicle"),
        "airframe": ("airframe", "--airframe"),
        "alt_m": ("number:pos", "--alt"),
        "side_m": ("number:pos", "--side"),
        "hold_s": ("number:pos", "--hold"),
        "settle_s": ("number:nonneg", "--settle"),
        "hold_alt_tol_m": ("number:pos", "--hold-alt-tol"),
        "hold_pos_tol_m": ("number:pos", "--hold-pos-tol"),
        "alt_plane_m": ("number:pos", "--alt-plane"),
        "cruise_mps": ("number:pos", "--cruise-mps"),
        "min_laps": ("number:nonneg", "--min-laps"),
        "speed": ("number:pos", "--speed"),
        "ready_timeout_s": ("number:pos", "--ready-timeout"),
        "params": ("assignments", "--param"),
    },
    "ardupilot": {
        "vehicle": ("choice:copter,plane", "--vehicle"),
        "airframe": ("airframe", "--airframe"),
        "alt_m": ("number:pos", "--alt"),
        "hold_s": ("number:pos", "--hold"),
        "settle_s": ("number:nonneg", "--settle"),
        "hold_alt_tol_m": ("number:pos", "--hold-alt-tol"),
        "hold_pos_tol_m": ("number:pos", "--hold-pos-tol"),
        "alt_plane_m": ("number:pos", "--alt-plane"),
        "speedup": ("number:pos", "--speedup"),
        "ready_timeout_s": ("number:pos", "--ready-timeout"),
        "params": ("assignments", "--param"),
    },
    "standin": {
        "airframe": ("airframe", None),
        "target_alt_m": ("number:pos", "--target-alt"),
        "duration_s": ("number:pos", "--duration"),
        "tol_m": ("number:pos", "--tol"),
        "hold_s": ("number:pos", None),
        "arm_at_s": ("number:nonneg", "--arm-at"),
        "hover_throttle": ("number:pos", "--hover-throttle"),
        "alt_source": ("choice:state,gps,baro", "--alt-source"),
    },
}
STANDIN_DEFAULTS = {"airframe": "quadx", "target_alt_m": 5.0, "duration_s": 20.0, "tol_m": 0.5,
                    "hold_s": 5.0}
TIMEOUT_DEFAULT_S = {"px4": 900.0, "ardupilot": 900.0, "standin": 120.0}
TOP = {
    "runner": "required string: px4, ardupilot or standin",
    "flights": "required whole number >= 1",
    "seed": "required whole number >= 0",
    "description": "string",
    "world": "string: base world file, relative to the spec",
    "timeout_s": "number > 0",
    "cpus_per_flight": "number > 0",
    "instance_base": "whole number >= 0 (standin)",
    "mission": "table",
    "dispersions": "table",
}


def check_mission(loc, runner, mission, spec_dir):
    """The mission table as flight-script arguments (and the stand-in's own options)."""
    table = MISSION[runner]
    opts = dict(STANDIN_DEFAULTS) if runner == "standin" else {}
    for key, v in mission.items():
        where = ["mission", key]
        if key not in table:
            raise loc.error(where, f"unknown key for runner {runner!r}; known: "
                                   + ", ".join(sorted(table)))
        kind = table[key][0]
        if kind.startswith("number"):
            if not _num(v) or not math.isfinite(v):
                raise loc.error(where, f"must be a number, not {v!r}")
            if kind.endswith(":pos") and not v > 0:
                raise loc.error(where, f"must be > 0, not {v}")
            if kind.endswith(":nonneg") and not v >= 0:
                raise loc.error(where, f"must be >= 0, not {v}")
        elif kind.startswith("choice:"):
            choices = kind.split(":", 1)[1].split(",")
            if v not in choices:
                raise loc.error(where, f"must be one of {', '.join(choices)}, not {v!r}")
        elif kind == "airframe":
            if not isinstance(v, str) or not v:
                raise loc.error(where, "must be a built-in airframe name or a file path")
            if v.endswith(".toml") or "/" in v:
                v = os.path.normpath(os.path.join(spec_dir, v))
                if not os.path.isfile(v):
                    raise loc.error(where, f"no airframe file {v}")
        elif kind == "assignments":
            if not isinstance(v, list) or not all(
                    isinstance(a, str) and re.fullmatch(r"[A-Za-z0-9_]+=\S+", a) for a in v):
                raise loc.error(where, 'must be a list of "NAME=VALUE" strings')
        opts[key] = v
    return opts


def check_dispersion(loc, name, d, sim, vehicle):
    """One dispersion, validated: ("fixed", x) | ("uniform", lo, hi) | ("normal", mean,
    sigma, lo, hi) | ("list", [..]), with the parameter's (unit, min, max, kind)."""
    where = ["dispersions", name]
    if name in sim:
        unit, pmin, pmax, kind = sim[name]
    elif name in vehicle:
        unit, pmin, pmax, kind = vehicle[name]
    else:
        raise loc.error(where, "unknown: neither a simulation parameter of docs/params.md nor "
                               "a [vehicle] key of docs/scenario.md (" + ", ".join(vehicle) + ")")

    def value(v, keys, what="value"):
        if not _num(v) or not math.isfinite(v):
            raise loc.error(where + keys, f"{what} must be a number, not {v!r}")
        if not pmin <= v <= pmax:
            raise loc.error(where + keys, f"{what} {v} is outside {name}'s range "
                                          f"{pmin:g} .. {pmax:g}")
        if kind == "whole" and v != int(v):
            raise loc.error(where + keys, f"{name} takes whole numbers, not {v}")
        return v

    if _num(d):
        return ("fixed", value(d, [])), (unit, pmin, pmax, kind)
    if not isinstance(d, dict) or len(d) != 1:
        raise loc.error(where, "must be a number, { uniform = [lo, hi] }, { normal = { mean = "
                               "M, sigma = S[, clip = [lo, hi]] } } or { list = [...] }")
    (form, arg), = d.items()
    if form == "uniform":
        if not isinstance(arg, list) or len(arg) != 2:
            raise loc.error(where + [form], "must be [lo, hi]")
        lo, hi = value(arg[0], [form], "lo"), value(arg[1], [form], "hi")
        if lo > hi:
            raise loc.error(where + [form], f"lo {lo} > hi {hi}")
        return ("uniform", lo, hi), (unit, pmin, pmax, kind)
    if form == "normal":
        if kind != "number":
            raise loc.error(where + [form], f"{name} takes whole numbers: use uniform or list")
        if not isinstance(arg, dict):
            raise loc.error(where + [form], "must be { mean = M, sigma = S[, clip = [lo, hi]] }")
        for k in arg:
            if k not in ("mean", "sigma", "clip"):
                raise loc.error(where + [form, k], "unknown key; known: mean, sigma, clip")
        if "mean" not in arg or "sigma" not in arg:
            raise loc.error(where + [form], "needs mean and sigma")
        mean = value(arg["mean"], [form, "mean"], "mean")
        sigma = arg["sigma"]
        if not _num(sigma) or not sigma >= 0 or not math.isfinite(sigma):
            raise loc.error(where + [form, "sigma"], f"must be a number >= 0, not {sigma!r}")
        clip = arg.get("clip", [pmin, pmax])
        if not isinstance(clip, list) or len(clip) != 2:
            raise loc.error(where + [form, "clip"], "must be [lo, hi]")
        lo = value(clip[0], [form, "clip"], "clip lo")
        hi = value(clip[1], [form, "clip"], "clip hi")
        if lo > hi:
            raise loc.error(where + [form, "clip"], f"lo {lo} > hi {hi}")
        return ("normal", mean, sigma, lo, hi), (unit, pmin, pmax, kind)
    if form == "list":
        if not isinstance(arg, list) or not arg:
            raise loc.error(where + [form], "must be a non-empty list of values")
        return ("list", [value(v, [form], "item") for v in arg]), (unit, pmin, pmax, kind)
    raise loc.error(where + [form], "unknown form; known: uniform, normal, list")


def load_spec(path):
    """The validated spec: a dict of plain values (what the flights and the report need)."""
    path = os.path.abspath(path)
    try:
        with open(path, "rb") as f:
            text = f.read().decode()
    except OSError as exc:
        raise SpecError(f"{path}: {exc.strerror}")
    loc = Locator(path, text)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: {exc}")
    for key in doc:
        if key not in TOP:
            raise loc.error([key], "unknown key; known: " + ", ".join(TOP))
    for key in ("runner", "flights", "seed"):
        if key not in doc:
            raise SpecError(f"{path}:1: {key}: missing ({TOP[key]})")
    runner = doc["runner"]
    if runner not in RUNNERS:
        raise loc.error(["runner"], f"must be one of {', '.join(RUNNERS)}, not {runner!r}")
    for key in ("flights", "seed", "instance_base"):
        v = doc.get(key, 0 if key != "flights" else None)
        if not isinstance(v, int) or isinstance(v, bool) or v < (1 if key == "flights" else 0):
            raise loc.error([key], f"must be a {TOP[key].replace('required ', '')}, not {v!r}")
    if doc["seed"] >= 2 ** 63:
        raise loc.error(["seed"], "must be below 2^63")
    if "instance_base" in doc and runner != "standin":
        raise loc.error(["instance_base"], "only the standin runner takes instance numbers "
                                           "(px4 and ardupilot flights have their own network)")
    if doc.get("instance_base", 0) + doc["flights"] > 4000:
        raise loc.error(["instance_base"], "instance_base + flights must stay below 4000 "
                                           "(TCP ports 4560 + N)")
    for key in ("timeout_s", "cpus_per_flight"):
        if key in doc and (not _num(doc[key]) or not doc[key] > 0):
            raise loc.error([key], f"must be a number > 0, not {doc[key]!r}")
    for key in ("mission", "dispersions"):
        if key in doc and not isinstance(doc[key], dict):
            raise loc.error([key], "must be a table")
    spec_dir = os.path.dirname(path)
    world = None
    if "world" in doc:
        if not isinstance(doc["world"], str):
            raise loc.error(["world"], "must be a file path")
        world = os.path.normpath(os.path.join(spec_dir, doc["world"]))
        try:
            with open(world, "rb") as f:
                base = tomllib.load(f)
        except OSError as exc:
            raise loc.error(["world"], f"cannot read {world}: {exc.strerror}")
        except tomllib.TOMLDecodeError as exc:
            raise loc.error(["world"], f"{world}: {exc}")
    else:
        base = {"initial": {"lat_deg": HOME[0], "lon_deg": HOME[1], "alt_m": HOME[2],
                            "on_ground": True}}
    mission = check_mission(loc, runner, doc.get("mission", {}), spec_dir)
    sim, vehicle = sim_params(), vehicle_keys()
    dispersions, columns = {}, {}
    for name, d in doc.get("dispersions", {}).items():
        form, (unit, pmin, pmax, kind) = check_dispersion(loc, name, d, sim, vehicle)
        dispersions[name] = {"form": form, "unit": unit, "kind": kind,
                             "table": "vehicle" if name in vehicle else "params"}
        columns[name] = column_name(name, unit)
    return {
        "path": path, "runner": runner, "flights": doc["flights"], "seed": doc["seed"],
        "description": doc.get("description", ""), "world": world, "base_world": base,
        "timeout_s": float(doc.get("timeout_s", TIMEOUT_DEFAULT_S[runner])),
        "cpus_per_flight": float(doc.get("cpus_per_flight", 1)),
        "instance_base": doc.get("instance_base", 0), "mission": mission,
        "dispersions": dispersions, "columns": columns,
    }


# ---- draws: a pure function of (campaign seed, flight, name) -------------------------------

def unit_draw(seed, run, name, k):
    """A number in [0, 1): the first 8 bytes of SHA-256("seed/run/name/k"), big-endian,
    over 2^64. Python's own hash() is salted per process; this is not."""
    h = hashlib.sha256(f"{seed}/{run}/{name}/{k}".encode()).digest()
    return int.from_bytes(h[:8], "big") / 2.0 ** 64


def flight_seed(seed, run):
    """The plant's --seed of flight `run` (sensor noise, turbulence): 32 bits of the hash."""
    h = hashlib.sha256(f"{seed}/{run}/seed".encode()).digest()
    return int.from_bytes(h[:4], "big")


def draw(form, kind, seed, run, name):
    f = form[0]
    if f == "fixed":
        return form[1]
    if f == "list":
        items = form[1]
        return items[min(int(unit_draw(seed, run, name, 0) * len(items)), len(items) - 1)]
    if f == "uniform":
        lo, hi = form[1], form[2]
        u = unit_draw(seed, run, name, 0)
        if kind == "whole":
            return int(lo) + min(int(u * (int(hi) - int(lo) + 1)), int(hi) - int(lo))
        return lo + (hi - lo) * u
    # normal, clipped to [lo, hi] (as sixdof batch's `clip`): Box-Muller on draws 0 and 1
    mean, sigma, lo, hi = form[1:]
    u1, u2 = unit_draw(seed, run, name, 0), unit_draw(seed, run, name, 1)
    x = mean + sigma * math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)
    return min(max(x, lo), hi)


def flight_values(spec, run):
    """{name: value} of flight `run`, in the spec's order."""
    out = {}
    for name, d in spec["dispersions"].items():
        v = draw(d["form"], d["kind"], spec["seed"], run, name)
        out[name] = int(v) if d["kind"] == "whole" else float(v)
    return out


# ---- world files -----------------------------------------------------------------------------

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML for {v!r}")


def toml_key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def toml_dump(doc, prefix=""):
    """A TOML text of nested tables, arrays of tables and scalars (what a world holds)."""
    out, tables = [], []
    for k, v in doc.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            out.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v, array in tables:
        name = f"{prefix}{toml_key(k)}"
        for t in (v if array else [v]):
            out.append("")
            out.append(f"[[{name}]]" if array else f"[{name}]")
            body = toml_dump(t, name + ".")
            if body:
                out.append(body)
    return "\n".join(out).strip("\n")


def world_text(spec, run, values):
    doc = json.loads(json.dumps(spec["base_world"]))  # a deep copy of plain values
    for name, v in values.items():
        doc.setdefault(spec["dispersions"][name]["table"], {})[name] = v
    head = [f"# Flight {run} of the campaign {os.path.basename(spec['path'])} (seed "
            f"{spec['seed']}): " + (f"the base world {os.path.basename(spec['world'])}"
                                    if spec["world"] else "PX4's home, on the ground")
            + " with the flight's dispersed values."]
    head += [f"# {name} = {v!r}" for name, v in values.items()]
    return "\n".join(head) + "\n" + toml_dump(doc) + "\n"


def default_airframe(spec):
    m = spec["mission"]
    if "airframe" in m:
        return m["airframe"]
    if spec["runner"] == "standin":
        return "quadx"
    return "plane" if m.get("vehicle") == "plane" else "quadx"


def check_world_with_plant(spec, sixdof):
    """Flight 0's world, as a one-step `sixdof fly` scenario: the plant's own parser refuses
    what `sixdof run --world` would, before any flight starts."""
    text = world_text(spec, 0, flight_values(spec, 0))
    with tempfile.TemporaryDirectory() as tmp:
        scen = os.path.join(tmp, "world-check.toml")
        af = default_airframe(spec)
        with open(scen, "w") as f:
            f.write(f"airframe = {json.dumps(af)}\nduration_s = 0.004\n" + text)
        r = subprocess.run([sixdof, "fly", scen, "--out", os.devnull], capture_output=True,
                           text=True, timeout=60)
    if r.returncode != 0:
        # the message's line numbers are the scenario's: two lines more than the world's
        msg = re.sub(re.escape(scen) + r":(\d+)", lambda m: f"flight 0's world:{int(m[1]) - 2}",
                     (r.stderr or r.stdout).strip()).replace(scen, "flight 0's world")
        raise SpecError(f"{spec['path']}: flight 0's world (base world + its dispersed values) "
                        f"is refused by the plant ({sixdof} fly, exit {r.returncode}):\n{msg}")


# ---- one flight ------------------------------------------------------------------------------

def _child_setup(nice=None):
    """What a flight's process needs, set in the child before exec (a preexec_fn):

    * SIGKILL when the process that started it dies (Linux prctl PR_SET_PDEATHSIG), so a
      flight does not outlive a killed Ray worker;
    * no signal blocked or ignored: a Ray worker blocks SIGINT, and a signal mask outlives
      exec, so PX4 and the plant would never see the SIGINT that stops them cleanly (PX4
      closes its ULog on it);
    * the campaign's niceness (`nice -n 10 tools/campaign.py ...`): Ray starts its workers
      15 nicer than itself (its RAY_worker_niceness), which would put the flights below
      everything else on the machine. Lowering a niceness needs root; without it the
      worker's stays.
    """
    if nice is not None:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, nice)
        except OSError:
            pass
    signal.pthread_sigmask(signal.SIG_SETMASK, [])
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def isolated(cmd):
    """`cmd` in new network and PID namespaces: only loopback, brought up; when the command
    ends (or is killed) every process it started ends with it (the PID namespace's init)."""
    flags = ["--net", "--pid", "--fork", "--kill-child"]
    if os.geteuid() != 0:
        flags.insert(0, "--map-root-user")
    return ["unshare", *flags, "--", "sh", "-c", 'ip link set lo up && exec "$0" "$@"', *cmd]


class InstanceLock:
    """The lowest PX4 instance number no flight on this machine holds: our own flock on
    /tmp/sixdof-campaign-instance-N.lock, and PX4's /tmp/px4_lock-N not locked by a PX4
    (main.cpp's get_server_running; that file and /tmp/px4-sock-N are per machine, not per
    network namespace)."""

    def __init__(self, limit=200):
        import fcntl
        for n in range(limit):
            fd = os.open(f"/tmp/sixdof-campaign-instance-{n}.lock", os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            if self._px4_free(n, fcntl):
                self.n, self.fd = n, fd
                return
            os.close(fd)
        raise RuntimeError(f"no free PX4 instance below {limit} on this machine")

    @staticmethod
    def _px4_free(n, fcntl):
        path = f"/tmp/px4_lock-{n}"
        if not os.path.exists(path):
            return True
        try:
            fd = os.open(path, os.O_RDWR)
        except OSError:
            return False
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError:
            return False
        finally:
            os.close(fd)  # releases the probe's lock

    def release(self):
        os.close(self.fd)


def run_process(cmd, log_path, timeout_s, nice=None, cwd=None):
    """(exit code or None, timed out, wall s): SIGINT to the group at the timeout (the flight
    scripts then stop PX4 and the plant), SIGKILL 60 s later."""
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write("$ " + shlex.join(cmd) + "\n")
        log.flush()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, cwd=cwd, start_new_session=True,
                                preexec_fn=lambda: _child_setup(nice))
        timed_out = False
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            for sig, grace in ((signal.SIGINT, 60), (signal.SIGKILL, 30)):
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    pass
                try:
                    proc.wait(grace)
                    break
                except subprocess.TimeoutExpired:
                    continue
    return proc.returncode, timed_out, time.monotonic() - t0


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _crashed(run_dir):
    try:
        with open(os.path.join(run_dir, "sixdof.log"), errors="replace") as f:
            for line in f:
                if "CRASHED" in line:
                    return line.strip()[-200:]
    except OSError:
        pass
    return None


def _last_line(path, prefix):
    try:
        with open(path, errors="replace") as f:
            lines = [ln.strip() for ln in f if ln.startswith(prefix)]
        return lines[-1][:300] if lines else ""
    except OSError:
        return ""


def ulog_scores(run_dir):
    """ULog figures of tools/ulog_report.py, where the flight left a ULog."""
    import glob
    ulogs = sorted(glob.glob(os.path.join(run_dir, "*.ulg")))
    if not ulogs:
        return {}
    sys.path.insert(0, HERE)
    import ulog_report
    rep = ulog_report.analyse(ulogs[-1])
    t = rep["truth"]
    return {"att_err_rms_deg": t.get("attitude_err_rms_deg"),
            "horiz_err_rms_m": t.get("horiz_err_rms_m"),
            "failsafes": rep.get("failsafe_activations"), "ulog_pass": rep["pass"]}


def standin_scores(run_dir, target_alt, hold_s):
    """Hold figures from the plant's CSV (truth): over the last hold_s of simulated time, the
    largest |height above the start - target| and the largest horizontal distance from the
    window's first position (the stand-in holds altitude and attitude, not position)."""
    rows = []
    with open(os.path.join(run_dir, "sixdof.csv")) as f:
        for r in csv.DictReader(f):
            rows.append((float(r["t_s"]), float(r["north_m"]), float(r["east_m"]),
                         -float(r["down_m"])))
    if not rows:
        return {}
    h0 = rows[0][3]
    win = [r for r in rows if r[0] >= rows[-1][0] - hold_s]
    n0, e0 = win[0][1], win[0][2]
    return {"hold_alt_err_max_m": max(abs(r[3] - h0 - target_alt) for r in win),
            "hold_pos_err_max_m": max(math.hypot(r[1] - n0, r[2] - e0) for r in win)}


def fly(job):
    """One flight; always returns its row (what went wrong is its outcome and message)."""
    t0 = time.monotonic()
    row = {"run": job["run"], **job["values"], "outcome": "error", "pass": False,
           "flight_pass": None, "ulog_pass": None, "hold_alt_err_max_m": None,
           "hold_pos_err_max_m": None, "att_err_rms_deg": None, "horiz_err_rms_m": None,
           "failsafes": None, "real_time_factor": None, "wall_s": None, "exit_code": None,
           "seed": job["seed"], "instance": None, "message": "", "run_dir": job["run_rel"]}
    lock = None
    try:
        run_dir = job["run_dir"]
        os.makedirs(run_dir, exist_ok=True)
        world = os.path.join(run_dir, "world.toml")
        with open(world, "w") as f:
            f.write(job["world_text"])
        runner, m = job["runner"], job["mission"]
        py = sys.executable
        summary_path = os.path.join(run_dir, "summary.json")
        if os.path.exists(summary_path):
            os.remove(summary_path)
        if runner in ("px4", "ardupilot"):
            if runner == "px4":
                lock = InstanceLock()
                instance = lock.n
                cmd = [py, os.path.join(HERE, "px4_sitl_flight.py"), "--px4-build",
                       job["px4_build"]]
            else:
                instance = 0
                cmd = [py, os.path.join(HERE, "ardupilot_sitl_flight.py"), "--ardupilot",
                       job["ardupilot"], "--no-netns"]
            cmd += ["--sixdof", job["sixdof"], "--instance", str(instance), "--out", run_dir,
                    "--world", world, "--seed", str(job["seed"]), "--summary-json",
                    summary_path] + job["script_args"]
            row["instance"] = instance
            rc, timed_out, wall = run_process(isolated(cmd), os.path.join(run_dir, "run.log"),
                                              job["timeout_s"], job["nice"])
            s = _read_json(summary_path) or {}
            fig = s.get("figures", {})
            row.update(hold_alt_err_max_m=fig.get("hold_alt_err_max_m"),
                       hold_pos_err_max_m=fig.get("hold_pos_err_max_m"),
                       real_time_factor=fig.get("real_time_factor"))
            if runner == "px4":
                row["flight_pass"] = s.get("flight_ok")
                u = s.get("ulog")
                scores = ({"att_err_rms_deg": u.get("attitude_err_rms_deg"),
                           "horiz_err_rms_m": u.get("horiz_err_rms_m"),
                           "failsafes": u.get("failsafe_activations"), "ulog_pass": u.get("pass")}
                          if u else ulog_scores(run_dir))  # a ULog the script did not score
                row.update({k: v for k, v in scores.items() if v is not None})
            else:
                row["flight_pass"] = s.get("pass")
                row.update(att_err_rms_deg=fig.get("att_err_rms_deg"),
                           horiz_err_rms_m=fig.get("pos_h_err_rms_m"))
            passed = bool(s.get("pass")) and rc == 0
            row["message"] = _last_line(os.path.join(run_dir, "flight.txt"), "FLIGHT:")
            have_summary = bool(s)
        else:
            instance = job["instance_base"] + job["run"]
            row["instance"] = instance
            plant_cmd = [job["sixdof"], "run", "--airframe", m["airframe"], "--instance",
                         str(instance), "--speed", "max", "--quiet", "--world", world,
                         "--log", os.path.join(run_dir, "sixdof.csv"), "--seed",
                         str(job["seed"])]
            with open(os.path.join(run_dir, "sixdof.log"), "w") as plant_log:
                plant = subprocess.Popen(plant_cmd, stdout=plant_log, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, start_new_session=True,
                                         preexec_fn=lambda: _child_setup(job["nice"]))
            try:
                cmd = [py, os.path.join(HERE, "autopilot_standin.py"), "--instance",
                       str(instance), "--expect-alt", str(m["target_alt_m"]), "--log",
                       os.path.join(run_dir, "standin.csv"), "--wall-timeout",
                       str(job["timeout_s"])] + job["script_args"]
                rc, timed_out, wall = run_process(cmd, os.path.join(run_dir, "standin.log"),
                                                  job["timeout_s"] + 10, job["nice"])
            finally:
                if plant.poll() is None:
                    plant.send_signal(signal.SIGINT)
                    try:
                        plant.wait(10)
                    except subprocess.TimeoutExpired:
                        plant.kill()
                        plant.wait()
            figures = _last_line(os.path.join(run_dir, "standin.log"), "standin-figures:")
            sim = re.search(r"sim_s=([0-9.]+)", figures)
            if sim and wall > 0:
                row["real_time_factor"] = float(sim.group(1)) / wall
            try:
                row.update(standin_scores(run_dir, m["target_alt_m"], m["hold_s"]))
            except (OSError, KeyError, ValueError) as exc:
                row["message"] = f"no plant CSV to score: {exc}"
            passed = rc == 0
            row["flight_pass"] = passed
            row["message"] = row["message"] or _last_line(
                os.path.join(run_dir, "standin.log"), "standin: RESULT")
            have_summary = rc in (0, 1)
        row["exit_code"] = rc
        row["pass"] = passed
        crash = _crashed(run_dir)
        if timed_out:
            row["outcome"] = "timeout"
            row["message"] = f"killed after {job['timeout_s']:g} s wall; " + row["message"]
        elif crash:
            row["outcome"] = "crash"
            row["message"] = crash
        elif passed:
            row["outcome"] = "pass"
        elif have_summary and rc in (0, 1):
            row["outcome"] = "fail"
        else:
            row["outcome"] = "error"
            row["message"] = row["message"] or f"exit {rc}, no results; see {run_dir}"
    except Exception as exc:  # the row records it; the campaign goes on
        row["outcome"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"
    finally:
        if lock is not None:
            lock.release()
    row["wall_s"] = time.monotonic() - t0
    with open(os.path.join(job["run_dir"], "row.json"), "w") as f:
        json.dump(row, f, indent=1)
    return row


# ---- the campaign ----------------------------------------------------------------------------

def script_args(spec):
    """The mission table as the flight script's arguments (the runner's own flags)."""
    out = []
    for key, v in spec["mission"].items():
        flag = MISSION[spec["runner"]][key][1]
        if flag is None:
            continue
        if key == "params":
            for a in v:
                out += [flag, a]
        else:
            out += [flag, str(v)]
    return out


def refly_command(meta, run):
    cmd = [sys.executable, os.path.join(HERE, "campaign.py"), meta["spec"], "--only", str(run),
           "--out", os.path.join(meta["out"], f"refly-{run}")]
    for key in ("px4_build", "ardupilot", "sixdof"):
        if meta.get(key):
            cmd += ["--" + key.replace("_", "-"), meta[key]]
    return shlex.join(cmd)


def ordered_columns(meta):
    return ["run"] + list(meta["columns"].values()) + SCORES


def write_table(rows, meta, out):
    """runs.csv and runs.parquet: one row per flight, sorted by run."""
    rows = sorted(rows, key=lambda r: r["run"])
    cols = ordered_columns(meta)
    renamed = [{meta["columns"].get(k, k): v for k, v in r.items()} for r in rows]
    tmp = os.path.join(out, "runs.csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in renamed:
            w.writerow(["" if r.get(c) is None else
                        ("true" if r[c] is True else "false" if r[c] is False else r[c])
                        for c in cols])
    os.replace(tmp, os.path.join(out, "runs.csv"))
    import pyarrow as pa
    import pyarrow.parquet as pq
    kinds = {"run": pa.int64(), "outcome": pa.string(), "message": pa.string(),
             "run_dir": pa.string(), "pass": pa.bool_(), "flight_pass": pa.bool_(),
             "ulog_pass": pa.bool_(), "failsafes": pa.int64(), "exit_code": pa.int64(),
             "seed": pa.int64(), "instance": pa.int64()}
    for name, col in meta["columns"].items():
        kinds[col] = pa.int64() if meta["kinds"][name] == "whole" else pa.float64()
    schema = pa.schema([(c, kinds.get(c, pa.float64())) for c in cols])
    table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in renamed], schema=schema)
    pq.write_table(table, os.path.join(out, "runs.parquet.tmp"))
    os.replace(os.path.join(out, "runs.parquet.tmp"), os.path.join(out, "runs.parquet"))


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
    if args.address:
        ray.init(address=args.address, log_to_driver=False, logging_level="warning")
    else:
        ray.init(num_cpus=args.jobs or os.cpu_count(), include_dashboard=False,
                 log_to_driver=False, logging_level="warning",
                 object_store_memory=100 * 1024 * 1024)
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


# ---- report ----------------------------------------------------------------------------------

def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(fig)
    return "<img src='data:image/png;base64," + base64.b64encode(buf.getvalue()).decode() + "'>"


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def worst(rows, n=8):
    """Failures first, then the largest hold errors."""
    def key(r):
        return (bool(r.get("pass")), -(r.get("hold_alt_err_max_m") or 0.0),
                -(r.get("hold_pos_err_max_m") or 0.0))
    return sorted(rows, key=key)[:n]


def write_report(rows, meta, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["run"])
    disp = meta["columns"]  # name -> column
    scores = [s for s in ("hold_alt_err_max_m", "hold_pos_err_max_m", "att_err_rms_deg",
                          "horiz_err_rms_m", "real_time_factor", "wall_s")
              if any(_finite(r.get(s)) for r in rows)]
    n_pass = sum(1 for r in rows if r.get("pass"))
    e = html.escape
    parts = [f"<!doctype html><meta charset='utf-8'><title>Campaign {e(os.path.basename(meta['spec']))}</title>",
             "<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;"
             "font-size:90%}td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
             "td.l{text-align:left}code{font-size:85%}.fail{background:#fdd}.pass{background:#dfd}"
             "</style>",
             f"<h1>Campaign {e(os.path.basename(meta['spec']))}</h1>",
             f"<p>{e(meta.get('description') or '')}</p>",
             f"<p>Spec <code>{e(meta['spec'])}</code>; runner <b>{e(meta['runner'])}</b>; "
             f"{len(rows)} of {meta['flights']} flights; campaign seed {meta['seed']}; "
             f"{e(meta.get('scheduler', ''))}; wall {meta.get('wall_s', float('nan')):.0f} s; "
             f"started {e(meta.get('started', ''))}.</p>",
             f"<h2>Pass rate: {n_pass}/{len(rows)} ({100.0 * n_pass / max(len(rows), 1):.0f} %)</h2>"]
    outcomes = {}
    for r in rows:
        outcomes[r.get("outcome")] = outcomes.get(r.get("outcome"), 0) + 1
    fp = sum(1 for r in rows if r.get("flight_pass"))
    ul = [r for r in rows if r.get("ulog_pass") is not None]
    parts.append("<p>Outcomes: " + ", ".join(f"{e(str(k))} {v}" for k, v in outcomes.items())
                 + f". Mission and hold passed: {fp}/{len(rows)}"
                 + (f"; ULog report passed: {sum(1 for r in ul if r['ulog_pass'])}/{len(ul)}"
                    if ul else "") + ".</p>")
    parts.append("<p>Dispersions: " + "; ".join(
        f"<code>{e(n)}</code> {e(' '.join(meta['forms'][n]))}" for n in disp) + "</p>")
    # scores against each dispersed value
    for s in scores:
        if not disp:
            break
        fig, axes = plt.subplots(1, len(disp), figsize=(4.2 * len(disp), 3.2), squeeze=False)
        for ax, (name, col) in zip(axes[0], disp.items()):
            for ok, colour, label in ((True, "tab:green", "pass"), (False, "tab:red", "fail")):
                pts = [(r[name], r[s]) for r in rows if bool(r.get("pass")) == ok
                       and _finite(r.get(name)) and _finite(r.get(s))]
                if pts:
                    ax.scatter(*zip(*pts), c=colour, label=label, s=22)
            ax.set_xlabel(col)
            ax.set_ylabel(s)
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"{s} against the dispersed values")
        parts.append(f"<h3>{e(s)}</h3>" + _png(fig))
    if scores:
        fig, axes = plt.subplots(1, len(scores), figsize=(3.6 * len(scores), 2.8), squeeze=False)
        for ax, s in zip(axes[0], scores):
            vals = [r[s] for r in rows if _finite(r.get(s))]
            ax.hist(vals, bins=min(20, max(5, len(vals) // 2)), color="tab:blue")
            ax.set_xlabel(s)
            ax.grid(alpha=0.3)
        fig.suptitle("Distributions of the scores")
        parts.append("<h3>Distributions</h3>" + _png(fig))
    parts.append("<h2>Worst flights</h2><p>Failures first, then the largest hold errors; each "
                 "with the command that flies it again alone (same world, same plant seed).</p><ul>")
    for r in worst(rows):
        figs = ", ".join(f"{k} {r[k]:.3g}" for k in ("hold_alt_err_max_m", "hold_pos_err_max_m",
                                                    "att_err_rms_deg") if _finite(r.get(k)))
        vals = ", ".join(f"{c} {r[n]:.4g}" for n, c in disp.items() if _finite(r.get(n)))
        parts.append(f"<li>flight {r['run']}: <b>{e(str(r.get('outcome')))}</b> ({vals}; {figs}) "
                     f"{e(r.get('message') or '')}<br><code>{e(refly_command(meta, r['run']))}</code></li>")
    parts.append("</ul><h2>All flights</h2><table><tr>")
    cols = ["run"] + list(disp) + [c for c in SCORES if c not in ("message", "run_dir")]
    heads = ["run"] + list(disp.values()) + cols[1 + len(disp):]
    parts.append("".join(f"<th>{e(h)}</th>" for h in heads) + "</tr>")
    for r in rows:
        cls = "pass" if r.get("pass") else "fail"
        cells = []
        for c in cols:
            v = r.get(c)
            cells.append(f"{v:.4g}" if isinstance(v, float) else "" if v is None else str(v))
        parts.append(f"<tr class='{cls}'>" + "".join(f"<td>{e(x)}</td>" for x in cells) + "</tr>")
    parts.append("</table>")
    path = os.path.join(out, "report.html")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")
    return path


def report_again(args):
    out = os.path.abspath(args.dir)
    try:
        with open(os.path.join(out, "campaign.json")) as f:
            meta = json.load(f)
        import pyarrow.parquet as pq
        table = pq.read_table(os.path.join(out, "runs.parquet")).to_pylist()
    except (OSError, ValueError) as exc:
        print(f"campaign: {out}: {exc}", file=sys.stderr)
        return 2
    back = {c: n for n, c in meta["columns"].items()}
    rows = [{back.get(k, k): v for k, v in r.items()} for r in table]
    print(f"campaign: {write_report(rows, meta, out)}")
    return 0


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
