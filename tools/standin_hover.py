"""The quad-X hover controller of tools/autopilot_standin.py, in normalised motor commands.

Pure arithmetic on what the stand-in receives (no I/O, no pymavlink): alt -> climb-rate P
loop, climb-rate PI -> thrust with a hover feed-forward, attitude PD on the
HIL_STATE_QUATERNION attitude and the HIL_SENSOR gyro, mixed for PX4's quad-X order
(controls[0..3] = motor 1 front-right CCW, motor 2 rear-left CCW, motor 3 front-left CW,
motor 4 rear-right CW: the CA_ROTORn_* of PX4's airframe 10016_none_iris, docs/px4-hil.md,
Airframes).
"""

import math

G0_MPS2 = 9.80665


def euler_from_quat(w, x, y, z):
    """ZYX Euler angles (phi, theta, psi) of a body->NED quaternion (Stevens & Lewis 1.8-16)."""
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    theta = math.asin(s)
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, psi


def wrap_pi(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def clamp(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


class QuadHover:
    """Altitude and attitude hold for a PX4 quad-X, in normalised motor commands [0, 1].

    Gains are for a ~1.5 kg, 0.5 m class quad (Iris-like) and are deliberately soft: the
    point is a steady hover that tests the plant, not a racing controller.
    """

    def __init__(self, target_alt_m, hover_u, gains=None):
        self.target_alt_m = target_alt_m
        self.hover_u = hover_u
        g = gains or {}
        self.kp_alt = g.get("kp_alt", 1.0)  # (m/s) per m
        self.vz_max = g.get("vz_max", 1.5)  # m/s
        self.kp_vz = g.get("kp_vz", 3.0)  # (m/s^2) per (m/s)
        self.ki_vz = g.get("ki_vz", 1.5)  # (m/s^2) per m
        self.i_max = g.get("i_max", 4.0)  # m/s^2
        self.kp_att = g.get("kp_att", 0.35)  # normalised torque per rad
        self.kd_att = g.get("kd_att", 0.08)  # per rad/s
        self.kp_yaw = g.get("kp_yaw", 0.2)
        self.kd_yaw = g.get("kd_yaw", 0.1)
        self.integral = 0.0
        self.psi_hold = None

    def update(self, dt, alt_m, vz_up_mps, quat, gyro):
        w, x, y, z = quat
        phi, theta, psi = euler_from_quat(w, x, y, z)
        if self.psi_hold is None:
            self.psi_hold = psi
        p, q, r = gyro
        # Vertical: altitude error -> climb-rate demand -> acceleration demand.
        vz_cmd = clamp(self.kp_alt * (self.target_alt_m - alt_m), -self.vz_max, self.vz_max)
        vz_err = vz_cmd - vz_up_mps
        self.integral = clamp(self.integral + self.ki_vz * vz_err * dt, -self.i_max, self.i_max)
        a_cmd = self.kp_vz * vz_err + self.integral
        # Thrust ~ u^2 for a fixed-pitch rotor (T = kT w^2, w affine in u), so the
        # command that gives (1 + a/g) times hover thrust is u_h sqrt(1 + a/g); tilt
        # compensation divides by cos(phi) cos(theta).
        tilt = max(0.7, math.cos(phi) * math.cos(theta))
        thrust = self.hover_u * math.sqrt(max(0.05, 1.0 + a_cmd / G0_MPS2)) / math.sqrt(tilt)
        thrust = clamp(thrust, 0.0, 0.92)
        # Attitude PD towards level with the heading held at arming.
        roll = clamp(-self.kp_att * phi - self.kd_att * p, -0.25, 0.25)
        pitch = clamp(-self.kp_att * theta - self.kd_att * q, -0.25, 0.25)
        yaw = clamp(self.kp_yaw * wrap_pi(self.psi_hold - psi) - self.kd_yaw * r, -0.1, 0.1)
        # PX4 quad-X: +roll (right wing down) = more thrust on the left (motors 2, 3);
        # +pitch (nose up) = more on the front (1, 3); +yaw (nose right) = more on the
        # CCW rotors (1, 2), whose drag torque on the body is clockwise seen from above.
        m1 = thrust - roll + pitch + yaw  # front-right, CCW
        m2 = thrust + roll - pitch + yaw  # rear-left, CCW
        m3 = thrust + roll + pitch - yaw  # front-left, CW
        m4 = thrust - roll - pitch - yaw  # rear-right, CW
        return [clamp(m, 0.0, 1.0) for m in (m1, m2, m3, m4)], (phi, theta, psi)
