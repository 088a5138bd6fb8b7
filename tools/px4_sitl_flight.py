#!/usr/bin/env python3
"""Fly real PX4 SITL against `sixdof run`, as a ground station would, and score the flight.

Given the path of a PX4 build (`build/px4_sitl_default` of a PX4-Autopilot checkout, built
by you; nothing of PX4 lives in this repository), this script

1. starts `sixdof run --airframe quadx|hexax|plane --instance N` (the plant, TCP server
   4560+N),
2. starts PX4 (`bin/px4 -d <build>/etc -w <fresh rootfs> -i N`) with airframe
   10016_none_iris (quad), 6011_gazebo-classic_typhoon_h480 (hexa),
   1030_gazebo-classic_plane (plane), 1040_gazebo-classic_standard_vtol (vtol) or
   1042_gazebo-classic_tiltrotor (tiltrotor) via PX4_SYS_AUTOSTART, and
   only PX4's documented SITL parameters through PX4_PARAM_<NAME> (see PARAMS below),
3. listens on PX4's ground-station link (PX4 sends to 127.0.0.1:14550 from 18570+N;
   docs/px4-hil.md, Ground-station link) with pymavlink, sends a GCS heartbeat at 1 Hz,
4. waits for "Ready for takeoff", uploads a mission (MISSION_COUNT / MISSION_ITEM_INT),
   arms and flies:
   * quad: MAV_CMD_NAV_TAKEOFF to 10 m, hold 30 s (altitude +-0.5 m, horizontal +-1 m, from
     PX4's LOCAL_POSITION_NED), a 4-waypoint square mission, MAV_CMD_NAV_LAND, auto-disarm;
   * hexa: the quad's take-off and scored hold, no square, MAV_CMD_NAV_LAND, auto-disarm;
     the ULog's failsafe activations fail a flight without a fault;
   * plane: a mission of runway takeoff, 2 loiter turns of 100 m radius, 4 waypoints and
     RETURN_TO_LAUNCH; passes when every item was reached and the plane is back near home,
   * vtol, tiltrotor: VTOL take-off to 20 m, transition, a loiter, a waypoint, VTOL landing
     with the back-transition (tools/px4_vtol_mission.py says what is scored),
5. stops PX4 and the plant, copies PX4's ULog next to the plant's CSV in --out, and runs
   tools/ulog_report.py on it (estimator health, sensor health, estimate vs truth).

Conditions (docs/params.md): `--world FILE` starts the plant with a world file (its
`[environment]` and `[params]`: wind, turbulence, sensor faults from the start);
`--plant-gcs-port P` gives the plant a ground-station link of its own on 127.0.0.1:P, and
`--fault NAME=VALUE` (repeatable) sets those simulation parameters on it over MAVLink
(PARAM_SET, echo awaited) `--fault-at S` seconds of PX4 time into the quad's hold. With a
fault the quad flies no mission: the hold before the fault is scored (`--hold-alt-tol`,
`--hold-pos-tol`), then the script watches PX4's modes and STATUSTEXTs for the rest of the
hold window and reports what PX4 did (`fault_modes`, and whether the plant reported a crash).
The hexa flies the same fault window and then tries to land (`landed_disarmed`,
`plant_crashed`): with one motor of six failed it may well come down in one piece.

Prints one line per phase and "FLIGHT: PASS|FAIL" with the figures. `--summary-json FILE`
also writes them as one JSON object: `pass`, `flight_ok`, `ulog_ok`, `figures` (the
phases' figures: hold errors, real-time factor, ...) and `ulog` (tools/ulog_report.py's
truth figures, failsafe activations and problems; null without a ULog). Exit 0 pass, 1
fail, 2 setup error (PX4 or sixdof missing, no MAVLink from PX4), 4 pymavlink missing.

Example:
    tools/px4_sitl_flight.py --px4-build ~/PX4-Autopilot/build/px4_sitl_default \
        --vehicle quad --out /tmp/quad-run
"""

import argparse
import glob
import math
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
try:
    from mavgcs import Gcs, Runway, loiter_then_rtl, mav, mavutil, offset_latlon, stop
    from px4_vtol_mission import fly_vtol
except ImportError as exc:  # pragma: no cover
    print(f"px4_sitl_flight: pymavlink missing ({exc}); pip install -r tools/requirements.txt",
          file=sys.stderr)
    sys.exit(4)

# Airframe id and the sixdof airframe it flies against (docs/px4-hil.md, Airframes).
VEHICLES = {"quad": (10016, "quadx"), "hexa": (6011, "hexax"), "plane": (1030, "plane"),
            "vtol": (1040, "quadplane"), "tiltrotor": (1042, "tiltrotor")}

# Only PX4's documented SITL parameters, set through rcS's PX4_PARAM_<NAME> hook
# (ROMFS/px4fmu_common/init.d-posix/rcS "Allow overriding parameters via env variables").
PARAMS = {
    # No RC in SITL: stick input disabled, so no "manual control lost" failsafe
    # (commander_params.yaml COM_RC_IN_MODE 4). The script is the GCS (heartbeat at 1 Hz).
    "COM_RC_IN_MODE": "4",
    # Data-link loss: warn only; the plane airframe sets 2 (RTL), and then PX4 refuses to
    # arm without a GCS ("No connection to the GCS"; docs/px4-hil.md, Airframes). The script
    # sends heartbeats, so this is belt and braces.
    "NAV_DLL_ACT": "0",
}
# Per vehicle. Plane: the mission ends in RETURN_TO_LAUNCH, not a landing pattern, which the
# fixed-wing default MIS_TKO_LAND_REQ (2, landing required) rejects ("Landing
# waypoint/pattern required"); 0 = not required.
VEHICLE_PARAMS = {"quad": {}, "hexa": {}, "plane": {"MIS_TKO_LAND_REQ": "0"}, "vtol": {},
                  "tiltrotor": {}}

# PX4 custom modes (px4_custom_mode.h): main mode 4 = AUTO, sub modes below.
PX4_MAIN_AUTO = 4
PX4_SUB = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND"}
PX4_MAIN = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD",
            7: "STAB"}

def mode_name(custom_mode):
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    if main == PX4_MAIN_AUTO:
        return "AUTO." + PX4_SUB.get(sub, str(sub))
    return PX4_MAIN.get(main, str(main))


def start(args, out, log):
    px4_bin = os.path.join(args.px4_build, "bin", "px4")
    etc = os.path.join(args.px4_build, "etc")
    if not (os.path.isfile(px4_bin) and os.path.isdir(etc)):
        log(f"no PX4 build at {args.px4_build} (need bin/px4 and etc/)")
        sys.exit(2)
    if not os.path.isfile(args.sixdof):
        log(f"no sixdof binary at {args.sixdof} (cargo build --release)")
        sys.exit(2)
    autostart, airframe = VEHICLES[args.vehicle]
    airframe = args.airframe or airframe
    rootfs = os.path.join(out, "rootfs")
    shutil.rmtree(rootfs, ignore_errors=True)  # fresh parameters.bson, fresh log dir
    os.makedirs(rootfs)
    plant_cmd = [args.sixdof, "run", "--airframe", airframe, "--instance", str(args.instance),
                 "--speed", args.speed, "--log", os.path.join(out, "sixdof.csv"),
                 "--seed", str(args.seed)]
    if args.world:
        plant_cmd += ["--world", os.path.abspath(args.world)]
    if args.plant_gcs_port:
        plant_cmd += ["--gcs", f"udp:127.0.0.1:{args.plant_gcs_port}"]
    if args.rrd:
        plant_cmd += ["--rrd", os.path.join(out, "sixdof.rrd")]
    if args.view is not None:
        plant_cmd += ["--view"] + ([args.view] if args.view else [])
    log("plant: " + " ".join(plant_cmd))
    plant = subprocess.Popen(plant_cmd, stdout=open(os.path.join(out, "sixdof.log"), "w"),
                             stderr=subprocess.STDOUT, start_new_session=True)
    time.sleep(0.5)  # let it bind 4560+N before PX4 tries (PX4 retries anyway)
    env = dict(os.environ)
    env["PX4_SYS_AUTOSTART"] = str(autostart)
    for k, v in {**PARAMS, **VEHICLE_PARAMS[args.vehicle]}.items():
        env["PX4_PARAM_" + k] = v
    for kv in args.param:
        k, v = kv.split("=", 1)
        env["PX4_PARAM_" + k] = v
    if args.speed != "1":
        env["PX4_SIM_SPEED_FACTOR"] = args.speed
    px4_cmd = [px4_bin, "-d", etc, "-w", rootfs, "-i", str(args.instance)]
    log("px4:   " + " ".join(f"{k}={v}" for k, v in env.items()
                             if k.startswith("PX4_")) + " " + " ".join(px4_cmd))
    px4 = subprocess.Popen(px4_cmd, stdout=open(os.path.join(out, "px4.log"), "w"),
                           stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env,
                           start_new_session=True)
    return plant, px4, rootfs


def wait_ready(g, args, log):
    log("waiting for PX4: MAVLink heartbeat, then 'Ready for takeoff'")
    if not g.wait(lambda: g.hb is not None, 60, "PX4 heartbeat on the GCS link"):
        return False
    for mid, hz in ((mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20),
                    (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10),
                    (mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5),
                    (mav.MAVLINK_MSG_ID_HOME_POSITION, 1),
                    (mav.MAVLINK_MSG_ID_MISSION_CURRENT, 5)):
        g.set_interval(mid, hz)
    # "Ready for takeoff!" is a console line of commander (PX4_INFO, not a STATUSTEXT), so
    # read it from PX4's output; SYS_STATUS's pre-arm-check health bit says the same.
    px4_log = os.path.join(os.path.abspath(args.out), "px4.log")

    def ready():
        if "HOME_POSITION" not in g.last:
            return False
        with open(px4_log, errors="replace") as f:
            console = "Ready for takeoff" in f.read()
        st = g.last.get("SYS_STATUS")
        prearm = bool(st and st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK)
        return console or prearm

    ok = g.wait(ready, args.ready_timeout, "'Ready for takeoff' + home position")
    return ok


def landed_state(g):
    e = g.last.get("EXTENDED_SYS_STATE")
    return e.landed_state if e else None


def rel_alt(g):
    """Height above home from LOCAL_POSITION_NED (PX4's estimate) and HOME_POSITION."""
    lp, hp = g.last.get("LOCAL_POSITION_NED"), g.last.get("HOME_POSITION")
    if lp is None or hp is None:
        return float("nan")
    return -(lp.z - hp.z)


class PlantParams:
    """The plant's own MAVLink system (200 + instance on its --gcs link): set simulation
    parameters with PARAM_SET and wait for the PARAM_VALUE echo."""

    def __init__(self, port, instance, log):
        self.m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                            source_component=191, dialect="common")
        self.sysid = 200 + instance % 55
        self.log = log
        # udpin learns where to send from the first datagram: hear the plant first
        hb = self.m.wait_heartbeat(timeout=10)
        log(f"  plant: system {hb.get_srcSystem() if hb else None} on its GCS link")

    def set(self, name, value, timeout=5.0):
        self.m.mav.param_set_send(self.sysid, 1, name.encode(), float(value),
                                  mav.MAV_PARAM_TYPE_REAL32)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            msg = self.m.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=0.2)
            if msg is None or msg.get_srcSystem() != self.sysid:
                continue
            if msg.get_type() == "STATUSTEXT":
                self.log(f"  plant: {msg.text}")
            elif msg.param_id == name:
                self.log(f"  plant: {name} = {msg.param_value:g}")
                return msg.param_value == float(value)
        self.log(f"  plant: no answer to {name} = {value}")
        return False


def watch_after_fault(g, seconds, log, res):
    """PX4's modes and messages for `seconds` of its time after a fault."""
    modes, n_texts = [g.mode], len(g.texts)
    t_end = (g.t_boot_s or 0.0) + seconds

    def cond():
        if g.mode != modes[-1]:
            modes.append(g.mode)
            log(f"  PX4 mode -> {g.mode} at {g.t_boot_s or 0:.1f} s")
        return (g.t_boot_s or 0.0) >= t_end

    g.wait(cond, seconds * 5 + 10, None)
    res["fault_modes"] = "->".join(modes)
    res["fault_texts"] = len(g.texts) - n_texts
    res["armed_after_fault"] = g.armed


def plant_crashed(args):
    """The plant's crash message in its log (sixdof.log in --out), or None."""
    with open(os.path.join(os.path.abspath(args.out), "sixdof.log"), errors="replace") as f:
        return next((line.strip() for line in f if "CRASHED" in line), None)


def land(g, log, res):
    """MAV_CMD_NAV_LAND, then wait for PX4's landed state and its auto-disarm."""
    r = g.command(mav.MAV_CMD_NAV_LAND, 0, 0, 0, float("nan"), float("nan"), float("nan"),
                  float("nan"))
    log(f"land commanded (result {r})")
    landed = g.wait(lambda: landed_state(g) == mav.MAV_LANDED_STATE_ON_GROUND, 90, "landed")
    disarmed = g.wait(lambda: not g.armed, 30, "auto-disarm")
    res["landed_disarmed"] = landed and disarmed
    log(f"landed {landed}, disarmed {disarmed}")
    return res["landed_disarmed"]


def fly_quad(g, args, log, res):
    """The quad's flight (take-off, hold, square, landing); the hexa's is its take-off and
    hold, then a landing (no square)."""
    square = args.vehicle == "quad"
    hp = g.last["HOME_POSITION"]
    lat0, lon0, alt0 = hp.latitude * 1e-7, hp.longitude * 1e-7, hp.altitude * 1e-3
    alt = args.alt
    side = args.side
    items = []
    for n, e in ((side, 0.0), (side, side), (0.0, side), (0.0, 0.0)):
        lat, lon = offset_latlon(lat0, lon0, n, e)
        items.append((mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_WAYPOINT,
                      0.0, 2.0, 0.0, float("nan"), lat, lon, alt))
    if square and not g.upload_mission(items):
        log("mission upload failed")
        return False
    if square:
        log(f"mission uploaded: 4 waypoints, {side:.0f} m square at {alt:.0f} m")
    if not g.arm():
        return False
    # PX4 re-takes home at arming (until then HOME_POSITION follows the GPS): the take-off
    # altitude and the hold target are relative to that home, so wait for its new message.
    del g.last["HOME_POSITION"]
    if not g.wait(lambda: "HOME_POSITION" in g.last, 10, "HOME_POSITION after arming"):
        return False
    hp = g.last["HOME_POSITION"]
    alt0 = hp.altitude * 1e-3
    r = g.command(mav.MAV_CMD_NAV_TAKEOFF, -1, 0, 0, float("nan"), float("nan"), float("nan"),
                  alt0 + alt)
    log(f"takeoff to {alt:.0f} m commanded (result {r})")
    if not g.wait(lambda: rel_alt(g) > alt - 0.5 and g.mode == "AUTO.LOITER", 60,
                  "takeoff complete (AUTO.LOITER near target altitude)"):
        res["takeoff"] = False
        return False
    log(f"takeoff done: {rel_alt(g):.2f} m, settling {args.settle:.0f} s")
    g.wait_sim(args.settle, "settle")
    lp = g.last["LOCAL_POSITION_NED"]
    t0 = g.t_boot_s
    n0 = len(g.samples)
    scored = args.fault_at if args.fault else args.hold
    g.wait_sim(scored, "hold window")
    n, dz, dh = g.hold_figures(n0, t0, scored, lp.x, lp.y, hp.z - alt)
    res["hold_samples"] = n
    res["hold_alt_err_max_m"] = dz
    res["hold_pos_err_max_m"] = dh
    hold_ok = n > 0 and dz <= args.hold_alt_tol and dh <= args.hold_pos_tol
    res["hold_pass"] = hold_ok
    log(f"hold {scored:.0f} s ({n} samples): altitude error max {dz:.3f} m (limit "
        f"{args.hold_alt_tol}), horizontal max {dh:.3f} m (limit {args.hold_pos_tol}) -> "
        f"{'ok' if hold_ok else 'FAIL'}")
    if args.fault:
        plant = PlantParams(args.plant_gcs_port, args.instance, log)
        applied = all(plant.set(*kv.split("=", 1)) for kv in args.fault)
        res["fault"] = ",".join(args.fault)
        res["fault_applied"] = applied
        log(f"fault {res['fault']} at {g.t_boot_s or 0:.1f} s (applied {applied}); watching "
            f"{args.hold - args.fault_at:.0f} s")
        watch_after_fault(g, args.hold - args.fault_at, log, res)
        if not square:
            if g.armed:
                land(g, log, res)
            res["plant_crashed"] = plant_crashed(args)
            log(f"plant crash: {res['plant_crashed']}")
        return hold_ok and applied
    if not square:
        return hold_ok and land(g, log, res)
    r = g.command(mav.MAV_CMD_MISSION_START, 0, len(items) - 1)
    log(f"mission start (result {r})")
    if not g.wait(lambda: len(items) - 1 in g.reached, 240, "last waypoint"):
        res["mission_pass"] = False
        return False
    res["mission_pass"] = g.reached >= set(range(len(items)))
    log(f"mission done, reached {sorted(g.reached)}")
    return hold_ok and res["mission_pass"] and land(g, log, res)


def fly_plane(g, args, log, res):
    rw = Runway(g)
    alt = args.alt_plane
    f = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    nan = float("nan")
    # PX4 has no LOITER_TURNS (mavlink_mission.cpp: MAV_MISSION_UNSUPPORTED), so 2 laps are
    # LOITER_TIME (p1 s, p3 radius m, > 0 clockwise) for 2 circumferences at the cruise
    # airspeed, and the laps are counted from the track below.
    loiter_c = rw.ahead(900, 0)
    loiter_s = 2 * 2 * math.pi * 100.0 / args.cruise_mps
    items = [(f, mav.MAV_CMD_NAV_TAKEOFF, 15.0, 0, 0, nan, *rw.ahead(600, 0), 40.0),
             (f, mav.MAV_CMD_NAV_LOITER_TIME, loiter_s, 0, 100.0, 1.0, *loiter_c, alt)]
    for fwd, right in ((900, 500), (400, 500), (400, -300), (900, -300)):
        items.append((f, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, nan, *rw.ahead(fwd, right), alt))
    # a non-position command: PX4 accepts it only in MAV_FRAME_MISSION (mavlink_mission.cpp)
    items.append((mav.MAV_FRAME_MISSION, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0,
                  0.0, 0.0, 0.0))
    if not g.upload_mission(items):
        log("mission upload failed")
        return False
    log(f"mission uploaded: takeoff, loiter {loiter_s:.0f} s r 100 m, 4 waypoints, RTL "
        f"(runway heading {math.degrees(rw.psi):.1f} deg)")
    if not g.arm():
        return False
    r = g.command(mav.MAV_CMD_MISSION_START, 0, len(items) - 1)
    log(f"mission start (result {r})")
    return loiter_then_rtl(g, rw, loiter_c, 100.0, 1, 5, "AUTO.RTL", log, res,
                           min_laps=args.min_laps)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--px4-build", required=True, help="PX4 build dir (build/px4_sitl_default)")
    ap.add_argument("--vehicle", choices=sorted(VEHICLES), default="quad")
    ap.add_argument("--sixdof", default=os.path.join(REPO, "target", "release", "sixdof"))
    ap.add_argument("--airframe",
                    help="sixdof airframe (name or file) instead of quadx/hexax/plane")
    ap.add_argument("--instance", type=int, default=0)
    ap.add_argument("--gcs-port", type=int, default=14550, help="where PX4 sends GCS MAVLink")
    ap.add_argument("--speed", default="1", help="sixdof --speed and PX4_SIM_SPEED_FACTOR")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="extra PX4 parameter (PX4_PARAM_NAME)")
    ap.add_argument("--alt", type=float, default=10.0, help="quad takeoff/mission altitude, m")
    ap.add_argument("--side", type=float, default=30.0, help="quad mission square side, m")
    ap.add_argument("--hold", type=float, default=30.0, help="quad hold window, s (sim time)")
    ap.add_argument("--settle", type=float, default=5.0, help="quad settle before hold, s")
    ap.add_argument("--alt-plane", type=float, default=60.0, help="plane mission altitude, m")
    ap.add_argument("--cruise-mps", type=float, default=15.0,
                    help="plane airspeed for the loiter time (FW_AIRSPD_TRIM)")
    ap.add_argument("--hold-alt-tol", type=float, default=0.5, help="quad hold altitude limit, m")
    ap.add_argument("--hold-pos-tol", type=float, default=1.0, help="quad hold horizontal limit, m")
    ap.add_argument("--world", help="sixdof world file (environment, [params]) for the plant")
    ap.add_argument("--plant-gcs-port", type=int, default=0,
                    help="give the plant a GCS link on 127.0.0.1:PORT (needed by --fault)")
    ap.add_argument("--fault", action="append", default=[], metavar="SIM_NAME=VALUE",
                    help="simulation parameter set on the plant during the quad's hold")
    ap.add_argument("--fault-at", type=float, default=10.0,
                    help="seconds (PX4 time) into the hold at which the faults are set")
    ap.add_argument("--min-laps", type=float, default=1.9,
                    help="plane loiter laps to pass (default 1.9 of the 2 its time gives in "
                         "still air; fewer fit in it in a wind)")
    ap.add_argument("--vtol-takeoff-alt", type=float, default=20.0,
                    help="VTOL: multicopter take-off height before the transition, m")
    ap.add_argument("--vtol-alt", type=float, default=40.0, help="VTOL: loiter and waypoint height, m")
    ap.add_argument("--vtol-loiter-radius", type=float, default=80.0, help="VTOL: loiter radius, m")
    ap.add_argument("--vtol-timeout", type=float, default=600.0,
                    help="VTOL: wall seconds for the whole mission")
    ap.add_argument("--ready-timeout", type=float, default=120.0)
    ap.add_argument("--out", default="px4_flight_out")
    ap.add_argument("--rrd", action="store_true",
                    help="the plant records the flight (sixdof run --rrd OUT/sixdof.rrd); the "
                         "recording's path is scored against the ULog's EKF2 path")
    ap.add_argument("--view", nargs="?", const="", metavar="ADDR",
                    help="the plant shows the flight in a Rerun viewer (sixdof run --view [ADDR])")
    ap.add_argument("--summary-json", metavar="FILE",
                    help="also write the verdict and figures as JSON (tools/campaign.py reads it)")
    args = ap.parse_args()
    if args.fault and not args.plant_gcs_port:
        ap.error("--fault needs --plant-gcs-port")
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    logf = open(os.path.join(out, "flight.txt"), "w")

    def log(s):
        print(s, flush=True)
        logf.write(s + "\n")
        logf.flush()

    # bind before PX4 starts talking
    g = Gcs(f"udpin:127.0.0.1:{args.gcs_port}", 1 + args.instance, log,
            lambda hb: mode_name(hb.custom_mode), who="PX4")
    plant, px4, rootfs = start(args, out, log)
    res = {}
    ok = False
    try:
        if not wait_ready(g, args, log):
            log("PX4 never became ready; see px4.log and sixdof.log in " + out)
            ok = False
        else:
            log(f"ready (PX4 time {g.t_boot_s or 0:.1f} s)")
            if args.vehicle in ("quad", "hexa"):
                ok = fly_quad(g, args, log, res)
            elif args.vehicle == "plane":
                ok = fly_plane(g, args, log, res)
            else:
                ok = fly_vtol(g, args, log, res, rel_alt, landed_state)
        res["real_time_factor"] = g.rtf()
        log(f"real-time factor (PX4 time / wall) {res['real_time_factor']:.2f}")
    finally:
        stop(px4, "px4", log)
        stop(plant, "sixdof", log)
    ulogs = sorted(glob.glob(os.path.join(rootfs, "log", "**", "*.ulg"), recursive=True))
    report_ok = False
    rep = None
    if ulogs:
        dst = os.path.join(out, f"{args.vehicle}.ulg")
        shutil.copy(ulogs[-1], dst)
        log(f"ULog kept: {dst}")
        import ulog_report  # noqa: E402  (tools/ulog_report.py)

        rep = ulog_report.analyse(dst)

        class Tee:
            def write(self, s):
                sys.stdout.write(s)
                logf.write(s)

        ulog_report.print_report(rep, out=Tee())
        report_ok = rep["pass"]
        if args.vehicle == "hexa" and not args.fault and rep.get("failsafe_activations"):
            log(f"hexa: {rep['failsafe_activations']} failsafe activations without a fault")
            report_ok = False
    else:
        log("no ULog found under " + rootfs)
    timeouts = plant_lockstep_timeouts(out)
    if timeouts is not None:
        res["lockstep_timeouts"] = timeouts
        log(f"lockstep timeouts (the plant's count): {timeouts}")
    rrd = os.path.join(out, "sixdof.rrd")
    if args.rrd and ulogs and os.path.exists(rrd):
        import rrd_vs_ulog  # noqa: E402  (tools/rrd_vs_ulog.py)

        cmp_ = rrd_vs_ulog.compare(rrd, os.path.join(out, f"{args.vehicle}.ulg"))
        log("recording vs EKF2: " + " ".join(
            f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in cmp_.items()))
        res.update({f"rrd_{k}": v for k, v in cmp_.items()})
    figures = " ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in res.items())
    log(f"FLIGHT: {'PASS' if ok and report_ok else 'FAIL'} (flight {'ok' if ok else 'failed'}, "
        f"ulog {'ok' if report_ok else 'failed'}) {figures}")
    if args.summary_json:
        write_summary(args.summary_json, ok and report_ok, ok, report_ok, res, rep)
    return 0 if ok and report_ok else 1


def plant_lockstep_timeouts(out):
    """The lockstep timeouts of the plant's last status ("lockstep_timeouts=N" of its
    "plant stopped" line in sixdof.log), or None."""
    import re

    try:
        with open(os.path.join(out, "sixdof.log"), errors="replace") as f:
            found = re.findall(r"lockstep_timeouts=(\d+)", f.read())
    except OSError:
        return None
    return int(found[-1]) if found else None


def write_summary(path, passed, flight_ok, ulog_ok, res, rep):
    """The verdict and figures as one JSON object (NaN written as null)."""
    import json

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    ulog = None
    if rep is not None:
        ulog = {**rep["truth"], "pass": rep["pass"], "problems": rep["problems"],
                "failsafe_activations": rep.get("failsafe_activations"),
                "warnings": len(rep["px4_warnings"])}
    doc = {"pass": passed, "flight_ok": flight_ok, "ulog_ok": ulog_ok, "figures": res,
           "ulog": ulog}
    with open(path, "w") as f:
        json.dump(clean(doc), f, indent=1, default=str)


if __name__ == "__main__":
    sys.exit(main())
