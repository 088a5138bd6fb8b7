#!/usr/bin/env python3
"""Check the plant's ground-station link with MAVProxy, the way a user would see it.

    python3 tools/check_gcs_mavproxy.py --port 14550 [--home 47.397742,8.545594,488] [--arm]

Starts nothing but MAVProxy: the plant must already be sending to 127.0.0.1:PORT
(`sixdof run --gcs udp:127.0.0.1:PORT`). MAVProxy (from the same Python environment) runs
non-interactively, `mavproxy.py --master=udpin:127.0.0.1:PORT --non-interactive --no-state`,
with this very file loaded into it as a MAVProxy module (`--load-module check_gcs_mavproxy`,
found through PYTHONPATH). The module judges from MAVProxy's own state, i.e. after MAVProxy's
link handling, vehicle detection and message bookkeeping (`mpstate.status.msgs`,
`msg_count`, the selected target system, `master.motors_armed()`), that:

* MAVProxy detected a vehicle from its HEARTBEATs, selected it as its target, and the link
  is not in error; the MAV_TYPE is a vehicle (quadrotor, fixed wing, ...), not a GCS;
* ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD and SYS_STATUS arrive at their rates, all finite;
* the attitude is plausible (|roll|, |pitch| < --max-tilt-deg, yaw within +-pi), the position
  is where the plant was told to start (--home, within --pos-tol-m), GLOBAL_POSITION_INT.alt
  agrees with VFR_HUD.alt and relative_alt is near 0 for a vehicle on the ground (--at-rest);
* with --arm: MAVProxy's `arm throttle` (COMMAND_LONG 400) is acknowledged ACCEPTED and the
  HEARTBEAT then shows SAFETY_ARMED to MAVProxy; `disarm` brings it back;
* with --params N: MAVProxy's `param fetch` gets all N simulation parameters (PARAM_VALUE
  with param_count N, every index once), `param set SIM_WIND_SPD 8` is echoed with 8 and
  shows in MAVProxy's parameter table, and `param set SIM_WIND_TURB 9` (out of range) is
  refused: a STATUSTEXT naming it, and the value stays 0.

It writes its verdict as JSON to a file; the outer process prints it and exits 0 (pass),
1 (a check failed), 2 (MAVProxy could not run or gave no verdict in time), 4 (MAVProxy or
pymavlink is not installed).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

CONFIG_ENV = "SIXDOF_GCSCHECK_CONFIG"
MODULE_NAME = "check_gcs_mavproxy"

# ---------------------------------------------------------------------------------------
# Part 1: the MAVProxy module (imported inside MAVProxy).
# ---------------------------------------------------------------------------------------

try:
    from MAVProxy.modules.lib import mp_module
    from pymavlink import mavutil

    HAVE_MAVPROXY = True
except ImportError:  # pragma: no cover - depends on the environment
    HAVE_MAVPROXY = False


def _finite(*values):
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


if HAVE_MAVPROXY:

    class GcsCheckModule(mp_module.MPModule):
        """Watches what MAVProxy makes of the vehicle, then writes a verdict and quits."""

        def __init__(self, mpstate):
            super().__init__(mpstate, MODULE_NAME, "sixdof GCS link check")
            self.cfg = json.loads(os.environ.get(CONFIG_ENV, "{}"))
            self.t0 = time.time()
            self.first_vehicle_msg = None
            self.errors = []
            self.notes = []
            self.seen = {}
            self.non_finite = 0
            self.max_tilt_rad = 0.0
            self.phase = "watch"
            self.phase_t = None
            self.acks = []
            self.armed_seen = False
            self.disarmed_after = False
            self.params = {}
            self.param_count = None
            self.param_indices = set()
            self.statustexts = []
            self.params_result = {}
            self.done = False

        # every message MAVProxy passes to its modules (only from the primary vehicle)
        def mavlink_packet(self, m):
            t = m.get_type()
            if t == "BAD_DATA":
                self.seen["BAD_DATA"] = self.seen.get("BAD_DATA", 0) + 1
                return
            if self.first_vehicle_msg is None:
                self.first_vehicle_msg = time.time()
            self.seen[t] = self.seen.get(t, 0) + 1
            if t == "ATTITUDE":
                if not _finite(m.roll, m.pitch, m.yaw, m.rollspeed, m.pitchspeed, m.yawspeed):
                    self.non_finite += 1
                else:
                    self.max_tilt_rad = max(self.max_tilt_rad, abs(m.roll), abs(m.pitch))
            elif t == "VFR_HUD":
                if not _finite(m.airspeed, m.groundspeed, m.alt, m.climb):
                    self.non_finite += 1
            elif t == "COMMAND_ACK":
                self.acks.append((m.command, m.result))
            elif t == "PARAM_VALUE":
                name = m.param_id if isinstance(m.param_id, str) else m.param_id.decode()
                self.params[name.rstrip("\x00")] = m.param_value
                self.param_count = m.param_count
                self.param_indices.add(m.param_index)
            elif t == "STATUSTEXT":
                self.statustexts.append(m.text)
            elif t == "HEARTBEAT" and self.phase in ("arming", "disarming"):
                armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                if self.phase == "arming" and armed and self.master.motors_armed():
                    self.armed_seen = True
                if self.phase == "disarming" and not armed and not self.master.motors_armed():
                    self.disarmed_after = True

        def idle_task(self):
            if self.done:
                return
            now = time.time()
            timeout = self.cfg.get("timeout_s", 30.0)
            if now - self.t0 > timeout:
                self.errors.append(
                    f"no verdict within {timeout} s (phase {self.phase}; seen {self.seen})"
                )
                return self.finish()
            if self.first_vehicle_msg is None:
                return
            watch = self.cfg.get("watch_s", 4.0)
            if self.phase == "watch" and now - self.first_vehicle_msg >= watch:
                if self.cfg.get("arm"):
                    self.phase, self.phase_t = "arming", now
                    self.mpstate.functions.process_stdin("arm throttle")
                else:
                    return self.start_params(now)
            elif self.phase == "arming":
                if self.armed_seen or now - self.phase_t > 5.0:
                    self.phase, self.phase_t = "disarming", now
                    self.mpstate.functions.process_stdin("disarm")
            elif self.phase == "disarming":
                if self.disarmed_after or now - self.phase_t > 5.0:
                    return self.start_params(now)
            elif self.phase == "param_fetch":
                want = self.cfg.get("params")
                if len(self.param_indices) >= want or now - self.phase_t > 10.0:
                    self.params_result["fetched"] = len(self.param_indices)
                    self.phase, self.phase_t = "param_set", now
                    self.mpstate.functions.process_stdin("param set SIM_WIND_SPD 8")
            elif self.phase == "param_set":
                if self.params.get("SIM_WIND_SPD") == 8.0 or now - self.phase_t > 5.0:
                    self.params_result["set_echo"] = self.params.get("SIM_WIND_SPD")
                    self.params_result["set_table"] = self.mavproxy_param("SIM_WIND_SPD")
                    self.phase, self.phase_t = "param_refuse", now
                    self.mpstate.functions.process_stdin("param set SIM_WIND_TURB 9")
            elif self.phase == "param_refuse":
                said = [t for t in self.statustexts if "SIM_WIND_TURB" in t]
                if said or now - self.phase_t > 5.0:
                    self.params_result["refusal"] = said
                    self.params_result["refused_value"] = self.params.get("SIM_WIND_TURB")
                    return self.finish()

        def start_params(self, now):
            if not self.cfg.get("params"):
                return self.finish()
            self.phase, self.phase_t = "param_fetch", now
            self.mpstate.functions.process_stdin("param fetch")

        def mavproxy_param(self, name):
            """The value in MAVProxy's own parameter table (None if it has none)."""
            table = getattr(self.mpstate, "mav_param", None)
            try:
                return table.get(name) if table is not None else None
            except Exception:  # the table's type differs between MAVProxy releases
                return None

        def evaluate(self):
            cfg = self.cfg
            err = self.errors
            st = self.mpstate.status
            msgs = st.msgs
            link = self.module("link")
            vehicles = sorted(getattr(link, "vehicle_list", set())) if link else []
            target = self.settings.target_system
            watch_s = max(1e-3, (time.time() - self.first_vehicle_msg)) if self.first_vehicle_msg else 0
            res = {
                "vehicles": vehicles,
                "target_system": target,
                "messages": dict(self.seen),
                "msg_count_mavproxy": {k: v for k, v in st.msg_count.items() if "[" not in k},
            }
            if not vehicles:
                err.append("MAVProxy detected no vehicle (no HEARTBEAT from a non-GCS type)")
            if target == 0:
                err.append("MAVProxy selected no target system (HEARTBEAT not from an autopilot?)")
            if self.master is not None and getattr(self.master, "linkerror", False):
                err.append("MAVProxy reports the link in error")
            hb = msgs.get("HEARTBEAT")
            if hb is not None:
                res["heartbeat"] = {
                    "type": int(hb.type),
                    "autopilot": int(hb.autopilot),
                    "base_mode": int(hb.base_mode),
                    "system_status": int(hb.system_status),
                    "sysid": hb.get_srcSystem(),
                    "compid": hb.get_srcComponent(),
                }
                res["mavproxy_vehicle_type"] = getattr(self.mpstate, "vehicle_type", None)
                res["mavproxy_flightmode"] = getattr(self.master, "flightmode", None)
                if hb.type in (mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_TYPE_ONBOARD_CONTROLLER):
                    err.append(f"HEARTBEAT type {hb.type} is not a vehicle")
                if hb.get_srcSystem() == self.settings.source_system:
                    err.append(
                        f"the vehicle's system id {hb.get_srcSystem()} is MAVProxy's own "
                        "(--source-system, 255 by convention for a GCS)"
                    )
                want = cfg.get("mav_type")
                if want is not None and hb.type != want:
                    err.append(f"HEARTBEAT type {hb.type}, expected {want}")
            # rates: the plant sends HEARTBEAT 1 Hz, ATTITUDE 10 Hz, GLOBAL_POSITION_INT 5 Hz,
            # VFR_HUD 4 Hz, SYS_STATUS 1 Hz; ask for at least half of each over the watch
            # window (the first and last periods may fall outside it)
            need_hz = {"HEARTBEAT": 0.5, "ATTITUDE": 5.0, "GLOBAL_POSITION_INT": 2.5,
                       "VFR_HUD": 2.0, "SYS_STATUS": 0.5}
            rates = {}
            for name, hz in need_hz.items():
                n = self.seen.get(name, 0)
                rates[name] = round(n / watch_s, 2) if watch_s else 0.0
                if name not in msgs:
                    err.append(f"MAVProxy never saw {name}")
                elif watch_s and n < hz * watch_s * 0.8 - 1:
                    err.append(f"{name}: {n} in {watch_s:.1f} s ({rates[name]} Hz < {hz} Hz)")
            res["rates_hz"] = rates
            if self.non_finite:
                err.append(f"{self.non_finite} messages with NaN/inf fields")
            if self.seen.get("BAD_DATA"):
                err.append(f"{self.seen['BAD_DATA']} bad frames")
            att = msgs.get("ATTITUDE")
            if att is not None:
                res["attitude_deg"] = [round(math.degrees(v), 3) for v in (att.roll, att.pitch, att.yaw)]
                tilt = math.radians(cfg.get("max_tilt_deg", 10.0))
                if self.max_tilt_rad > tilt:
                    err.append(f"tilt {math.degrees(self.max_tilt_rad):.1f} deg > {math.degrees(tilt):.1f}")
                if not -math.pi - 1e-3 <= att.yaw <= math.pi + 1e-3:
                    err.append(f"ATTITUDE.yaw {att.yaw} outside +-pi")
            gpi = msgs.get("GLOBAL_POSITION_INT")
            if gpi is not None:
                lat, lon, alt = gpi.lat * 1e-7, gpi.lon * 1e-7, gpi.alt * 1e-3
                res["position"] = {"lat_deg": lat, "lon_deg": lon, "alt_m": alt,
                                   "relative_alt_m": gpi.relative_alt * 1e-3,
                                   "hdg_cdeg": gpi.hdg}
                if not (-90 <= lat <= 90 and -180 <= lon <= 180) or (lat == 0 and lon == 0 and
                                                                    cfg.get("home") is not None and
                                                                    cfg["home"][:2] != [0, 0]):
                    err.append(f"position {lat}, {lon} not plausible")
                home = cfg.get("home")
                if home is not None:
                    dn = (lat - home[0]) * math.pi / 180 * 6.371e6
                    de = (lon - home[1]) * math.pi / 180 * 6.371e6 * math.cos(math.radians(home[0]))
                    tol = cfg.get("pos_tol_m", 5.0)
                    if math.hypot(dn, de) > tol:
                        err.append(f"position {math.hypot(dn, de):.1f} m from home (> {tol} m)")
                    if len(home) > 2 and abs(alt - home[2]) > cfg.get("alt_tol_m", 5.0):
                        err.append(f"alt {alt:.2f} m, home {home[2]} m")
                if cfg.get("at_rest", True) and abs(gpi.relative_alt) > 2000:
                    err.append(f"relative_alt {gpi.relative_alt} mm at rest (> 2 m)")
                if not (0 <= gpi.hdg <= 35999 or gpi.hdg == 65535):
                    err.append(f"hdg {gpi.hdg} cdeg out of range")
                hud = msgs.get("VFR_HUD")
                if hud is not None:
                    res["vfr_hud"] = {"alt_m": hud.alt, "groundspeed_mps": hud.groundspeed,
                                      "heading_deg": hud.heading, "throttle_pct": hud.throttle}
                    if abs(hud.alt - alt) > 1.0:
                        err.append(f"VFR_HUD.alt {hud.alt:.2f} m vs GLOBAL_POSITION_INT {alt:.2f} m")
                    if cfg.get("at_rest", True) and hud.groundspeed > 0.5:
                        err.append(f"groundspeed {hud.groundspeed:.2f} m/s at rest")
            if cfg.get("arm"):
                arm_cmd = mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM
                results = [r for (c, r) in self.acks if c == arm_cmd]
                res["arm_acks"] = results
                res["armed_seen"] = self.armed_seen
                res["disarmed_after"] = self.disarmed_after
                if not results or results[0] != mavutil.mavlink.MAV_RESULT_ACCEPTED:
                    err.append(f"arm throttle: COMMAND_ACK results {results}, expected ACCEPTED first")
                if not self.armed_seen:
                    err.append("MAVProxy never saw the vehicle armed after `arm throttle`")
                if not self.disarmed_after:
                    err.append("MAVProxy did not see the vehicle disarmed after `disarm`")
            want = cfg.get("params")
            if want:
                pr = self.params_result
                res["params"] = dict(pr, param_count=self.param_count)
                if self.param_count != want:
                    err.append(f"PARAM_VALUE param_count {self.param_count}, expected {want}")
                if self.param_indices != set(range(want)):
                    err.append(f"param fetch got indices {sorted(self.param_indices)}, expected 0..{want - 1}")
                if pr.get("set_echo") != 8.0:
                    err.append(f"param set SIM_WIND_SPD 8: echoed {pr.get('set_echo')}")
                if pr.get("set_table") not in (None, 8.0):
                    err.append(f"MAVProxy's table has SIM_WIND_SPD = {pr.get('set_table')}")
                if not pr.get("refusal"):
                    err.append("param set SIM_WIND_TURB 9: no STATUSTEXT refusal")
                if pr.get("refused_value") != 0.0:
                    err.append(f"SIM_WIND_TURB is {pr.get('refused_value')} after the refused set")
            res["errors"] = err
            res["pass"] = not err
            return res

        def finish(self):
            self.done = True
            try:
                res = self.evaluate()
            except Exception as exc:  # report, never hang MAVProxy
                res = {"pass": False, "errors": [f"evaluation raised {exc!r}"]}
            path = self.cfg.get("result_path")
            if path:
                with open(path + ".tmp", "w") as f:
                    json.dump(res, f, indent=1, default=str)
                os.replace(path + ".tmp", path)
            print(f"{MODULE_NAME}: verdict {'PASS' if res.get('pass') else 'FAIL'}", flush=True)
            # MAVProxy <= 1.8.74 stops on status.exit, later releases on status.stop_event
            self.mpstate.status.exit = True
            stop = getattr(self.mpstate.status, "stop_event", None)
            if stop is not None:
                stop.set()

    def init(mpstate):
        """MAVProxy's module entry point."""
        return GcsCheckModule(mpstate)


# ---------------------------------------------------------------------------------------
# Part 2: the command line (runs MAVProxy).
# ---------------------------------------------------------------------------------------

def find_mavproxy():
    here = os.path.join(os.path.dirname(sys.executable), "mavproxy.py")
    if os.path.exists(here):
        return here
    return shutil.which("mavproxy.py")


def main(argv=None):
    p = argparse.ArgumentParser(description="Check the plant's GCS link with MAVProxy.")
    p.add_argument("--port", type=int, required=True, help="UDP port the plant sends GCS telemetry to")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--home", default=None, help="LAT,LON[,ALT_M] the plant started at")
    p.add_argument("--pos-tol-m", type=float, default=5.0)
    p.add_argument("--alt-tol-m", type=float, default=5.0)
    p.add_argument("--max-tilt-deg", type=float, default=10.0)
    p.add_argument("--mav-type", type=int, default=None, help="expected HEARTBEAT type (2 = quadrotor)")
    p.add_argument("--not-at-rest", dest="at_rest", action="store_false",
                   help="the vehicle may be moving (skip the relative_alt/groundspeed checks)")
    p.add_argument("--arm", action="store_true", help="also arm and disarm through MAVProxy")
    p.add_argument("--params", type=int, default=0, metavar="N",
                   help="also fetch, set and refuse the plant's N simulation parameters")
    p.add_argument("--watch", type=float, default=4.0, help="seconds of telemetry to watch")
    p.add_argument("--timeout", type=float, default=40.0, help="wall seconds for the whole check")
    p.add_argument("--verbose", action="store_true", help="print MAVProxy's output")
    args = p.parse_args(argv)

    if not HAVE_MAVPROXY:
        print("check_gcs_mavproxy: MAVProxy/pymavlink not installed; pip install -r tools/requirements.txt",
              file=sys.stderr)
        return 4
    mavproxy = find_mavproxy()
    if mavproxy is None:
        print("check_gcs_mavproxy: mavproxy.py not found next to this Python or on PATH", file=sys.stderr)
        return 4
    home = None
    if args.home:
        try:
            home = [float(v) for v in args.home.split(",")]
            assert len(home) in (2, 3)
        except (ValueError, AssertionError):
            p.error("--home wants LAT,LON or LAT,LON,ALT_M")

    tmp = tempfile.mkdtemp(prefix="sixdof-gcscheck-")
    result_path = os.path.join(tmp, "verdict.json")
    cfg = {
        "result_path": result_path,
        "home": home,
        "pos_tol_m": args.pos_tol_m,
        "alt_tol_m": args.alt_tol_m,
        "max_tilt_deg": args.max_tilt_deg,
        "mav_type": args.mav_type,
        "at_rest": args.at_rest,
        "arm": args.arm,
        "params": args.params,
        "watch_s": args.watch,
        "timeout_s": args.timeout - 5.0,
    }
    env = dict(os.environ)
    env[CONFIG_ENV] = json.dumps(cfg)
    here = os.path.dirname(os.path.abspath(__file__))
    env["PYTHONPATH"] = here + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    cmd = [
        sys.executable,
        mavproxy,
        f"--master=udpin:{args.host}:{args.port}",
        "--non-interactive",
        "--no-state",
        # the modules a user's session would use for this, without the ones that reach
        # the network (terrain, adsb) or the disk
        "--default-modules=arm,mode,cmdlong,misc,battery,rc,param",
        f"--load-module={MODULE_NAME}",
    ]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, env=env, cwd=tmp, text=True)
    try:
        out, _ = proc.communicate(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    wall = time.monotonic() - t0
    if args.verbose:
        print(out)
    if not os.path.exists(result_path):
        print(out)
        print(f"check_gcs_mavproxy: FAIL MAVProxy gave no verdict in {wall:.1f} s (exit {proc.returncode})")
        return 2
    with open(result_path) as f:
        res = json.load(f)
    shutil.rmtree(tmp, ignore_errors=True)
    detected = [line for line in out.splitlines() if "Detected vehicle" in line or "online system" in line]
    for line in detected:
        print(f"check_gcs_mavproxy: MAVProxy said: {line.strip()}")
    print(f"check_gcs_mavproxy: MAVProxy ran {wall:.1f} s; vehicles {res.get('vehicles')}, "
          f"target system {res.get('target_system')}")
    for key in ("heartbeat", "mavproxy_vehicle_type", "mavproxy_flightmode", "rates_hz", "attitude_deg",
                "position", "vfr_hud", "arm_acks", "armed_seen", "disarmed_after", "params", "messages"):
        if key in res:
            print(f"check_gcs_mavproxy: {key}: {res[key]}")
    for e in res.get("errors", []):
        print(f"check_gcs_mavproxy: FAIL {e}")
    verdict = "PASS" if res.get("pass") else "FAIL"
    if verdict == "FAIL" and not args.verbose:
        print("check_gcs_mavproxy: MAVProxy output follows\n" + out)
    print(f"check_gcs_mavproxy: RESULT {verdict}", flush=True)
    return 0 if res.get("pass") else 1


if __name__ == "__main__":
    sys.exit(main())
