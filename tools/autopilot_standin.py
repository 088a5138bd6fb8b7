#!/usr/bin/env python3
"""An autopilot stand-in that talks to `sixdof run` the way PX4's simulator_mavlink does.

It is written with pymavlink, a MAVLink implementation independent of the Rust `mavlink`
crate the plant uses, so every frame the plant sends is decoded and CRC-checked by a second,
unrelated codec. Contract followed (docs/px4-hil.md: Transport, Start-up, Lockstep and
HIL_ACTUATOR_CONTROLS):

* PX4 is the TCP *client* of 127.0.0.1:4560+N and retries until the plant listens.
* Right after connecting it sends one COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL (511) with
  param1 = 115 (HIL_STATE_QUATERNION), param2 = 5000 us, then one HEARTBEAT (type 0,
  autopilot 12 = PX4, base_mode 0), all MAVLink 2 from sysid 1+N, compid 1.
* PX4 boots for a number of sensor steps before its first HIL_ACTUATOR_CONTROLS (13-21 with
  PX4 main of 2026, docs/px4-hil.md, Lockstep), so the plant must stream HIL_SENSOR without
  waiting ("freewheel"). This stand-in stays silent for --boot-steps HIL_SENSORs to check
  that.
* After that: exactly one HIL_ACTUATOR_CONTROLS per HIL_SENSOR (id 0), time_usec = the
  sensor's, flags = 1 (lockstep), mode = 1 disarmed (all controls 0) or 129 armed.

Checks made on everything received (each failure is counted and reported; any one fails the
run): pymavlink's CRC/length/prefix checks (bad frames must be 0); MAVLink 2 framing;
HIL_SENSOR time_usec > 0 and +4000 us per message; fields_updated groups complete
(PX4 drops a group silently otherwise); no NaN/inf in any field; plausible magnitudes
(mag 0.2-0.7 gauss, pressure 300-1100 hPa, quaternion unit norm, GPS fix >= 3 with >= 6
satellites); the accelerometer at rest reads about (0, 0, -9.8) m/s^2; gyro agrees with the
ground-truth body rates; the plant does not run ahead of the lockstep.

The quadx hover script (QuadHover, in tools/standin_hover.py): alt -> climb-rate P loop,
climb-rate PI -> thrust with a hover feed-forward (--hover-throttle, ~0.73), attitude PD on
the HIL_STATE_QUATERNION attitude and the HIL_SENSOR gyro, mixed for PX4's quad-X order
(controls[0..3] = motor 1 front-right CCW, motor 2 rear-left CCW, motor 3 front-left CW,
motor 4 rear-right CW: the CA_ROTORn_* of PX4's airframe 10016_none_iris, docs/px4-hil.md,
Airframes).

Exit codes: 0 all checks passed, 1 a check failed, 2 bad arguments or no connection,
4 pymavlink is not installed.
"""

import argparse
import csv
import math
import os
import socket
import sys
import time

from standin_hover import G0_MPS2, QuadHover, euler_from_quat

os.environ.setdefault("MAVLINK20", "1")
try:
    from pymavlink.dialects.v20 import common as mavlink2
except ImportError as exc:  # pragma: no cover - depends on the environment
    print(
        f"autopilot_standin: pymavlink is not installed ({exc}); "
        "pip install -r tools/requirements.txt",
        file=sys.stderr,
    )
    sys.exit(4)

STEP_US = 4000  # 250 Hz, the rate PX4's lockstep expects (IMU_INTEG_RATE 250)

# HIL_SENSOR.fields_updated groups; PX4 uses a group only if all its bits are set
# (SimulatorMavlink.hpp, enum SensorSource).
GROUP_ACCEL = 0x0007
GROUP_GYRO = 0x0038
GROUP_MAG = 0x01C0
GROUP_BARO = 0x1A00  # abs_pressure | pressure_alt | temperature
GROUP_DIFF = 0x0400
BIT_RESET = 1 << 31
KNOWN_BITS = 0x1FFF | BIT_RESET

MODE_DISARMED = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # 1
MODE_ARMED = MODE_DISARMED | mavlink2.MAV_MODE_FLAG_SAFETY_ARMED  # 129
FLAG_LOCKSTEP = 1


def isa_pressure_altitude_m(p_hpa):
    """Pressure altitude of the ICAO/US-1976 troposphere, h = T0/L (1 - (p/p0)^(R L / g0))."""
    if not (p_hpa > 0.0):
        return float("nan")
    return 44330.769 * (1.0 - (p_hpa / 1013.25) ** 0.190263)


class SocketFile:
    """The file-like object pymavlink's MAVLink class writes frames to."""

    def __init__(self, sock):
        self.sock = sock

    def write(self, buf):
        self.sock.sendall(buf)


class Checks:
    """Counts of what was received and every violation found, grouped by kind."""

    MAX_EXAMPLES = 5

    def __init__(self):
        self.errors = {}  # kind -> [count, [examples]]
        self.warnings = {}

    def _add(self, table, kind, text):
        entry = table.setdefault(kind, [0, []])
        entry[0] += 1
        if len(entry[1]) < self.MAX_EXAMPLES:
            entry[1].append(text)

    def error(self, kind, text):
        self._add(self.errors, kind, text)

    def warn(self, kind, text):
        self._add(self.warnings, kind, text)

    def n_errors(self):
        return sum(e[0] for e in self.errors.values())


class StandIn:
    def __init__(self, args):
        self.args = args
        self.checks = Checks()
        self.counts = {}
        self.bad_frames = 0
        self.bad_reasons = {}
        self.v1_frames = 0
        self.unknown_ids = {}
        self.truncated_frames = 0
        self.seq_last = {}
        self.seq_gaps = 0
        self.senders = set()
        # HIL_SENSOR stream
        self.t_first_us = None
        self.t_last_us = None
        self.sensor_count = 0
        self.group_counts = {"accel": 0, "gyro": 0, "mag": 0, "baro": 0, "diff": 0}
        self.baro_alt0 = None
        self.baro_alt_rel = float("nan")
        self.gyro = (0.0, 0.0, 0.0)
        self.acc = (0.0, 0.0, 0.0)
        self.last_abs_pressure = float("nan")
        self.last_temperature = float("nan")
        self.mag = (float("nan"),) * 3
        # Ground truth and GPS
        self.hsq = None
        self.hsq_alt0 = None
        self.gps = None
        self.gps_alt0 = None
        self.gps_t_last = None
        # Rest check and gyro/truth agreement
        self.rest_acc_sum = [0.0, 0.0, 0.0]
        self.rest_n = 0
        self.gyro_err_sum = 0.0
        self.gyro_err_n = 0
        # Lockstep
        self.replies = 0
        self.boot_wall_start = None
        self.boot_wall_end = None
        self.max_sensors_per_read = 0
        self.sensors_this_read = 0
        self.lockstep_started = False
        self.lockstep_settled = False
        self.single_reads = 0
        # Control
        self.armed = False
        self.arm_t_s = None
        self.controller = None
        if args.airframe_kind == "quad":
            self.controller = QuadHover(args.target_alt, args.hover_throttle)
        self.alt_window = []  # (t_s, alt_rel_m) for the final mean
        self.last_motors = [0.0] * 4
        self.last_euler = (float("nan"),) * 3
        self.done = False
        self.log = None
        self.log_writer = None

    # ---- connection -------------------------------------------------------------------
    def connect(self):
        port = 4560 + self.args.instance
        deadline = time.monotonic() + self.args.connect_timeout
        last = None
        while time.monotonic() < deadline:
            try:
                sock = socket.create_connection((self.args.host, port), timeout=1.0)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                sock.settimeout(self.args.stall_timeout)
                self.sock = sock
                self.mav = mavlink2.MAVLink(
                    SocketFile(sock), srcSystem=1 + self.args.instance, srcComponent=1
                )
                self.mav.robust_parsing = True  # bad frames come back as BAD_DATA, counted
                print(f"standin: connected to {self.args.host}:{port}", flush=True)
                return True
            except OSError as exc:
                last = exc
                time.sleep(0.05)  # PX4 retries every 0.5 ms; no need to be that eager
        print(
            f"standin: FAIL could not connect to {self.args.host}:{port} within "
            f"{self.args.connect_timeout} s ({last})",
            file=sys.stderr,
        )
        return False

    def send_px4_greeting(self):
        # SimulatorMavlink::request_hil_state_quaternion(), then send_heartbeat().
        self.mav.send(
            self.mav.command_long_encode(
                0,
                0,
                mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL,
                0,
                float(mavlink2.MAVLINK_MSG_ID_HIL_STATE_QUATERNION),
                5000.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            )
        )
        self.mav.send(
            self.mav.heartbeat_encode(
                mavlink2.MAV_TYPE_GENERIC, mavlink2.MAV_AUTOPILOT_PX4, 0, 0, 0
            )
        )

    # ---- frame-level checks -----------------------------------------------------------
    def frame_checks(self, m):
        t = m.get_type()
        if t == "BAD_DATA":
            self.bad_frames += 1
            reason = str(getattr(m, "reason", "?"))
            key = reason.split(" in msgID")[0][:60]
            self.bad_reasons[key] = self.bad_reasons.get(key, 0) + 1
            self.checks.error("bad frame", reason)
            return False
        hdr = m.get_header()
        buf = m.get_msgbuf()
        if buf[0] != mavlink2.PROTOCOL_MARKER_V2:
            self.v1_frames += 1
            self.checks.error("MAVLink 1 frame", f"{t}: PX4 needs v2 for the extension fields")
        else:
            unpacker = getattr(type(m), "unpacker", None)
            if unpacker is not None and hdr.mlen < unpacker.size:
                self.truncated_frames += 1
        key = (hdr.srcSystem, hdr.srcComponent)
        self.senders.add(key)
        last = self.seq_last.get(key)
        if last is not None and hdr.seq != (last + 1) % 256:
            self.seq_gaps += 1
            self.checks.warn(
                "sequence gap", f"{t} seq {hdr.seq} after {last} from {key[0]}:{key[1]}"
            )
        self.seq_last[key] = hdr.seq
        if t.startswith("UNKNOWN"):
            self.unknown_ids[t] = self.unknown_ids.get(t, 0) + 1
            return False
        self.counts[t] = self.counts.get(t, 0) + 1
        for name in m.get_fieldnames():
            v = getattr(m, name)
            vals = v if isinstance(v, (list, tuple)) else [v]
            for x in vals:
                if isinstance(x, float) and not math.isfinite(x):
                    self.checks.error("non-finite field", f"{t}.{name} = {x}")
        return True

    # ---- per-message handling ---------------------------------------------------------
    def sim_t_s(self):
        if self.t_first_us is None or self.t_last_us is None:
            return 0.0
        return (self.t_last_us - self.t_first_us) * 1e-6

    def on_hil_sensor(self, m):
        if m.id != 0:
            self.checks.warn("HIL_SENSOR id != 0", f"id {m.id} (not the lockstep IMU)")
            return
        c = self.checks
        self.sensor_count += 1
        self.sensors_this_read += 1
        t = m.time_usec
        if self.t_first_us is None:
            self.t_first_us = t
            if t <= 0:
                c.error("time", f"first HIL_SENSOR.time_usec = {t}, must be > 0")
        elif t - self.t_last_us != STEP_US:
            c.error(
                "time step",
                f"HIL_SENSOR #{self.sensor_count} time_usec {t} after {self.t_last_us} "
                f"(step {t - self.t_last_us} us, expected {STEP_US})",
            )
        self.t_last_us = t
        f = m.fields_updated
        if f & ~KNOWN_BITS:
            c.error("fields_updated", f"unknown bits 0x{f & ~KNOWN_BITS:x} in 0x{f:x}")
        for name, grp in (
            ("accel", GROUP_ACCEL),
            ("gyro", GROUP_GYRO),
            ("mag", GROUP_MAG),
            ("baro", GROUP_BARO),
            ("diff", GROUP_DIFF),
        ):
            have = f & grp
            if have == grp:
                self.group_counts[name] += 1
            elif have:
                c.error(
                    "fields_updated",
                    f"partial {name} group 0x{have:x} of 0x{grp:x} (PX4 drops it silently)",
                )
        if (f & GROUP_ACCEL) != GROUP_ACCEL or (f & GROUP_GYRO) != GROUP_GYRO:
            if not f & BIT_RESET:
                c.error("fields_updated", f"0x{f:x}: accel and gyro must be in every step")
        self.acc = (m.xacc, m.yacc, m.zacc)
        self.gyro = (m.xgyro, m.ygyro, m.zgyro)
        if (f & GROUP_MAG) == GROUP_MAG:
            self.mag = (m.xmag, m.ymag, m.zmag)
            n = math.sqrt(sum(v * v for v in self.mag))
            if not 0.2 <= n <= 0.7:
                c.error("mag", f"|B| = {n:.3f} gauss, Earth's field is 0.2-0.7 gauss")
        if (f & GROUP_BARO) == GROUP_BARO:
            self.last_abs_pressure = m.abs_pressure
            self.last_temperature = m.temperature
            if not 300.0 <= m.abs_pressure <= 1100.0:
                c.error("baro", f"abs_pressure {m.abs_pressure} hPa outside 300-1100")
            if not -80.0 <= m.temperature <= 60.0:
                c.error("baro", f"temperature {m.temperature} degC outside -80..60")
            h = isa_pressure_altitude_m(m.abs_pressure)
            if self.baro_alt0 is None:
                self.baro_alt0 = h
            self.baro_alt_rel = h - self.baro_alt0
        if (f & GROUP_DIFF) == GROUP_DIFF and not -50.0 <= m.diff_pressure <= 200.0:
            c.error("airspeed", f"diff_pressure {m.diff_pressure} hPa implausible")
        amag = math.sqrt(sum(v * v for v in self.acc))
        if amag > 16 * G0_MPS2:
            c.error("accel", f"|a| = {amag:.1f} m/s^2 beyond the +-16 g PX4 FIFO range")
        # At rest (ground truth says still, and not yet armed): specific force = -g up.
        if self.hsq is not None and not self.armed:
            v = math.sqrt(self.hsq.vx**2 + self.hsq.vy**2 + self.hsq.vz**2) * 0.01
            rates = max(abs(self.hsq.rollspeed), abs(self.hsq.pitchspeed), abs(self.hsq.yawspeed))
            if v < 0.05 and rates < 0.02:
                for i in range(3):
                    self.rest_acc_sum[i] += self.acc[i]
                self.rest_n += 1
        if self.hsq is not None:
            e = (
                abs(self.gyro[0] - self.hsq.rollspeed)
                + abs(self.gyro[1] - self.hsq.pitchspeed)
                + abs(self.gyro[2] - self.hsq.yawspeed)
            ) / 3.0
            self.gyro_err_sum += e
            self.gyro_err_n += 1
        self.step_and_reply(m)

    def on_hil_gps(self, m):
        c = self.checks
        if m.fix_type < 3:
            c.error("gps", f"fix_type {m.fix_type} < 3 (PX4's EKF needs a 3-D fix)")
        if m.satellites_visible < 6:
            c.error("gps", f"{m.satellites_visible} satellites < EKF2_REQ_NSATS 6")
        if m.eph > 300 or m.epv > 500:
            c.error("gps", f"eph {m.eph} / epv {m.epv} cm above EKF2_REQ_EPH/EPV 3 m/5 m")
        if abs(m.lat) > 90e7 or abs(m.lon) > 180e7:
            c.error("gps", f"lat {m.lat} lon {m.lon} degE7 out of range")
        if m.vel != 65535:
            ground = math.hypot(m.vn, m.ve)
            if abs(m.vel - ground) > 5 + 0.05 * ground:
                c.error("gps", f"vel {m.vel} cm/s but hypot(vn, ve) = {ground:.0f} cm/s")
        if m.cog != 65535 and not 0 <= m.cog <= 35999:
            c.error("gps", f"cog {m.cog} cdeg outside 0..35999")
        if self.gps_t_last is not None and m.time_usec < self.gps_t_last:
            c.error("gps", f"time_usec went back {self.gps_t_last} -> {m.time_usec}")
        self.gps_t_last = m.time_usec
        if self.gps_alt0 is None:
            self.gps_alt0 = m.alt * 1e-3
        if self.hsq is not None:
            # Position agreement with the ground truth: GPS noise is metres at most.
            dalt = m.alt * 1e-3 - self.hsq.alt * 1e-3
            dn = (m.lat - self.hsq.lat) * 1e-7 * math.pi / 180.0 * 6.371e6
            de = (
                (m.lon - self.hsq.lon)
                * 1e-7
                * math.pi
                / 180.0
                * 6.371e6
                * math.cos(m.lat * 1e-7 * math.pi / 180.0)
            )
            if abs(dalt) > 10.0 or math.hypot(dn, de) > 10.0:
                c.error(
                    "gps",
                    f"GPS {math.hypot(dn, de):.1f} m horizontally, {dalt:.1f} m vertically "
                    "from the ground truth",
                )
        self.gps = m

    def on_hil_state_quaternion(self, m):
        q = m.attitude_quaternion
        n = math.sqrt(sum(v * v for v in q))
        if abs(n - 1.0) > 1e-3:
            self.checks.error("state", f"|q| = {n:.6f}, must be 1")
        if abs(m.lat) > 90e7 or abs(m.lon) > 180e7:
            self.checks.error("state", f"lat {m.lat} lon {m.lon} degE7 out of range")
        if self.hsq_alt0 is None:
            self.hsq_alt0 = m.alt * 1e-3
        self.hsq = m

    # ---- the autopilot ------------------------------------------------------------------
    def altitude(self):
        """(alt above the start, climb rate up) from the selected source."""
        src = self.args.alt_source
        if src == "state" and self.hsq is not None:
            return self.hsq.alt * 1e-3 - self.hsq_alt0, -self.hsq.vz * 0.01
        if src == "gps" and self.gps is not None:
            return self.gps.alt * 1e-3 - self.gps_alt0, -self.gps.vd * 0.01
        if src == "baro" and self.baro_alt0 is not None:
            vz = -self.hsq.vz * 0.01 if self.hsq is not None else 0.0
            return self.baro_alt_rel, vz
        return None, None

    def step_and_reply(self, sensor):
        t_s = self.sim_t_s()
        if self.sensor_count <= self.args.boot_steps:
            # PX4 is still booting: no answer, the plant must keep streaming.
            if self.sensor_count == 1:
                self.boot_wall_start = time.monotonic()
            self.boot_wall_end = time.monotonic()
            self.write_log(t_s, sensor)
            return
        if not self.lockstep_started:
            self.lockstep_started = True
            self.sensors_this_read = 0
        motors = [0.0] * 4
        mode = MODE_DISARMED
        if self.controller is not None:
            if not self.armed and t_s >= self.args.arm_at:
                if self.hsq is None:
                    self.checks.error(
                        "state", "no HIL_STATE_QUATERNION by arming time (it was requested)"
                    )
                else:
                    self.armed = True
                    self.arm_t_s = t_s
            if self.armed:
                alt, vz_up = self.altitude()
                if alt is None:
                    alt, vz_up = 0.0, 0.0
                motors, self.last_euler = self.controller.update(
                    STEP_US * 1e-6, alt, vz_up, self.hsq.attitude_quaternion, self.gyro
                )
                mode = MODE_ARMED
        self.last_motors = motors
        controls = motors + [0.0] * 12
        self.mav.send(self.mav.hil_actuator_controls_encode(sensor.time_usec, controls, mode, FLAG_LOCKSTEP))
        self.replies += 1
        if self.hsq is not None:
            self.alt_window.append((t_s, self.hsq.alt * 1e-3 - self.hsq_alt0))
        self.write_log(t_s, sensor)
        if t_s >= self.args.duration:
            self.done = True

    # ---- log ----------------------------------------------------------------------------
    LOG_COLUMNS = [
        "t_s",
        "time_usec_us",
        "armed_bool",
        "alt_state_rel_m",
        "alt_gps_rel_m",
        "alt_baro_rel_m",
        "climb_state_mps",
        "phi_rad",
        "theta_rad",
        "psi_rad",
        "p_rps",
        "q_rps",
        "r_rps",
        "xacc_mps2",
        "yacc_mps2",
        "zacc_mps2",
        "xmag_gauss",
        "ymag_gauss",
        "zmag_gauss",
        "abs_pressure_hpa",
        "temperature_degc",
        "motor1_norm",
        "motor2_norm",
        "motor3_norm",
        "motor4_norm",
    ]

    def open_log(self):
        if self.args.log:
            self.log = open(self.args.log, "w", newline="")
            self.log_writer = csv.writer(self.log)
            self.log_writer.writerow(self.LOG_COLUMNS)

    def write_log(self, t_s, sensor):
        if self.log_writer is None:
            return
        nan = float("nan")
        if self.hsq is not None:
            alt_s = self.hsq.alt * 1e-3 - self.hsq_alt0
            climb = -self.hsq.vz * 0.01
            euler = euler_from_quat(*self.hsq.attitude_quaternion)
        else:
            alt_s, climb, euler = nan, nan, (nan, nan, nan)
        alt_g = self.gps.alt * 1e-3 - self.gps_alt0 if self.gps is not None else nan
        self.log_writer.writerow(
            [
                f"{t_s:.3f}",
                sensor.time_usec,
                int(self.armed),
                f"{alt_s:.4f}",
                f"{alt_g:.3f}",
                f"{self.baro_alt_rel:.3f}",
                f"{climb:.3f}",
                f"{euler[0]:.5f}",
                f"{euler[1]:.5f}",
                f"{euler[2]:.5f}",
                f"{self.gyro[0]:.5f}",
                f"{self.gyro[1]:.5f}",
                f"{self.gyro[2]:.5f}",
                f"{self.acc[0]:.4f}",
                f"{self.acc[1]:.4f}",
                f"{self.acc[2]:.4f}",
                f"{self.mag[0]:.4f}",
                f"{self.mag[1]:.4f}",
                f"{self.mag[2]:.4f}",
                f"{self.last_abs_pressure:.3f}",
                f"{self.last_temperature:.2f}",
            ]
            + [f"{u:.4f}" for u in self.last_motors]
        )

    # ---- main loop ----------------------------------------------------------------------
    def run(self):
        if not self.connect():
            return 2
        self.open_log()
        self.send_px4_greeting()
        wall0 = time.monotonic()
        handlers = {
            "HIL_SENSOR": self.on_hil_sensor,
            "HIL_GPS": self.on_hil_gps,
            "HIL_STATE_QUATERNION": self.on_hil_state_quaternion,
        }
        ended = None
        while not self.done:
            if time.monotonic() - wall0 > self.args.wall_timeout:
                ended = f"wall-clock limit {self.args.wall_timeout} s reached at sim t = {self.sim_t_s():.2f} s"
                break
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                phase = "lockstep" if self.lockstep_started else "freewheel (PX4 still booting)"
                ended = (
                    f"no bytes from the plant for {self.args.stall_timeout} s during {phase} "
                    f"after {self.sensor_count} HIL_SENSOR"
                )
                break
            except OSError as exc:
                ended = f"socket error: {exc}"
                break
            if not data:
                ended = "the plant closed the connection"
                break
            self.sensors_this_read = 0
            for m in self.mav.parse_buffer(data) or []:
                if self.frame_checks(m):
                    h = handlers.get(m.get_type())
                    if h is not None:
                        h(m)
                if self.done:
                    break
            if self.lockstep_started:
                # The sensors the plant streamed while we were still "booting" arrive in a
                # backlog after our first reply; lockstep is judged once that backlog is
                # drained, i.e. after two reads in a row that held one HIL_SENSOR each.
                if self.lockstep_settled:
                    self.max_sensors_per_read = max(self.max_sensors_per_read, self.sensors_this_read)
                elif self.sensors_this_read == 1:
                    self.single_reads += 1
                    self.lockstep_settled = self.single_reads >= 2
                elif self.sensors_this_read > 1:
                    self.single_reads = 0
        wall = time.monotonic() - wall0
        self.sock.close()
        if self.log:
            self.log.close()
        if ended is not None:
            self.checks.error("run", ended)
        return self.report(wall)

    # ---- verdict ------------------------------------------------------------------------
    def report(self, wall_s):
        a = self.args
        c = self.checks
        sim_s = self.sim_t_s()
        decoded = sum(self.counts.values())
        n_sensor = self.counts.get("HIL_SENSOR", 0)
        n_gps = self.counts.get("HIL_GPS", 0)
        n_hsq = self.counts.get("HIL_STATE_QUATERNION", 0)
        if n_sensor == 0:
            c.error("stream", "no HIL_SENSOR received")
        if sim_s > 1.0:
            gps_hz = n_gps / sim_s
            if not 4.0 <= gps_hz <= 60.0:
                c.error("gps", f"HIL_GPS at {gps_hz:.1f} Hz; PX4's reference sims send 5-20 Hz")
            if n_hsq == 0:
                c.error("state", "no HIL_STATE_QUATERNION although it was requested")
            for name in ("mag", "baro"):
                hz = self.group_counts[name] / sim_s
                if hz < 10.0:
                    c.error("fields_updated", f"{name} group updated at {hz:.1f} Hz (< 10 Hz)")
        if self.max_sensors_per_read > a.max_lead:
            c.error(
                "lockstep",
                f"{self.max_sensors_per_read} HIL_SENSOR in one read after lockstep began: "
                "the plant does not wait for HIL_ACTUATOR_CONTROLS",
            )
        rest = None
        if self.rest_n > 0:
            rest = [s / self.rest_n for s in self.rest_acc_sum]
        if a.rest_check:
            if self.rest_n < 50:
                c.error("rest", f"only {self.rest_n} HIL_SENSOR at rest before arming (< 50)")
            else:
                # Specific force at rest is -g along body z when level: 9.78-9.83 m/s^2
                # (normal gravity, equator to pole); 0.4 m/s^2 leaves room for sensor
                # bias and a slight ground-contact tilt.
                err = math.sqrt(rest[0] ** 2 + rest[1] ** 2 + (rest[2] + G0_MPS2) ** 2)
                if err > 0.4:
                    c.error(
                        "rest",
                        f"mean accel at rest ({rest[0]:.3f}, {rest[1]:.3f}, {rest[2]:.3f}) m/s^2 "
                        f"is {err:.3f} from (0, 0, -9.81)",
                    )
        gyro_err = self.gyro_err_sum / self.gyro_err_n if self.gyro_err_n else float("nan")
        if self.gyro_err_n and gyro_err > 0.05:
            c.error("gyro", f"gyro differs from the true body rates by {gyro_err:.3f} rad/s on average")
        alt_mean = float("nan")
        tail = [h for (t, h) in self.alt_window if t >= sim_s - 5.0]
        if tail:
            alt_mean = sum(tail) / len(tail)
        alt_ok = True
        if a.expect_alt is not None:
            if sim_s < a.duration - 0.01:
                alt_ok = False
                c.error("altitude", f"run ended at {sim_s:.2f} s before --duration {a.duration}")
            elif not (abs(alt_mean - a.expect_alt) <= a.tol):
                alt_ok = False
                c.error(
                    "altitude",
                    f"mean altitude over the last 5 s {alt_mean:.3f} m, expected "
                    f"{a.expect_alt} +- {a.tol} m",
                )
        # ---- print ----
        other = {k: v for k, v in self.counts.items() if k not in ("HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION")}
        print(
            f"standin: decoded {decoded} frames (HIL_SENSOR {n_sensor}, HIL_GPS {n_gps}, "
            f"HIL_STATE_QUATERNION {n_hsq}, other {other or 0}); unknown ids {self.unknown_ids or 0}"
        )
        print(
            f"standin: bad frames {self.bad_frames}{' ' + str(self.bad_reasons) if self.bad_reasons else ''}; MAVLink 1 frames "
            f"{self.v1_frames}; truncated v2 payloads {self.truncated_frames}; sequence gaps "
            f"{self.seq_gaps}; senders {sorted(self.senders)}"
        )
        fw_rate = ""
        if self.boot_wall_start is not None and self.boot_wall_end > self.boot_wall_start:
            fw_rate = f" at {(min(a.boot_steps, n_sensor) - 1) / (self.boot_wall_end - self.boot_wall_start):.0f} Hz wall"
        print(
            f"standin: sim {sim_s:.3f} s in {wall_s:.2f} s wall ({sim_s / max(wall_s, 1e-9):.1f}x); "
            f"freewheel {min(a.boot_steps, n_sensor)} steps unanswered{fw_rate}; "
            f"{self.replies} HIL_ACTUATOR_CONTROLS sent, max {self.max_sensors_per_read} "
            f"HIL_SENSOR per read in lockstep"
        )
        print(
            "standin: sensor groups " + ", ".join(f"{k} {v}" for k, v in self.group_counts.items())
            + (f"; accel at rest ({rest[0]:.3f}, {rest[1]:.3f}, {rest[2]:.3f}) m/s^2 over {self.rest_n}" if rest else "; no rest samples")
            + f"; mean |gyro - true rate| {gyro_err:.4f} rad/s"
        )
        if self.controller is not None:
            print(
                f"standin: armed at {self.arm_t_s if self.arm_t_s is not None else float('nan'):.2f} s; "
                f"mean altitude over the last 5 s {alt_mean:.3f} m (target {a.target_alt} m"
                + (f", expected {a.expect_alt} +- {a.tol} m: {'ok' if alt_ok else 'FAIL'}" if a.expect_alt is not None else "")
                + f"); final attitude phi {math.degrees(self.last_euler[0]):.2f} "
                f"theta {math.degrees(self.last_euler[1]):.2f} deg; motors "
                + " ".join(f"{u:.3f}" for u in self.last_motors)
            )
        for kind, (n, ex) in sorted(self.checks.warnings.items()):
            print(f"standin: warning: {kind}: {n} x, e.g. {ex[0]}")
        for kind, (n, ex) in sorted(self.checks.errors.items()):
            print(f"standin: FAIL {kind}: {n} x")
            for e in ex:
                print(f"standin:     {e}")
        print(
            f"standin-figures: decoded={decoded} hil_sensor={n_sensor} hil_gps={n_gps} "
            f"hil_state_quaternion={n_hsq} bad_frames={self.bad_frames} "
            f"errors={c.n_errors()} alt_mean_last5s_m={alt_mean:.3f} sim_s={sim_s:.3f}"
        )
        verdict = "PASS" if c.n_errors() == 0 else "FAIL"
        print(f"standin: RESULT {verdict}", flush=True)
        return 0 if verdict == "PASS" else 1


def main(argv=None):
    p = argparse.ArgumentParser(
        description="PX4-like autopilot stand-in for `sixdof run` (pymavlink, lockstep)."
    )
    p.add_argument("--instance", type=int, default=0, help="PX4 instance N: TCP port 4560+N")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--airframe-kind", choices=["quad", "none"], default="quad",
                   help="quad: arm and hover with the quad-X script; none: stay disarmed, zeros")
    p.add_argument("--target-alt", type=float, default=5.0, help="hover altitude above the start, m")
    p.add_argument("--hover-throttle", type=float, default=0.726,
                   help="feed-forward hover command (quadx at 488 m: 0.726)")
    p.add_argument("--alt-source", choices=["state", "gps", "baro"], default="state",
                   help="altitude the controller holds: HIL_STATE_QUATERNION (truth), HIL_GPS or baro; "
                        "GPS and baro carry their sensor errors (GPS: about 0.5 m off here)")
    p.add_argument("--arm-at", type=float, default=1.0, help="sim time of arming, s")
    p.add_argument("--duration", type=float, default=20.0, help="sim seconds to run")
    p.add_argument("--boot-steps", type=int, default=20,
                   help="HIL_SENSORs left unanswered first, like PX4 booting (13-21 observed)")
    p.add_argument("--expect-alt", type=float, default=None,
                   help="pass only if the mean altitude over the last 5 s is within --tol")
    p.add_argument("--tol", type=float, default=0.5, help="altitude tolerance, m")
    p.add_argument("--no-rest-check", dest="rest_check", action="store_false",
                   help="skip the accel-at-rest check (vehicle not on the ground at start)")
    p.add_argument("--max-lead", type=int, default=8,
                   help="most HIL_SENSOR allowed in one read once in lockstep")
    p.add_argument("--log", default=None, help="CSV of what was received and sent")
    p.add_argument("--connect-timeout", type=float, default=20.0, help="wall s to wait for the plant")
    p.add_argument("--stall-timeout", type=float, default=5.0, help="wall s without bytes = stall")
    p.add_argument("--wall-timeout", type=float, default=120.0, help="wall s for the whole run")
    args = p.parse_args(argv)
    if args.instance < 0 or args.duration <= 0 or args.boot_steps < 0:
        p.error("--instance and --boot-steps must be >= 0, --duration > 0")
    return StandIn(args).run()


if __name__ == "__main__":
    sys.exit(main())
