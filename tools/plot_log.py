#!/usr/bin/env python3
"""Plot a sixdof CSV log as PNG figures.

Input: any CSV with one header row and the unit in every column name, as written by
`sixdof fly --out`, `sixdof run --log` or tools/autopilot_standin.py --log (`t_s`,
`alt_ellipsoid_m`, `phi_rad`, `p_rps`, `tas_mps`, `qbar_pa`, `motor1_norm`, ...).

Output: one PNG per group of related columns in --out DIR (default: next to the log, in
<log stem>_plots/): altitude, position, ground_track, velocity, attitude, rates, air_data,
accel, controls, atmosphere, sensors, and "other_<unit>" pages for every numeric column no
group took, so nothing in the log goes unplotted but the time columns (`t_s`,
`time_usec_us`, ...), which are the x axis, not data. Angles (`_rad`) are drawn in degrees
and rates (`_rps`) in deg/s; a legend names the quantity without its unit suffix and gives
the plotted unit (`phi (deg)`), the y axis says the unit (`unitless` for quaternions, Mach).
Vertical speeds are plotted as the climb rate, up positive (`-v_down_mps`). Euler angles,
heading, alpha and beta are unwrapped (a turn through 180 deg goes on to 190 deg instead
of jumping to -170 deg). ECEF coordinates are plotted as offsets from their first value
(the start is in the legend). Every propulsor command (`<name>_cmd`, 0..1) is on the
controls page. The ground_track page draws north over east (`north_m`, `east_m`) to scale.

    python3 tools/plot_log.py run.csv --out plots/
    python3 tools/plot_log.py run.csv --list    # the layout, no plotting: one line per series,
                                                # page, panel, y label, column, legend, last
                                                # plotted value, x column
"""

import argparse
import csv
import math
import os
import re
import sys


def pyplot():
    """matplotlib.pyplot with the file-only backend; exit 4 if matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        print(f"plot_log: matplotlib is not installed ({exc}); "
              "pip install -r tools/requirements.txt", file=sys.stderr)
        sys.exit(4)
    return plt

CLIMB_PANEL = "climb rate (up positive)"
QUATERNION_PANEL = "quaternion (body->NED)"
HEIGHT_PANEL = "height above home (-down)"
EULER_PANEL = "Euler angles"
AIR_ANGLES_PANEL = "alpha / beta"
ECEF_PANEL = "ECEF, offset from the start"
TRACK_PAGE = ("ground_track", "Ground track (north up, to scale)", "north over east")

# Panels whose angles are unwrapped: a step of more than half a turn between two samples is
# a wrap at +-180 deg, not motion.
UNWRAPPED_PANELS = (EULER_PANEL, AIR_ANGLES_PANEL)

# The ground track: (north, east) column pairs, the first pair in the log drawn.
TRACK_COLUMNS = [("north_m", "east_m"), ("x_ned_m", "y_ned_m")]

# Columns measured down (NED, MAVLink's vz): plotted negated, as a climb rate.
DOWN_POSITIVE = [r"v_?down_mps", r"vz(_\w+)?_mps", r"vd(_\w+)?_mps"]

# Time columns: the x axis, or clocks (a MAVLink time_usec), never plotted as data.
TIME_COLUMN = r"(t|time|sim_time|timestamp|time_usec|time_boot|time_unix_usec)(_[a-z]+)?"

# (file name, figure title, [(panel title, [column regexes])]). A column goes to the first
# panel whose regex matches it completely; regexes are tried in this order.
GROUPS = [
    ("altitude", "Altitude and climb", [
        ("altitude", [r"alt(_\w+)?_m", r"height(_\w+)?_m", r"agl(_\w+)?_m", r"h_m"]),
        ("height above home (-down)", [r"down_m"]),
        (CLIMB_PANEL, [r"v_?down_mps", r"climb(_\w+)?_mps", r"vz(_\w+)?_mps", r"vd(_\w+)?_mps"]),
    ]),
    ("position", "Position", [
        ("north / east", [r"north_m", r"east_m", r"x_ned_m", r"y_ned_m"]),
        ("latitude", [r"lat(_\w+)?_deg"]),
        ("longitude", [r"lon(_\w+)?_deg"]),
        (ECEF_PANEL, [r"ecef_[xyz]_m"]),
    ]),
    ("velocity", "Velocity", [
        ("body axes", [r"[uvw]_mps"]),
        ("NED", [r"v_(north|east)_mps", r"v[ne](_\w+)?_mps"]),
        ("ground speed", [r"(ground|gnd)_?speed(_\w+)?_mps", r"gs_mps"]),
    ]),
    ("attitude", "Attitude", [
        (EULER_PANEL, [r"(phi|theta|psi|roll|pitch|yaw|heading)(_\w+)?_(rad|deg)"]),
        (QUATERNION_PANEL, [r"q[0-3]", r"q[wxyz]"]),
    ]),
    ("rates", "Body rates", [
        ("relative to the Earth", [r"[pqr]_(rps|dps)", r"[pqr]_\w+_(rps|dps)",
                                   r"(roll|pitch|yaw)(speed|_rate)(_\w+)?_(rps|dps)"]),
        ("inertial", [r"[pqr]i_(rps|dps)"]),
    ]),
    ("air_data", "Air data", [
        ("airspeed", [r"(tas|ias|cas|eas|airspeed|vt)(_\w+)?_mps"]),
        (AIR_ANGLES_PANEL, [r"(alpha|beta|aoa|sideslip)(_\w+)?_(rad|deg)"]),
        ("Mach", [r"mach(_\w+)?"]),
        ("dynamic pressure", [r"qbar(_\w+)?_(pa|hpa)"]),
    ]),
    ("accel", "Specific force and accelerations", [
        ("specific force (body)", [r"specific_force_[xyz]_mps2", r"[xyz]_?acc(_\w+)?_mps2",
                                   r"acc_[xyz](_\w+)?_mps2", r"f[xyz]_mps2"]),
        ("load factor", [r"n[xyz]?_g", r"load_factor(_\w+)?"]),
    ]),
    ("controls", "Controls and actuators", [
        # every propulsor command (`<propulsor name>_cmd`), whatever the propulsor is called
        ("motors / throttle", [r"\w+_cmd", r"(motor|rotor|esc|throttle|prop)\w*"]),
        ("surfaces / servos", [r"(servo|aileron|elevator|rudder|flap|elevon|surface|delta)\w*"]),
        ("channels", [r"(ch|chan|channel|ctrl|control|controls|u)_?\d+(_\w+)?"]),
        ("armed", [r"armed(_\w+)?"]),
    ]),
    ("atmosphere", "Atmosphere, wind and gravity", [
        ("density", [r"rho(_\w+)?_kgpm3"]),
        ("temperature", [r"temp(erature)?(_\w+)?_(k|degc)"]),
        ("static pressure", [r"press(ure)?(_\w+)?_pa"]),
        ("speed of sound", [r"sound(_\w+)?_mps"]),
        ("gravity", [r"gravity(_\w+)?_mps2", r"g_mps2"]),
        ("wind", [r"wind_\w+_mps"]),
    ]),
    ("sensors", "Sensor readings", [
        ("magnetometer", [r"\w*mag\w*_(gauss|mgauss|ut|nt)"]),
        ("barometer", [r"\w*_hpa"]),
        ("sensor temperature", [r"\w*_degc"]),
    ]),
]

TIME_CANDIDATES = ["t_s", "time_s", "sim_time_s", "t"]


def read_csv(path):
    """Columns as lists of floats (non-numbers -> NaN), and the column order."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise SystemExit(f"plot_log: {path} is empty")
        header = [h.strip() for h in header]
        cols = {h: [] for h in header}
        rows = 0
        for row in reader:
            if not row:
                continue
            rows += 1
            for h, v in zip(header, row):
                try:
                    cols[h].append(float(v))
                except ValueError:
                    cols[h].append(float("nan"))
            for h in header[len(row):]:
                cols[h].append(float("nan"))
    return header, cols, rows


def unit_of(name):
    """The unit suffix of a column name (`alt_ellipsoid_m` -> `m`), or '' if it has none."""
    return name.rsplit("_", 1)[1] if "_" in name else ""


# How the unit suffixes of the column names read on an axis.
UNIT_LABELS = {
    "rad": "deg", "rps": "deg/s", "mps": "m/s", "mps2": "m/s^2", "pa": "Pa", "hpa": "hPa",
    "k": "K", "degc": "degC", "kgpm3": "kg/m^3", "gauss": "gauss", "norm": "normalised",
    "us": "us", "s": "s", "m": "m", "deg": "deg", "dps": "deg/s", "bool": "0/1", "n": "N",
    "nm": "N m", "cmd": "command, 0..1",
}


def split_unit(name):
    """(quantity, plotted unit) of a column: `phi_rad` -> (`phi`, `deg`), `q0` -> (`q0`, ''),
    `motor1_norm` -> (`motor1`, `normalised`). A suffix that is no known unit stays in the
    name."""
    u = unit_of(name).lower()
    if u in UNIT_LABELS:
        return name[: -len(u) - 1], UNIT_LABELS[u]
    return name, ""


def legend(quantity, unit):
    return f"{quantity} ({unit})" if unit else quantity


def is_time_column(name):
    return re.fullmatch(TIME_COLUMN, name, flags=re.IGNORECASE) is not None


def unwrapped(values, period=360.0):
    """`values` with each jump of more than half a period between finite neighbours taken
    as a wrap and undone (numpy.unwrap's rule); NaN stays NaN and bridges nothing."""
    out, offset, previous = [], 0.0, None
    for v in values:
        if not math.isfinite(v):
            out.append(v)
            continue
        if previous is not None:
            step = v - previous
            offset -= period * round(step / period) if abs(step) > period / 2 else 0.0
        previous = v
        out.append(v + offset)
    return out


def first_finite(values):
    return next((v for v in values if math.isfinite(v)), float("nan"))


def series(panel, name, values):
    """(legend label, plotted values, plotted unit) of one column in `panel`: radians in
    degrees, rad/s in deg/s, angles unwrapped in the Euler and alpha/beta panels, ECEF as
    the offset from its first value, a down-positive speed negated in the climb-rate panel,
    -down in the height panel."""
    quantity, unit = split_unit(name)
    u = unit_of(name).lower()
    if u in ("rad", "rps"):
        values = [math.degrees(v) for v in values]
    if panel in UNWRAPPED_PANELS and u in ("rad", "deg"):
        values = unwrapped(values)
    if panel == ECEF_PANEL:
        start = first_finite(values)
        return legend(f"{quantity} - {start:.1f}", unit), [v - start for v in values], unit
    if panel == CLIMB_PANEL and any(re.fullmatch(rx, name, flags=re.IGNORECASE)
                                    for rx in DOWN_POSITIVE):
        return legend(f"climb rate = -{quantity}", unit), [-v for v in values], unit
    if panel == HEIGHT_PANEL:
        return legend(f"height = -{quantity}", unit), [-v for v in values], unit
    return legend(quantity, unit), values, unit


def axis_label(panel, units):
    """The y axis: its units, `unitless` where the columns have none."""
    text = ", ".join(sorted({u or "unitless" for u in units}))
    if panel == QUATERNION_PANEL:
        return f"quaternion component ({text})"
    return text


def numeric(values):
    return any(math.isfinite(v) for v in values)


def assign(header, cols, time_col):
    """Columns per group and panel; the rest by unit. Time columns are left out."""
    used = {time_col} | {n for n in header if is_time_column(n)}
    pages = []
    for fname, title, panels in GROUPS:
        page = []
        for ptitle, regexes in panels:
            names = []
            for n in header:
                if n in used or not numeric(cols[n]):
                    continue
                if any(re.fullmatch(rx, n, flags=re.IGNORECASE) for rx in regexes):
                    names.append(n)
                    used.add(n)
            if names:
                page.append((ptitle, names))
        if page:
            pages.append((fname, title, page))
    by_unit = {}
    for n in header:
        if n in used or not numeric(cols[n]):
            continue
        by_unit.setdefault(unit_of(n) or "unitless", []).append(n)
    for unit, names in sorted(by_unit.items()):
        for k in range(0, len(names), 6):
            chunk = names[k:k + 6]
            suffix = f"_{k // 6 + 1}" if len(names) > 6 else ""
            safe = re.sub(r"[^A-Za-z0-9]+", "", unit) or "unitless"
            pages.append((f"other_{safe}{suffix}", f"Other columns in {unit}",
                          [(n, [n]) for n in chunk]))
    return pages


def layout(pages, cols, time_col):
    """What is drawn: [(file name, title, [(panel, y label, [(column, legend, values, x
    column)])])], every series against `time_col` but the ground track's, north over east
    (after the position page)."""
    out = []
    for fname, title, panels in pages:
        drawn = []
        for ptitle, names in panels:
            lines = [(n,) + tuple(series(ptitle, n, cols[n])) for n in names]
            ylabel = axis_label(ptitle, [unit for _, _, _, unit in lines])
            drawn.append((ptitle, ylabel,
                          [(n, label, y, time_col) for n, label, y, _ in lines]))
        out.append((fname, title, drawn))
        if fname == "position":
            out.extend(track_page(cols))
    return out


def track_page(cols):
    """The ground track page (north over east), if the log has a north and an east column."""
    for north, east in TRACK_COLUMNS:
        if north in cols and east in cols and numeric(cols[north]) and numeric(cols[east]):
            fname, title, panel = TRACK_PAGE
            label = legend("track", "m")
            return [(fname, title, [(panel, "north (m)", [(north, label, cols[north], east)])])]
    return []


def last_finite(values):
    return next((v for v in reversed(values) if math.isfinite(v)), float("nan"))


def plot_page(plt, path, title, panels, cols, source):
    fig, axes = plt.subplots(len(panels), 1, sharex=True, squeeze=False,
                             figsize=(10, 2.6 * len(panels) + 0.8))
    for ax, (ptitle, ylabel, lines) in zip(axes[:, 0], panels):
        for _, label, y, x in lines:
            ax.plot(cols[x], y, label=label, linewidth=1.0)
        ax.set_title(ptitle, fontsize=10, loc="left")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        if (title, ptitle) == TRACK_PAGE[1:]:
            ax.set_aspect("equal", adjustable="datalim")
    x_col = panels[-1][2][0][3]
    quantity, unit = split_unit(x_col)
    axes[-1, 0].set_xlabel(legend(quantity, unit))
    fig.suptitle(f"{title}  ({os.path.basename(source)})", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description="Plot a sixdof CSV log as PNG figures.")
    p.add_argument("log", help="CSV log (sixdof fly --out, sixdof run --log, standin --log)")
    p.add_argument("--out", default=None, help="output directory (default <log stem>_plots/)")
    p.add_argument("--time", default=None, help="time column (default t_s or the first *_s column)")
    p.add_argument("--list", action="store_true",
                   help="print the layout (page, panel, y label, column, legend, last plotted "
                        "value, x column; tab-separated, one line per series) and plot nothing")
    args = p.parse_args(argv)

    header, cols, rows = read_csv(args.log)
    if rows == 0:
        print(f"plot_log: {args.log} has a header but no rows", file=sys.stderr)
        return 2
    time_col = args.time
    if time_col is None:
        time_col = next((c for c in TIME_CANDIDATES if c in cols), None)
        if time_col is None:
            time_col = next((c for c in header if c.endswith("_s")), None)
    if time_col is None or time_col not in cols:
        print(f"plot_log: no time column (tried {TIME_CANDIDATES} and *_s); use --time",
              file=sys.stderr)
        return 2
    pages = layout(assign(header, cols, time_col), cols, time_col)
    if args.list:
        for fname, _, panels in pages:
            for ptitle, ylabel, lines in panels:
                for n, label, y, x in lines:
                    print("\t".join([fname, ptitle, ylabel, n, label, f"{last_finite(y):.9g}",
                                      x]))
        return 0
    plt = pyplot()
    # normalised, so that `--out plots/` names `plots/altitude.png`, not `plots//...`
    out = os.path.normpath(args.out or os.path.splitext(args.log)[0] + "_plots")
    os.makedirs(out, exist_ok=True)
    written = []
    for fname, title, panels in pages:
        path = os.path.join(out, fname + ".png")
        plot_page(plt, path, title, panels, cols, args.log)
        written.append(path)
    print(f"plot_log: {rows} rows, {len(header)} columns -> {len(written)} PNG in "
          f"{os.path.join(out, '')}")
    for w in written:
        print(f"  {w}")
    return 0


def run():
    """main(), ending quietly when the reader of its output has gone (`--list | head`), as
    sixdof does: the rest of the output is dropped, exit 0."""
    try:
        code = main()
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # stdout is broken: point it at /dev/null so the interpreter's final flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(run())
