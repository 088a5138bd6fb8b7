#!/usr/bin/env python3
"""Fly real ArduPilot SITL (ArduCopter or ArduPlane) against `sixdof run --link
ardupilot-json`, as a ground station would, and score the flight.

Given an ArduPilot checkout that you built yourself for SITL (`./waf configure --board sitl`
then `./waf copter` / `./waf plane`; nothing of ArduPilot lives in this repository), this
script

1. runs everything in a private network namespace that has only loopback (`unshare -n`,
   or `unshare -rn` when not root): ArduPilot SITL binds every interface, and this keeps
   it (and the plant) off the machine's network,
2. starts `sixdof run --link ardupilot-json --airframe quadx|plane --instance N` (UDP
   9002+10N), then `build/sitl/bin/arducopter|arduplane --model JSON:127.0.0.1 --defaults
   <Tools/autotest param files>[,<extra>] -I N -w --home LAT,LON,ALT,0` in a fresh working
   directory,
3. connects to ArduPilot's MAVLink TCP port 5760+10N with pymavlink (SITL waits for this
   client before it sends servo packets), waits for pre-arm good (SYS_STATUS pre-arm health
   bit) and GPS 3-D fix, then flies:
   * copter: GUIDED, arm, MAV_CMD_NAV_TAKEOFF to 10 m, hold 30 s (ArduPilot's own
     altitude within +-0.5 m of 10 m, and horizontal drift reported), LAND, auto-disarm;
   * plane: a mission of NAV_TAKEOFF (runway), NAV_LOITER_TURNS (2 turns, 100 m radius)
     and NAV_RETURN_TO_LAUNCH, flown in AUTO; passes when the loiter completed 2 laps and
     the plane is back within 200 m of home in RTL,
   * quadplane (ArduPlane, Q_ENABLE 1, on airframes/quadplane.toml): AUTO with a VTOL
     take-off, the transition, a loiter turn, then QLAND (fly_quadplane says what passes),
4. scores ArduPilot's estimate against the plant's truth (the `--log` CSV),
5. stops both and keeps ArduPilot's dataflash logs (logs/*.BIN) in --out.

Prints one line per phase and "FLIGHT: PASS|FAIL" with the figures. `--summary-json FILE`
also writes them as one JSON object: `pass` and `figures` (hold errors, the plant's true
height error over the hold, the dataflash scores of the estimate against the truth,
real-time factor). Exit 0 pass, 1 fail, 2 setup error, 4 pymavlink missing.

Example:
    tools/ardupilot_sitl_flight.py --ardupilot ~/ardupilot --vehicle copter --out /tmp/ap-copter
"""

import argparse
import csv
import math
import os
import shutil
import socket
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
try:
    from mavgcs import (VTOL_STATE, Gcs, LoiterLaps, Runway, ground_distance_m,
                        loiter_then_rtl, mav, mavutil, stop, vtol_sequence_seen, vtol_state)
except ImportError as exc:  # pragma: no cover
    print(f"ardupilot_sitl_flight: pymavlink missing ({exc}); "
          "pip install -r tools/requirements.txt", file=sys.stderr)
    sys.exit(4)

# vehicle: (binary under build/sitl/bin, ArduPilot default parameter files as
# Tools/autotest/pysim/vehicleinfo.py picks them for SITL's "X" and "plane" frames,
# sixdof airframe). copter.parm alone is SITL's default "+" quad (FRAME_TYPE 0); quadx is an
# X, so copter-X.parm (FRAME_TYPE 1) goes on top, exactly as `sim_vehicle.py -f X` does.
VEHICLES = {
    "copter": ("arducopter", ["Tools/autotest/default_params/copter.parm",
                              "Tools/autotest/default_params/copter-X.parm"], "quadx"),
    "plane": ("arduplane", ["Tools/autotest/models/plane.parm"], "plane"),
    # ArduPlane with Q_ENABLE 1 (quad-X lift motors on SERVO5..8), as sim_vehicle.py's
    # "quadplane" frame loads it
    "quadplane": ("arduplane", ["Tools/autotest/default_params/quadplane.parm"], "quadplane"),
}
# The plant's airframe, not ArduPilot's SITL models, so some defaults describe another
# aircraft; these set what an owner sets for this one (each with its reason).
VEHICLE_PARAMS = {
    "copter": {},
    "plane": {
        # Ultra Stick 25e (airframes/plane.toml): trimmed level at 17 m/s with ~50 %
        # throttle; models/plane.parm's 22 m/s cruise is its own 'plane' model's.
        "AIRSPEED_CRUISE": 17,
        "AIRSPEED_MIN": 12,
        "AIRSPEED_MAX": 25,
    },
    "quadplane": {
        # PX4's Gazebo standard VTOL (airframes/quadplane.toml): trimmed level at 15 m/s on
        # a quarter of the pusher (sixdof trim quadplane: 0.2475), stall near 7.3 m/s;
        # quadplane.parm's 25 m/s cruise and 18 m/s assist speed are its own SITL model's.
        "AIRSPEED_CRUISE": 15,
        "AIRSPEED_MIN": 11,
        "AIRSPEED_MAX": 22,
        "TRIM_THROTTLE": 25,
        "Q_ASSIST_SPEED": 9,
    },
}

# ArduPilot custom modes (ArduCopter/mode.h, ArduPlane/mode.h)
COPTER_GUIDED, COPTER_LAND = 4, 9
PLANE_AUTO = 10
PLANE_QLAND = 20

HOME = (47.397742, 8.545594, 488.0)  # the same home as the PX4 runs (deg, deg, m)


def in_private_netns(argv):
    """Re-run this script inside `unshare -n` (only loopback, brought up); returns only when
    already inside."""
    if os.environ.get("SIXDOF_AP_NETNS") == "1":
        try:
            subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"ardupilot_sitl_flight: cannot bring up loopback in the private network "
                  f"namespace ({exc}); iproute2's `ip` is needed, or pass --no-netns",
                  file=sys.stderr)
            sys.exit(2)
        return
    env = dict(os.environ, SIXDOF_AP_NETNS="1")
    flags = "-n" if os.geteuid() == 0 else "-rn"
    cmd = ["unshare", flags, "--", sys.executable, os.path.abspath(__file__)] + argv
    try:
        os.execvpe("unshare", cmd, env)
    except OSError as exc:
        print(f"ardupilot_sitl_flight: cannot run unshare ({exc}); pass --no-netns to run "
              "ArduPilot in this network namespace (its ports 5760+ must be free)",
              file=sys.stderr)
        sys.exit(2)


def wait_tcp(port, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return True
        except OSError:
            time.sleep(0.2)
    return False


def start(args, out, log):
    binary, parms, airframe = VEHICLES[args.vehicle]
    ap_bin = os.path.join(args.ardupilot, "build", "sitl", "bin", binary)
    if not os.path.isfile(ap_bin):
        log(f"no ArduPilot SITL binary at {ap_bin} (./waf configure --board sitl; ./waf "
            f"{'copter' if args.vehicle == 'copter' else 'plane'})")
        sys.exit(2)
    if not os.path.isfile(args.sixdof):
        log(f"no sixdof binary at {args.sixdof} (cargo build --release)")
        sys.exit(2)
    defaults = [os.path.join(args.ardupilot, p) for p in parms]
    extra = dict(VEHICLE_PARAMS[args.vehicle])
    for kv in args.param:
        k, v = kv.split("=", 1)
        extra[k] = v
    if extra:
        path = os.path.join(out, "extra.parm")
        with open(path, "w") as f:
            for k, v in extra.items():
                f.write(f"{k} {v}\n")
        defaults.append(path)
    home = ",".join(f"{x}" for x in HOME)
    plant_cmd = [args.sixdof, "run", "--link", "ardupilot-json",
                 "--airframe", args.airframe or airframe, "--instance", str(args.instance),
                 "--log", os.path.join(out, "sixdof.csv"),
                 "--seed", str(args.seed), "--quiet"]
    # a world file (wind, [params]) must start the vehicle at HOME, ArduPilot's --home
    plant_cmd += ["--world", os.path.abspath(args.world)] if args.world else ["--home", home]
    log("plant: " + " ".join(plant_cmd))
    plant = subprocess.Popen(plant_cmd, stdout=open(os.path.join(out, "sixdof.log"), "w"),
                             stderr=subprocess.STDOUT, start_new_session=True)
    time.sleep(0.3)
    workdir = os.path.join(out, "ardupilot")
    shutil.rmtree(workdir, ignore_errors=True)  # fresh eeprom.bin and logs/
    os.makedirs(workdir)
    ap_cmd = [ap_bin, "--model", "JSON:127.0.0.1", "--defaults", ",".join(defaults),
              "-I", str(args.instance), "-w", "--home", home + ",0", "--speedup",
              str(args.speedup)]
    log("ardupilot: " + " ".join(ap_cmd))
    ap = subprocess.Popen(ap_cmd, cwd=workdir, stdout=open(os.path.join(out, "ardupilot.log"), "w"),
                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                          start_new_session=True)
    return plant, ap, workdir


def mode_name(hb):
    return mavutil.mode_string_v10(hb)


def set_mode(g, custom_mode, log):
    r = g.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)
    ok = r == mav.MAV_RESULT_ACCEPTED and g.wait(
        lambda: g.hb is not None and g.hb.custom_mode == custom_mode, 5, "mode change")
    log(f"mode {g.mode} (result {r})")
    return ok


def wait_ready(g, args, log):
    log("waiting for ArduPilot: heartbeat, GPS 3-D fix, pre-arm checks good")
    if not g.wait(lambda: g.hb is not None, 60, "ArduPilot heartbeat"):
        return False
    # ArduPilot streams on request (GCS_MAVLink SRn_ rates): everything at 10 Hz, then the
    # position messages faster for the hold figures.
    g.m.mav.request_data_stream_send(g.ts, 1, mav.MAV_DATA_STREAM_ALL, 10, 1)
    for mid, hz in ((mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20),
                    (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20),
                    (mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5),
                    (mav.MAVLINK_MSG_ID_HOME_POSITION, 1)):
        g.set_interval(mid, hz)

    def ready():
        st, gps = g.last.get("SYS_STATUS"), g.last.get("GPS_RAW_INT")
        prearm = bool(st and st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK)
        return prearm and gps is not None and gps.fix_type >= 3 and "HOME_POSITION" in g.last

    return g.wait(ready, args.ready_timeout, "pre-arm good + GPS fix + home")


def rel_alt(g):
    gp = g.last.get("GLOBAL_POSITION_INT")
    return gp.relative_alt * 1e-3 if gp else float("nan")


def fly_copter(g, args, log, res):
    if not set_mode(g, COPTER_GUIDED, log) or not g.arm(15):
        return False
    r = g.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, args.alt)
    log(f"takeoff to {args.alt:.0f} m commanded (result {r})")
    if not g.wait(lambda: rel_alt(g) > args.alt - 0.3, 60, "takeoff altitude"):
        return False
    log(f"takeoff done: {rel_alt(g):.2f} m, settling {args.settle:.0f} s")
    g.wait_sim(args.settle, "settle")
    lp = g.last["LOCAL_POSITION_NED"]
    hp = g.last["HOME_POSITION"]
    t0, n0 = g.t_boot_s, len(g.samples)
    g.wait_sim(args.hold, "hold window")
    n, dz, dh = g.hold_figures(n0, t0, args.hold, lp.x, lp.y, hp.z - args.alt)
    res.update(hold_t0_s=t0, hold_samples=n, hold_alt_err_max_m=dz, hold_pos_err_max_m=dh)
    hold_ok = n > 0 and dz <= args.hold_alt_tol and dh <= args.hold_pos_tol
    res["hold_pass"] = hold_ok
    log(f"hold {args.hold:.0f} s ({n} samples): altitude error max {dz:.3f} m (limit "
        f"{args.hold_alt_tol}), horizontal drift max {dh:.3f} m (limit {args.hold_pos_tol}) "
        f"-> {'ok' if hold_ok else 'FAIL'}")
    if not set_mode(g, COPTER_LAND, log):
        return False
    landed = g.wait(lambda: (e := g.last.get("EXTENDED_SYS_STATE")) is not None
                    and e.landed_state == mav.MAV_LANDED_STATE_ON_GROUND, 90, "landed")
    disarmed = g.wait(lambda: not g.armed, 30, "auto-disarm")
    res["landed_disarmed"] = landed and disarmed
    log(f"landed {landed}, disarmed {disarmed}")
    return hold_ok and landed and disarmed


def fly_plane(g, args, log, res):
    rw = Runway(g)
    f = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    loiter_c = rw.ahead(700, 0)
    # seq 0 is home (ArduPilot overwrites it); NAV_TAKEOFF p1 = minimum pitch (deg);
    # NAV_LOITER_TURNS p1 = turns, p3 = radius (m, > 0 clockwise)
    items = [(mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, rw.lat0, rw.lon0, 0.0),
             (f, mav.MAV_CMD_NAV_TAKEOFF, 12.0, 0, 0, 0, *rw.ahead(0, 0), 30.0),
             (f, mav.MAV_CMD_NAV_LOITER_TURNS, 2.0, 0, 100.0, 0, *loiter_c, args.alt_plane),
             (f, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0.0, 0.0, 0.0)]
    if not g.upload_mission(items):
        log("mission upload failed")
        return False
    log(f"mission uploaded: takeoff, 2 loiter turns r 100 m, RTL "
        f"(runway heading {math.degrees(rw.psi):.1f} deg)")
    if not g.arm(15) or not set_mode(g, PLANE_AUTO, log):
        return False
    return loiter_then_rtl(g, rw, loiter_c, 100.0, 2, 2, "RTL", log, res)


def fly_quadplane(g, args, log, res):
    """AUTO: NAV_VTOL_TAKEOFF to 20 m (a vertical climb in its Q position hold), the
    transition on to a waypoint, one NAV_LOITER_TURNS of 80 m, a waypoint back toward home;
    then QLAND (the vertical landing with its back-transition) at that waypoint. Scored by
    the VTOL states ArduPlane reports (multicopter, transition, fixed wing, back to
    multicopter: QLAND has no back-transition state of its own), the climb to 20 m before
    the transition, the loiter's lap, the landing within 20 m of the QLAND point and
    auto-disarm."""
    rw = Runway(g)
    f = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    loiter_c = rw.ahead(500, 0)
    back = rw.ahead(60, 0)
    items = [(mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, rw.lat0, rw.lon0, 0.0),
             (f, mav.MAV_CMD_NAV_VTOL_TAKEOFF, 0, 0, 0, 0, rw.lat0, rw.lon0, 20.0),
             (f, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, *rw.ahead(250, 0), 40.0),
             (f, mav.MAV_CMD_NAV_LOITER_TURNS, 1.0, 0, 80.0, 0, *loiter_c, 40.0),
             (f, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, *back, 30.0),
             (f, mav.MAV_CMD_NAV_LOITER_UNLIM, 0, 0, 0, 0, *back, 30.0)]
    if not g.upload_mission(items):
        log("mission upload failed")
        return False
    log("mission uploaded: VTOL take-off to 20 m, waypoint, 1 loiter turn r 80 m, waypoint "
        "60 m from home, then QLAND there")
    if not g.arm(15) or not set_mode(g, PLANE_AUTO, log):
        return False
    states, laps = [], LoiterLaps(loiter_c, 80.0)
    climb = {"q_max_alt_m": 0.0}

    def watch(until):
        def cond():
            s = vtol_state(g)
            if s is not None and (not states or states[-1] != s):
                states.append(s)
                log(f"vtol state {VTOL_STATE.get(s, s)} at height {rel_alt(g):.1f} m, mode {g.mode}")
            # the climb: in multicopter flight before the first transition (ArduPlane
            # reports FW while it waits on the ground in AUTO)
            if s == mav.MAV_VTOL_STATE_MC and mav.MAV_VTOL_STATE_TRANSITION_TO_FW not in states:
                climb["q_max_alt_m"] = max(climb["q_max_alt_m"], rel_alt(g))
            mc, gp = g.last.get("MISSION_CURRENT"), g.last.get("GLOBAL_POSITION_INT")
            if mc is not None and gp is not None and mc.seq == 3:
                laps.update(gp)
            return until()
        return cond

    ok = g.wait(watch(lambda: max(g.reached, default=-1) >= 4), 600, "the last waypoint")
    ok = ok and set_mode(g, PLANE_QLAND, log)
    landed = ok and g.wait(watch(lambda: not g.armed), 240, "QLAND landed and disarmed")
    names = [VTOL_STATE.get(s, str(s)) for s in states]
    res["vtol_states"] = "-".join(names)
    # ArduPlane's QLAND goes from FW to MC without a TRANSITION_TO_MC state
    res["vtol_sequence_ok"] = vtol_sequence_seen(names, ("MC", "TRANSITION_TO_FW", "FW", "MC"))
    res["q_climb_max_m"] = climb["q_max_alt_m"]
    res["mission_reached"] = sorted(g.reached)
    res["loiter_laps"] = laps.laps
    res["loiter_radius_mean_m"] = laps.mean_radius_m
    res["land_dist_m"] = g.distance_from_m(*back)
    res["landed_disarmed"] = landed
    log(f"vtol states {res['vtol_states']}, Q climb to {climb['q_max_alt_m']:.1f} m, reached "
        f"{res['mission_reached']}, loiter {laps.laps:.2f} laps r {laps.mean_radius_m:.1f} m, "
        f"landed {res['land_dist_m']:.1f} m from the QLAND point, disarmed {landed}")
    return landed and res["vtol_sequence_ok"] and climb["q_max_alt_m"] > 18.0 \
        and laps.laps >= 0.9 and res["land_dist_m"] < 20.0


def truth_hold(csv_path, t0, seconds, alt):
    """The plant's true height above its start (m) over the hold window: max |h - alt|.
    ArduPilot's clock follows the plant's (lockstep on the JSON timestamp): the CSV's t_s and
    ArduPilot's time_boot agreed within 0.07 s at lift-off (SIM altitude vs the CSV), so a
    30 s window is the same window."""
    hs = []
    with open(csv_path) as f:
        rows = csv.DictReader(f)
        h0 = None
        for row in rows:
            h = -float(row["down_m"])
            if h0 is None:
                h0 = h
            t = float(row["t_s"])
            if t0 <= t <= t0 + seconds:
                hs.append(h - h0)
    return max((abs(h - alt) for h in hs), default=float("nan"))


def dataflash_scores(path):
    """ArduPilot's estimate against the plant's truth, from the dataflash log: ATT (the
    AHRS attitude) and POS (its position) against SIM, which SITL logs from the JSON state
    it received from the plant. Returns RMS/max attitude error (deg, the rotation angle
    between the two attitudes), RMS/max horizontal and vertical position error (m), over the
    whole log, on the ground and in the air (the estimate should track the truth throughout)."""
    m = mavutil.mavlink_connection(path)
    sim = None
    att_err, h_err, v_err = [], [], []
    while True:
        msg = m.recv_match(type=["SIM", "ATT", "POS"])
        if msg is None:
            break
        t = msg.get_type()
        if t == "SIM":
            sim = msg
        elif sim is None:
            continue
        elif t == "ATT":
            # rotation angle between the two attitudes from their Euler angles (3-2-1)
            qa = euler_quat(msg.Roll, msg.Pitch, msg.Yaw)
            qs = euler_quat(sim.Roll, sim.Pitch, sim.Yaw)
            dot = abs(sum(a * b for a, b in zip(qa, qs)))
            att_err.append(math.degrees(2 * math.acos(min(1.0, dot))))
        elif t == "POS":
            h_err.append(ground_distance_m(sim.Lat, sim.Lng, msg.Lat, msg.Lng))
            v_err.append(msg.Alt - sim.Alt)

    def rms(xs):
        return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")

    return {"att_err_rms_deg": rms(att_err), "att_err_max_deg": max(att_err, default=math.nan),
            "pos_h_err_rms_m": rms(h_err), "pos_h_err_max_m": max(h_err, default=math.nan),
            "pos_v_err_rms_m": rms(v_err)}


def euler_quat(roll_deg, pitch_deg, yaw_deg):
    """Hamilton quaternion (w, x, y, z), body to NED, from 3-2-1 Euler angles in degrees."""
    r, p, y = (math.radians(a) / 2 for a in (roll_deg, pitch_deg, yaw_deg))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ardupilot", required=True,
                    help="ArduPilot checkout built for SITL (has build/sitl/bin/)")
    ap.add_argument("--vehicle", choices=sorted(VEHICLES), default="copter")
    ap.add_argument("--sixdof", default=os.path.join(REPO, "target", "release", "sixdof"))
    ap.add_argument("--airframe", help="sixdof airframe (name or file) instead of quadx/plane")
    ap.add_argument("--instance", type=int, default=0, help="ArduPilot -I N (and sixdof's)")
    ap.add_argument("--speedup", type=float, default=1.0, help="ArduPilot --speedup")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="extra ArduPilot parameter (a defaults file line)")
    ap.add_argument("--alt", type=float, default=10.0, help="copter takeoff altitude, m")
    ap.add_argument("--hold", type=float, default=30.0, help="copter hold window, s")
    ap.add_argument("--settle", type=float, default=5.0, help="copter settle before hold, s")
    ap.add_argument("--alt-plane", type=float, default=60.0, help="plane loiter altitude, m")
    ap.add_argument("--hold-alt-tol", type=float, default=0.5, help="copter hold altitude limit, m")
    ap.add_argument("--hold-pos-tol", type=float, default=float("inf"),
                    help="copter hold horizontal limit, m (default: reported only)")
    ap.add_argument("--world", help="sixdof world file (wind, [params]) starting at the home")
    ap.add_argument("--ready-timeout", type=float, default=180.0)
    ap.add_argument("--no-netns", action="store_true",
                    help="do not enter a private network namespace (ports must be free)")
    ap.add_argument("--out", default="ardupilot_flight_out")
    ap.add_argument("--summary-json", metavar="FILE",
                    help="also write the verdict and figures as JSON (tools/campaign.py reads it)")
    args = ap.parse_args()
    if not args.no_netns:
        in_private_netns(sys.argv[1:])
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    args.ardupilot = os.path.abspath(args.ardupilot)
    logf = open(os.path.join(out, "flight.txt"), "w")

    def log(s):
        print(s, flush=True)
        logf.write(s + "\n")
        logf.flush()

    plant, ardu, workdir = start(args, out, log)
    res = {}
    ok = False
    try:
        port = 5760 + 10 * args.instance
        if not wait_tcp(port, 30):
            log(f"ArduPilot never listened on TCP {port}; see {out}/ardupilot.log")
            return 2
        g = Gcs(f"tcp:127.0.0.1:{port}", 1, log, mode_name, who="ArduPilot")
        if not wait_ready(g, args, log):
            log("ArduPilot never became ready; see ardupilot.log and sixdof.log in " + out)
        else:
            log(f"ready (ArduPilot time {g.t_boot_s or 0:.1f} s)")
            fly = {"copter": fly_copter, "plane": fly_plane, "quadplane": fly_quadplane}
            ok = fly[args.vehicle](g, args, log, res)
        res["real_time_factor"] = g.rtf()
        log(f"real-time factor (ArduPilot time / wall) {res['real_time_factor']:.2f}")
    finally:
        stop(ardu, "ardupilot", log)
        stop(plant, "sixdof", log)
    if "hold_t0_s" in res:
        res["truth_hold_alt_err_max_m"] = truth_hold(os.path.join(out, "sixdof.csv"),
                                                     res["hold_t0_s"], args.hold, args.alt)
        log(f"truth over the hold window: height error max "
            f"{res['truth_hold_alt_err_max_m']:.3f} m")
    logs = os.path.join(workdir, "logs")
    for name in sorted(os.listdir(logs)) if os.path.isdir(logs) else []:
        if name.upper().endswith(".BIN"):
            shutil.copy(os.path.join(logs, name), os.path.join(out, name))
            log(f"dataflash log kept: {os.path.join(out, name)}")
            sc = dataflash_scores(os.path.join(out, name))
            res.update(sc)
            log(f"  ArduPilot estimate vs plant truth (ATT, POS vs SIM): attitude RMS "
                f"{sc['att_err_rms_deg']:.3f} deg (max {sc['att_err_max_deg']:.3f}), horizontal "
                f"RMS {sc['pos_h_err_rms_m']:.3f} m (max {sc['pos_h_err_max_m']:.3f}), vertical "
                f"RMS {sc['pos_v_err_rms_m']:.3f} m")
    figures = " ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in res.items())
    log(f"FLIGHT: {'PASS' if ok else 'FAIL'} {figures}")
    if args.summary_json:
        write_summary(args.summary_json, ok, res)
    return 0 if ok else 1


def write_summary(path, passed, res):
    """The verdict and figures as one JSON object (NaN written as null)."""
    import json

    figures = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
               for k, v in res.items()}
    with open(path, "w") as f:
        json.dump({"pass": passed, "figures": figures}, f, indent=1, default=str)


if __name__ == "__main__":
    sys.exit(main())
