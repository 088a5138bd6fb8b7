"""A campaign's spec file and what follows from it alone, for tools/campaign.py
(docs/campaigns.md):

* the spec file: its keys checked, the mission's against each runner's options, the
  dispersions' against docs/params.md's simulation parameters and docs/scenario.md's
  `[vehicle]` keys; a refused key is a SpecError naming file:line: key;
* the draws: flight i's values and plant seed, a pure function of (campaign seed, i);
* the world files: the base world plus a flight's values as TOML, flight 0's checked by the
  plant's own parser before any flight starts.
"""

import hashlib
import json
import math
import os
import re
import subprocess
import tempfile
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
