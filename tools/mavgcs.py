"""A minimal MAVLink ground station for the flight scripts (pymavlink), shared by
tools/px4_sitl_flight.py and tools/ardupilot_sitl_flight.py.

It keeps the latest message of each type from the autopilot, sends a GCS heartbeat once a
second, prints the autopilot's STATUSTEXTs, retries COMMAND_LONG until acknowledged, uploads
missions with the MAVLink mission protocol (mavlink.io/en/services/mission.html), and
records the autopilot's LOCAL_POSITION_NED (its own estimate) for hold checks and the
real-time factor. Autopilot-specific parts (mode names, how readiness is announced) stay in
the scripts.
"""

import math
import os
import signal
import subprocess
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

R_EARTH_M = 6378137.0  # WGS-84 a; waypoint offsets of < 1 km only (flat-Earth placing)


# EXTENDED_SYS_STATE.vtol_state (MAV_VTOL_STATE), PX4's and ArduPlane's alike.
VTOL_STATE = {0: "UNDEFINED", 1: "TRANSITION_TO_FW", 2: "TRANSITION_TO_MC", 3: "MC", 4: "FW"}


def vtol_state(g):
    e = g.last.get("EXTENDED_SYS_STATE")
    return e.vtol_state if e else None


def vtol_sequence_seen(names, want=("MC", "TRANSITION_TO_FW", "FW", "TRANSITION_TO_MC", "MC")):
    """Whether the VTOL states `want` were seen in that order among `names`."""
    it = iter(names)
    return all(w in it for w in want)


def offset_latlon(lat_deg, lon_deg, north_m, east_m):
    """lat/lon (deg) of a point north_m, east_m (m) from (lat_deg, lon_deg), flat Earth."""
    lat = lat_deg + math.degrees(north_m / R_EARTH_M)
    lon = lon_deg + math.degrees(east_m / (R_EARTH_M * math.cos(math.radians(lat_deg))))
    return lat, lon


def ground_distance_m(lat0_deg, lon0_deg, lat_deg, lon_deg):
    """Horizontal distance (m) between two nearby points, flat Earth."""
    dn = math.radians(lat_deg - lat0_deg) * R_EARTH_M
    de = math.radians(lon_deg - lon0_deg) * R_EARTH_M * math.cos(math.radians(lat0_deg))
    return math.hypot(dn, de)


class Gcs:
    """Ground station on one MAVLink connection (a pymavlink URL such as
    "udpin:127.0.0.1:14550" or "tcp:127.0.0.1:5760"), talking to system `target_sys`.
    `mode_name(heartbeat) -> str` names the autopilot's flight mode."""

    def __init__(self, url, target_sys, log, mode_name, who="autopilot"):
        self.m = mavutil.mavlink_connection(url, source_system=255, source_component=190,
                                            dialect="common", autoreconnect=True)
        self.ts = target_sys
        self.log = log
        self.mode_name = mode_name
        self.who = who
        self.hb_due = 0.0
        self.hb = None
        self.texts = []
        self.last = {}
        self.reached = set()
        self.acks = []
        self.t_boot_s = None
        self.first_boot = None  # (wall, t_boot_s) of the first LOCAL_POSITION_NED
        self.samples = []  # (t_boot_s, x, y, z) of LOCAL_POSITION_NED

    def pump(self, timeout=0.05):
        now = time.monotonic()
        if now >= self.hb_due:
            self.m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self.hb_due = now + 1.0
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        while msg is not None:
            self.handle(msg)
            msg = self.m.recv_match(blocking=False)

    def handle(self, msg):
        t = msg.get_type()
        if t == "BAD_DATA" or msg.get_srcSystem() != self.ts:
            return
        self.last[t] = msg
        if t == "HEARTBEAT" and msg.get_srcComponent() == 1:
            self.hb = msg
        elif t == "STATUSTEXT":
            self.texts.append(msg.text)
            self.log(f"  {self.who}: {msg.text}")
        elif t == "MISSION_ITEM_REACHED":
            if msg.seq not in self.reached:
                self.log(f"  mission item {msg.seq} reached")
            self.reached.add(msg.seq)
        elif t == "COMMAND_ACK":
            self.acks.append(msg)
        elif t == "LOCAL_POSITION_NED":
            tb = msg.time_boot_ms * 1e-3
            if self.first_boot is None:
                self.first_boot = (time.monotonic(), tb)
            self.t_boot_s = tb
            self.samples.append((tb, msg.x, msg.y, msg.z))

    def wait(self, cond, timeout_s, what):
        """Pump until cond() holds (True) or timeout_s of wall time pass (False, logged)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.pump()
            if cond():
                return True
        if what:
            self.log(f"  timeout ({timeout_s:.0f} s wall) waiting for {what}")
        return False

    def wait_sim(self, seconds, what):
        """Let `seconds` of the autopilot's time pass (its LOCAL_POSITION_NED clock)."""
        t_end = (self.t_boot_s or 0.0) + seconds
        return self.wait(lambda: (self.t_boot_s or 0.0) >= t_end, seconds * 5 + 10, what)

    @property
    def armed(self):
        return bool(self.hb and self.hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode(self):
        return self.mode_name(self.hb) if self.hb else "?"

    def command(self, cmd, *params, retries=5, wait_s=3.0):
        """COMMAND_LONG, retried until the autopilot answers with COMMAND_ACK; returns the
        MAV_RESULT, or None if it never answered."""
        p = list(params) + [0.0] * (7 - len(params))
        for attempt in range(retries):
            self.acks.clear()
            self.m.mav.command_long_send(self.ts, 1, cmd, attempt, *p)
            end = time.monotonic() + wait_s
            while time.monotonic() < end:
                self.pump()
                for a in self.acks:
                    if a.command == cmd:
                        return a.result
        return None

    def arm(self, tries=10):
        """MAV_CMD_COMPONENT_ARM_DISARM until accepted and the heartbeat says armed (the
        autopilot refuses while its pre-arm checks still fail); True when armed."""
        for _ in range(tries):
            r = self.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            if r == mav.MAV_RESULT_ACCEPTED and self.wait(lambda: self.armed, 5,
                                                          "armed heartbeat"):
                self.log("armed")
                return True
            self.log(f"  arm refused (result {r}); retrying")
            self.wait(lambda: False, 2, "")
        return False

    def distance_from_m(self, lat_deg, lon_deg):
        """Horizontal distance (m) of the latest GLOBAL_POSITION_INT from a point (inf if
        none yet)."""
        gp = self.last.get("GLOBAL_POSITION_INT")
        if gp is None:
            return math.inf
        return ground_distance_m(lat_deg, lon_deg, gp.lat * 1e-7, gp.lon * 1e-7)

    def set_interval(self, msg_id, hz):
        self.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, retries=2, wait_s=1.0)

    def upload_mission(self, items):
        """MISSION_COUNT, answer each MISSION_REQUEST(_INT) with MISSION_ITEM_INT, wait for
        MISSION_ACK. items: (frame, command, p1, p2, p3, p4, lat_deg, lon_deg, alt_m)."""
        self.m.mav.mission_count_send(self.ts, 1, len(items), mav.MAV_MISSION_TYPE_MISSION)
        end = time.monotonic() + 20.0
        while time.monotonic() < end:
            msg = self.m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK",
                                          "STATUSTEXT", "HEARTBEAT"], blocking=True, timeout=0.5)
            if msg is None:
                self.pump(0.0)
                continue
            t = msg.get_type()
            if t in ("STATUSTEXT", "HEARTBEAT"):
                self.handle(msg)
                continue
            if msg.get_srcSystem() != self.ts:
                continue
            if t == "MISSION_ACK":
                if msg.type != mav.MAV_MISSION_ACCEPTED:
                    self.log(f"  MISSION_ACK type {msg.type} (MAV_MISSION_RESULT)")
                return msg.type == mav.MAV_MISSION_ACCEPTED
            seq = msg.seq
            frame, cmd, p1, p2, p3, p4, lat, lon, alt = items[seq]
            self.m.mav.mission_item_int_send(
                self.ts, 1, seq, frame, cmd, 1 if seq == 0 else 0, 1, p1, p2, p3, p4,
                int(round(lat * 1e7)), int(round(lon * 1e7)), alt, mav.MAV_MISSION_TYPE_MISSION)
        self.log("  mission upload: no MISSION_ACK within 20 s")
        return False

    def rtf(self):
        """Real-time factor: autopilot time elapsed / wall time elapsed since the first
        LOCAL_POSITION_NED."""
        if self.first_boot is None or self.t_boot_s is None:
            return float("nan")
        dw = time.monotonic() - self.first_boot[0]
        return (self.t_boot_s - self.first_boot[1]) / dw if dw > 0 else float("nan")

    def hold_figures(self, n0, t0, seconds, x0, y0, z_target):
        """Largest vertical and horizontal deviation (m) of LOCAL_POSITION_NED samples taken
        since sample n0 within [t0, t0 + seconds] from (x0, y0, z_target)."""
        hold = [s for s in self.samples[n0:] if t0 <= s[0] <= t0 + seconds]
        dz = [abs(s[3] - z_target) for s in hold]
        dh = [math.hypot(s[1] - x0, s[2] - y0) for s in hold]
        return len(hold), max(dz, default=float("nan")), max(dh, default=float("nan"))


class Runway:
    """Points relative to the take-off spot: home, and the heading the aircraft stands at on
    the ground (runway heading), from the latest HOME_POSITION and ATTITUDE."""

    def __init__(self, g):
        hp = g.last["HOME_POSITION"]
        self.lat0, self.lon0 = hp.latitude * 1e-7, hp.longitude * 1e-7
        att = g.last.get("ATTITUDE")
        self.psi = att.yaw if att else 0.0

    def ahead(self, fwd_m, right_m):
        """lat, lon (deg) of the point fwd_m along the runway and right_m to its right."""
        n = fwd_m * math.cos(self.psi) - right_m * math.sin(self.psi)
        e = fwd_m * math.sin(self.psi) + right_m * math.cos(self.psi)
        return offset_latlon(self.lat0, self.lon0, n, e)


class LoiterLaps:
    """Counts laps around a loiter centre from GLOBAL_POSITION_INT: the angle swept about the
    centre while within 50-150 % of the radius, and the mean distance there."""

    def __init__(self, centre, radius_m):
        self.centre, self.radius_m = centre, radius_m
        self.angle, self.prev, self.r = 0.0, None, []

    def update(self, gp):
        lat, lon = gp.lat * 1e-7, gp.lon * 1e-7
        r = ground_distance_m(*self.centre, lat, lon)
        if 0.5 * self.radius_m < r < 1.5 * self.radius_m:
            a = math.atan2((lon - self.centre[1]) * math.cos(math.radians(self.centre[0])),
                           lat - self.centre[0])
            if self.prev is not None:
                self.angle += math.remainder(a - self.prev, 2 * math.pi)
            self.prev = a
            self.r.append(r)

    @property
    def laps(self):
        return abs(self.angle) / (2 * math.pi)

    @property
    def mean_radius_m(self):
        return sum(self.r) / len(self.r) if self.r else float("nan")

    @property
    def max_radius_error_m(self):
        """Largest distance from the commanded circle over the counted track, m."""
        return max((abs(r - self.radius_m) for r in self.r), default=float("nan"))


def loiter_then_rtl(g, runway, centre, radius_m, loiter_seq, last_seq, rtl_mode, log,
                    res, min_laps=1.9):
    """The plane missions' second half, for either autopilot: count laps while mission item
    `loiter_seq` is current (pass: >= `min_laps`, 1.9 of 2 laps by default), then the autopilot in `rtl_mode` and
    back within 200 m of home. MISSION_ITEM_REACHED can be missed (UDP): any item from
    `last_seq` on, or RTL, also ends the loiter."""
    laps = LoiterLaps(centre, radius_m)

    def track():
        mc, gp = g.last.get("MISSION_CURRENT"), g.last.get("GLOBAL_POSITION_INT")
        if mc is None or gp is None or mc.seq != loiter_seq:
            return max(g.reached, default=-1) >= last_seq or g.mode == rtl_mode
        laps.update(gp)
        return False

    ok = g.wait(track, 900, "the end of the loiter")
    res["mission_reached"] = sorted(g.reached)
    res["loiter_laps"] = laps.laps
    res["loiter_radius_mean_m"] = laps.mean_radius_m
    res["loiter_radius_err_max_m"] = laps.max_radius_error_m
    log(f"loiter: {laps.laps:.2f} laps, mean radius {laps.mean_radius_m:.1f} m, largest "
        f"distance from the circle {laps.max_radius_error_m:.1f} m (commanded {radius_m:.0f})")
    if not (ok and laps.laps >= min_laps):
        return False
    ok = g.wait(lambda: g.mode == rtl_mode, 60, "RTL")
    ok = ok and g.wait(lambda: g.distance_from_m(runway.lat0, runway.lon0) < 200.0, 300,
                       "back within 200 m of home")
    res["rtl_home_dist_m"] = g.distance_from_m(runway.lat0, runway.lon0)
    log(f"RTL: {res['rtl_home_dist_m']:.0f} m from home, mode {g.mode}")
    return ok


def stop(proc, name, log):
    """SIGINT, then kill after 10 s."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    log(f"{name} stopped (rc {proc.returncode})")
