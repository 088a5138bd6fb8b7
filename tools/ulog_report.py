#!/usr/bin/env python3
"""Health and accuracy report of a PX4 ULog flown against `sixdof run`.

Reads the .ulg that PX4's logger wrote (pyulog) and reports:

* EKF2 (`estimator_status`, every instance): the innovation test ratios (heading, velocity,
  horizontal position, height, airspeed, sideslip; < 1 means the measurement passed the
  gate, PX4 docs "EKF2 log analysis"), filter_fault_flags, innovation_check_flags, and the
  fault flags of `estimator_status_flags` (fs_*, cs_mag_fault, cs_baro_fault,
  cs_gnss_fault, cs_mag_field_disturbed).
* Sensors: `sensors_status_imu` accel/gyro `healthy` (DataValidator, which also flags
  STALE sensors), `sensors_status_baro` / `sensors_status_mag` `healthy`,
  `vehicle_imu_status` clipping counts, error counts and vibration metrics, and every
  WARN/ERROR line PX4 logged (ULog logged messages, e.g. "Accel #0 stale").
* Range (only when the log has a downward `distance_sensor`, e.g. `sixdof run --airframe
  quadx_rangefinder`): what EKF2 made of it while armed, from `estimator_aid_src_rng_hgt`
  (fraction of samples `fused`, `innovation_rejected` count, test ratio) and
  `estimator_status_flags` (fraction of time `cs_rng_hgt`, `cs_rng_terrain`,
  `cs_rng_kin_consistent`; `cs_rng_fault`, `cs_rng_stuck`), and the range PX4 received
  against the plant's truth: each valid `current_distance` turned into the CG's height
  (times the cosine of the ground-truth tilt, plus the sensor's depth below the CG from
  `EKF2_RNG_POS_X/Y/Z`) minus the ground-truth height above the lowest ground-truth altitude
  of the log; its mean is the CG's height at rest on its gear, its standard deviation the
  sensor's noise. With `EKF2_RNG_CTRL` > 0 a range never fused while armed is a problem; a
  log without a rangefinder has no range figures and no range problem.
* Truth: PX4's estimate against the ground truth that simulator_mavlink publishes from the
  plant's HIL_STATE_QUATERNION (`vehicle_attitude_groundtruth`,
  `vehicle_global_position_groundtruth`): attitude error RMS (deg), horizontal and
  vertical position error (m). Only the armed part of the log is scored (the estimate
  before alignment is not meant to be right).

Pass criteria (what a flight against real PX4 must show): attitude error RMS < 1 deg,
horizontal position error RMS < 1 m, no unhealthy accel/gyro/baro/mag sample while armed,
no EKF filter fault.

Usage: ulog_report.py LOG.ulg [--json out.json]. Exit 0 pass, 1 fail, 4 pyulog missing.
"""

import argparse
import json
import math
import sys

try:
    import numpy as np
    from pyulog import ULog
except ImportError as exc:  # pragma: no cover - depends on the environment
    print(f"ulog_report: {exc}; pip install -r tools/requirements.txt", file=sys.stderr)
    sys.exit(4)

# WGS-84 (NIMA TR8350.2, table 3.1): semi-major axis and first eccentricity squared.
WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3

TEST_RATIOS = (
    "hdg_test_ratio",
    "vel_test_ratio",
    "pos_test_ratio",
    "hgt_test_ratio",
    "tas_test_ratio",
    "beta_test_ratio",
)
FAULT_FLAGS = (
    "cs_mag_fault",
    "cs_baro_fault",
    "cs_gnss_fault",
    "cs_mag_field_disturbed",
    "cs_gnss_yaw_fault",
    "cs_gnss_hgt_fault",
)


def topic(ulog, name, instance=0):
    """The data dict of one topic instance, or None if it was not logged."""
    for d in ulog.data_list:
        if d.name == name and d.multi_id == instance:
            return d.data
    return None


def instances(ulog, name):
    return sorted(d.multi_id for d in ulog.data_list if d.name == name)


def armed_window(ulog):
    """(t_start_us, t_end_us) of the first armed interval; the whole log if never armed."""
    vs = topic(ulog, "vehicle_status")
    t0, t1 = ulog.start_timestamp, ulog.last_timestamp
    if vs is None:
        return t0, t1, False
    armed = vs["arming_state"] == 2  # vehicle_status ARMING_STATE_ARMED
    if not armed.any():
        return t0, t1, False
    idx = np.flatnonzero(armed)
    start = vs["timestamp"][idx[0]]
    after = np.flatnonzero(~armed & (vs["timestamp"] > start))
    end = vs["timestamp"][after[0]] if after.size else t1
    return int(start), int(end), True


def in_window(t, w):
    return (t >= w[0]) & (t <= w[1])


def quat_angle_deg(qa, qb):
    """Angle (deg) of the rotation between unit quaternions qa and qb (rows w,x,y,z):
    2 acos(|qa . qb|) (Diebel 2006, 'Representing attitude', eq. 188 style metric)."""
    dot = np.abs(np.sum(qa * qb, axis=1))
    dot = np.clip(dot, 0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dot))


def interp_to(t_src, v_src, t_dst):
    return np.interp(t_dst.astype(float), t_src.astype(float), v_src.astype(float))


def ned_offset_m(lat_deg, lon_deg, lat0_deg, lon0_deg):
    """North/east offset (m) of (lat, lon) from (lat0, lon0) on the WGS-84 ellipsoid, with
    the meridian and prime-vertical radii at lat0 (Groves 2013, eqs. 2.105-2.106);
    error < 1 mm over a few km."""
    lat0 = math.radians(float(np.mean(lat0_deg)))
    s2 = math.sin(lat0) ** 2
    r_n = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
    r_e = WGS84_A_M / math.sqrt(1 - WGS84_E2 * s2)
    dn = np.radians(lat_deg - lat0_deg) * r_n
    de = np.radians(lon_deg - lon0_deg) * r_e * math.cos(lat0)
    return dn, de


def rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


# distance_sensor.orientation of a downward rangefinder (msg/DistanceSensor.msg
# ROTATION_DOWNWARD_FACING, MAV_SENSOR_ROTATION_PITCH_270), the only one EKF2 uses.
ROTATION_DOWNWARD_FACING = 25


def range_figures(ulog, win):
    """EKF2's use of a downward rangefinder while armed (module doc, "Range"); None when
    the log has no downward distance_sensor."""
    ds = None
    for inst in instances(ulog, "distance_sensor"):
        d = topic(ulog, "distance_sensor", inst)
        if np.any(d["orientation"] == ROTATION_DOWNWARD_FACING):
            ds = d
            break
    if ds is None:
        return None
    r = {"rng_ctrl": int(ulog.initial_parameters.get("EKF2_RNG_CTRL", 0))}
    m = in_window(ds["timestamp"], win)
    valid = m & (ds["signal_quality"] != 0)
    r["distance_samples_armed"] = int(m.sum())
    r["distance_valid_fraction"] = round(float(valid.sum() / m.sum()), 3) if m.any() else 0.0
    gpg = topic(ulog, "vehicle_global_position_groundtruth")
    vag = topic(ulog, "vehicle_attitude_groundtruth")
    if gpg is not None and vag is not None and valid.any():
        t = ds["timestamp"][valid]
        # truth height of the CG above the lowest point of the log (the vehicle on its gear)
        h = interp_to(gpg["timestamp"], gpg["alt"] - np.min(gpg["alt"]), t)
        w, x, y, z = (interp_to(vag["timestamp"], vag[f"q[{i}]"], t) for i in range(4))
        n = np.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        # third row of the body -> NED rotation of the ground-truth quaternion
        r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
        pos = [float(ulog.initial_parameters.get(f"EKF2_RNG_POS_{a}", 0.0)) for a in "XYZ"]
        # the CG's height the range gives: along the vertical, plus the sensor's depth
        h_rng = ds["current_distance"][valid] * r22 + r20 * pos[0] + r21 * pos[1] + r22 * pos[2]
        dh = h_rng - h
        r["range_height_minus_truth_mean_m"] = float(np.mean(dh))
        r["range_height_minus_truth_std_m"] = float(np.std(dh))
    a = topic(ulog, "estimator_aid_src_rng_hgt")
    if a is not None:
        ma = in_window(a["timestamp"], win)
        if ma.any():
            r["aid_samples_armed"] = int(ma.sum())
            r["fused_fraction"] = round(float(np.mean(a["fused"][ma])), 3)
            r["innovation_rejected"] = int(np.count_nonzero(a["innovation_rejected"][ma]))
            tr = a["test_ratio"][ma]
            tr = tr[np.isfinite(tr)]
            if tr.size:
                r["test_ratio_p95"] = float(np.percentile(tr, 95))
                r["test_ratio_max"] = float(tr.max())
    ef = topic(ulog, "estimator_status_flags")
    if ef is not None:
        mf = in_window(ef["timestamp"], win)
        if mf.any():
            for k in ("cs_rng_hgt", "cs_rng_terrain", "cs_rng_kin_consistent"):
                if k in ef:
                    r[k + "_fraction"] = round(float(np.mean(ef[k][mf])), 3)
            for k in ("cs_rng_fault", "cs_rng_stuck"):
                if k in ef:
                    r[k] = int(np.count_nonzero(ef[k][mf]))
    return r


def analyse(path):
    ulog = ULog(path)
    win_start, win_end, was_armed = armed_window(ulog)
    win = (win_start, win_end)
    rep = {
        "log": path,
        "duration_s": (ulog.last_timestamp - ulog.start_timestamp) * 1e-6,
        "armed": was_armed,
        "armed_s": (win_end - win_start) * 1e-6,
        "problems": [],
    }
    problems = rep["problems"]

    # --- EKF2 -------------------------------------------------------------------------
    ekf = {}
    for inst in instances(ulog, "estimator_status"):
        es = topic(ulog, "estimator_status", inst)
        m = in_window(es["timestamp"], win)
        e = {}
        for k in TEST_RATIOS:
            if k in es:
                v = es[k][m]
                v = v[np.isfinite(v)]
                if v.size:
                    e[k] = {"max": float(v.max()), "p95": float(np.percentile(v, 95))}
        e["filter_fault_flags_or"] = int(np.bitwise_or.reduce(es["filter_fault_flags"][m]))
        if "innovation_check_flags" in es:
            e["innovation_check_flags_or"] = int(
                np.bitwise_or.reduce(es["innovation_check_flags"][m])
            )
        e["reset_count_quat_last"] = int(es["reset_count_quat"][-1])
        e["reset_count_pos_ne_last"] = int(es["reset_count_pos_ne"][-1])
        if "mag_strength_gs" in es:
            e["mag_strength_gs"] = float(np.median(es["mag_strength_gs"]))
            e["mag_strength_ref_gs"] = float(np.median(es["mag_strength_ref_gs"]))
            e["mag_inclination_deg"] = float(np.median(es["mag_inclination_deg"]))
            e["mag_inclination_ref_deg"] = float(np.median(es["mag_inclination_ref_deg"]))
        if e["filter_fault_flags_or"]:
            problems.append(f"ekf{inst}: filter_fault_flags {e['filter_fault_flags_or']:#x}")
        for k, v in e.items():
            if k.endswith("_test_ratio") and v["p95"] > 1.0:
                problems.append(f"ekf{inst}: {k} p95 {v['p95']:.2f} > 1")
        ef = topic(ulog, "estimator_status_flags", inst)
        if ef is not None:
            mf = in_window(ef["timestamp"], win)
            flags = {}
            for k in ef:
                if k.startswith("fs_") or k in FAULT_FLAGS or k.startswith("reject_"):
                    n = int(np.count_nonzero(ef[k][mf]))
                    if n:
                        flags[k] = n
            e["fault_or_reject_samples"] = flags
            for k in flags:
                if k.startswith("fs_") or k in FAULT_FLAGS:
                    problems.append(f"ekf{inst}: {k} set in {flags[k]} samples")
            for k in ("cs_tilt_align", "cs_yaw_align", "cs_gnss_pos", "cs_baro_hgt",
                      "cs_mag_3d", "cs_mag_hdg", "cs_in_air", "cs_fuse_aspd", "cs_fixed_wing"):
                if k in ef:
                    e.setdefault("aiding_fraction_armed", {})[k] = round(
                        float(np.mean(ef[k][mf])) if mf.any() else 0.0, 3
                    )
        ekf[inst] = e
    rep["ekf2"] = ekf
    if not ekf:
        problems.append("no estimator_status in the log")

    # --- sensors ----------------------------------------------------------------------
    sens = {}
    si = topic(ulog, "sensors_status_imu")
    if si is not None:
        m = in_window(si["timestamp"], win)
        for kind in ("accel", "gyro"):
            for i in range(4):
                dev = si[f"{kind}_device_ids[{i}]"]
                if not np.any(dev):
                    continue
                bad = int(np.count_nonzero(~si[f"{kind}_healthy[{i}]"][m].astype(bool)))
                sens[f"{kind}{i}_unhealthy_samples"] = bad
                if bad:
                    problems.append(f"{kind}{i} (dev {int(dev.max())}) unhealthy in {bad} samples")
    for kind in ("baro", "mag"):
        ss = topic(ulog, f"sensors_status_{kind}")
        if ss is None:
            continue
        m = in_window(ss["timestamp"], win)
        for i in range(4):
            if not np.any(ss[f"device_ids[{i}]"]):
                continue
            bad = int(np.count_nonzero(~ss[f"healthy[{i}]"][m].astype(bool)))
            sens[f"{kind}{i}_unhealthy_samples"] = bad
            if bad:
                problems.append(f"{kind}{i} unhealthy in {bad} samples")
    for inst in instances(ulog, "vehicle_imu_status"):
        vi = topic(ulog, "vehicle_imu_status", inst)
        m = in_window(vi["timestamp"], win)
        d = {
            "accel_clipping": [int(vi[f"accel_clipping[{a}]"][-1]) for a in range(3)],
            "gyro_clipping": [int(vi[f"gyro_clipping[{a}]"][-1]) for a in range(3)],
            "accel_error_count": int(vi["accel_error_count"][-1]),
            "gyro_error_count": int(vi["gyro_error_count"][-1]),
            "accel_rate_hz": float(np.median(vi["accel_rate_hz"])),
            "accel_vibration_max_mps2": float(vi["accel_vibration_metric"][m].max())
            if m.any() else float("nan"),
            "gyro_vibration_max_rps": float(vi["gyro_vibration_metric"][m].max())
            if m.any() else float("nan"),
            "coning_max_rad2": float(vi["delta_angle_coning_metric"][m].max())
            if m.any() else float("nan"),
        }
        if sum(d["accel_clipping"]) or sum(d["gyro_clipping"]):
            problems.append(f"imu{inst}: clipping accel {d['accel_clipping']} gyro {d['gyro_clipping']}")
        sens[f"imu{inst}"] = d
    rep["sensors"] = sens
    msgs = [
        (m.timestamp * 1e-6, m.log_level_str(), m.message)
        for m in ulog.logged_messages
        if m.log_level <= 4  # 0..4 = EMERG..WARNING (ULog spec, logged messages)
    ]
    rep["px4_warnings"] = msgs

    # --- failsafes --------------------------------------------------------------------
    # vehicle_status.failsafe: commander's failsafe state machine has taken an action (RTL,
    # land, hold, ...). Counted as activations (rising edges) while armed; reported, not a
    # problem by itself (a fault injected on purpose should trigger one).
    vs = topic(ulog, "vehicle_status")
    if vs is not None and "failsafe" in vs:
        m = in_window(vs["timestamp"], win)
        f = vs["failsafe"][m].astype(bool)
        rises = int(np.count_nonzero(f[1:] & ~f[:-1]) + (1 if f.size and f[0] else 0))
        rep["failsafe_activations"] = rises
        if rises:
            rep["failsafe_first_s"] = float(vs["timestamp"][m][np.argmax(f)] * 1e-6)

    # --- range (optional) -------------------------------------------------------------
    rng = range_figures(ulog, win)
    if rng is not None:
        rep["range"] = rng
        if rng["rng_ctrl"] and rng.get("fused_fraction", 0.0) == 0.0:
            problems.append(f"range never fused while armed (EKF2_RNG_CTRL {rng['rng_ctrl']})")
        for k in ("cs_rng_fault", "cs_rng_stuck"):
            if rng.get(k, 0):
                problems.append(f"ekf0: {k} set in {rng[k]} samples")

    # --- estimate vs truth ------------------------------------------------------------
    truth = {}
    va = topic(ulog, "vehicle_attitude")
    vag = topic(ulog, "vehicle_attitude_groundtruth")
    if va is not None and vag is not None:
        t = va["timestamp"]
        m = in_window(t, win) & (t >= vag["timestamp"][0]) & (t <= vag["timestamp"][-1])
        q_est = np.column_stack([va[f"q[{i}]"][m] for i in range(4)])
        q_true = np.column_stack([interp_to(vag["timestamp"], vag[f"q[{i}]"], t[m]) for i in range(4)])
        q_true /= np.linalg.norm(q_true, axis=1, keepdims=True)
        err = quat_angle_deg(q_est, q_true)
        truth["attitude_err_rms_deg"] = rms(err)
        truth["attitude_err_max_deg"] = float(err.max()) if err.size else float("nan")
        # yaw alone: heading errors are what a bad mag model shows first
        def yaw(q):
            return np.arctan2(2 * (q[:, 0] * q[:, 3] + q[:, 1] * q[:, 2]),
                              1 - 2 * (q[:, 2] ** 2 + q[:, 3] ** 2))
        dyaw = np.degrees(np.angle(np.exp(1j * (yaw(q_est) - yaw(q_true)))))
        truth["yaw_err_mean_deg"] = float(np.mean(dyaw)) if dyaw.size else float("nan")
        truth["samples_att"] = int(m.sum())
    else:
        problems.append("no vehicle_attitude_groundtruth (does the plant send HIL_STATE_QUATERNION?)")
    gp = topic(ulog, "vehicle_global_position")
    gpg = topic(ulog, "vehicle_global_position_groundtruth")
    if gp is not None and gpg is not None:
        t = gp["timestamp"]
        m = in_window(t, win) & (t >= gpg["timestamp"][0]) & (t <= gpg["timestamp"][-1])
        lat_t = interp_to(gpg["timestamp"], gpg["lat"], t[m])
        lon_t = interp_to(gpg["timestamp"], gpg["lon"], t[m])
        alt_t = interp_to(gpg["timestamp"], gpg["alt"], t[m])
        dn, de = ned_offset_m(gp["lat"][m], gp["lon"][m], lat_t, lon_t)
        dh = np.hypot(dn, de)
        dv = gp["alt"][m] - alt_t
        truth["horiz_err_rms_m"] = rms(dh)
        truth["horiz_err_max_m"] = float(dh.max()) if dh.size else float("nan")
        truth["north_err_mean_m"] = float(np.mean(dn)) if dn.size else float("nan")
        truth["east_err_mean_m"] = float(np.mean(de)) if de.size else float("nan")
        truth["vert_err_mean_m"] = float(np.mean(dv)) if dv.size else float("nan")
        truth["vert_err_std_m"] = float(np.std(dv)) if dv.size else float("nan")
        truth["samples_pos"] = int(m.sum())
    else:
        problems.append("no vehicle_global_position_groundtruth")
    rep["truth"] = truth
    if truth.get("attitude_err_rms_deg", 0.0) >= 1.0:
        problems.append(f"attitude error RMS {truth['attitude_err_rms_deg']:.2f} deg >= 1")
    if truth.get("horiz_err_rms_m", 0.0) >= 1.0:
        problems.append(f"horizontal position error RMS {truth['horiz_err_rms_m']:.2f} m >= 1")
    rep["pass"] = not problems
    return rep


def print_report(rep, out=sys.stdout):
    p = lambda *a: print(*a, file=out)  # noqa: E731
    scored = f"armed {rep['armed_s']:.1f} s scored" if rep["armed"] else "never armed: all scored"
    p(f"ULog {rep['log']}: {rep['duration_s']:.1f} s, {scored}")
    for inst, e in rep["ekf2"].items():
        ratios = "  ".join(
            f"{k.replace('_test_ratio', '')} {v['p95']:.2f}/{v['max']:.2f}"
            for k, v in e.items() if k.endswith("_test_ratio")
        )
        p(f"  ekf{inst} test ratios p95/max: {ratios}")
        p(f"  ekf{inst} filter_fault_flags {e['filter_fault_flags_or']:#x}"
          f"  innovation_check_flags {e.get('innovation_check_flags_or', 0):#x}"
          f"  quat resets {e['reset_count_quat_last']}")
        if "mag_strength_gs" in e and math.isfinite(e["mag_strength_gs"]):
            p(f"  ekf{inst} mag {e['mag_strength_gs']:.3f} G (WMM {e['mag_strength_ref_gs']:.3f}),"
              f" incl {e['mag_inclination_deg']:.1f} deg (WMM {e['mag_inclination_ref_deg']:.1f})")
        if e.get("fault_or_reject_samples"):
            p(f"  ekf{inst} fault/reject samples: {e['fault_or_reject_samples']}")
        if e.get("aiding_fraction_armed"):
            p(f"  ekf{inst} aiding (fraction of armed time): {e['aiding_fraction_armed']}")
    for k, v in rep["sensors"].items():
        p(f"  {k}: {v}")
    t = rep["truth"]
    if "attitude_err_rms_deg" in t:
        p(f"  attitude vs truth: RMS {t['attitude_err_rms_deg']:.3f} deg, max "
          f"{t['attitude_err_max_deg']:.3f} deg, mean yaw error {t['yaw_err_mean_deg']:+.3f} deg")
    if "horiz_err_rms_m" in t:
        p(f"  position vs truth: horizontal RMS {t['horiz_err_rms_m']:.3f} m, max "
          f"{t['horiz_err_max_m']:.3f} m (mean N {t['north_err_mean_m']:+.3f} E "
          f"{t['east_err_mean_m']:+.3f}); vertical mean {t['vert_err_mean_m']:+.3f} m "
          f"std {t['vert_err_std_m']:.3f} m")
    if "range" in rep:
        p(f"  range (armed): {rep['range']}")
    if "failsafe_activations" in rep:
        first = (f", first at {rep['failsafe_first_s']:.1f} s"
                 if rep["failsafe_activations"] else "")
        p(f"  failsafe activations while armed: {rep['failsafe_activations']}{first}")
    if rep["px4_warnings"]:
        p(f"  PX4 warnings/errors ({len(rep['px4_warnings'])}):")
        for ts, lvl, msg in rep["px4_warnings"][:40]:
            p(f"    {ts:8.2f} {lvl}: {msg}")
    for pr in rep["problems"]:
        p(f"  PROBLEM: {pr}")
    p(f"ULOG REPORT: {'PASS' if rep['pass'] else 'FAIL'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ulog")
    ap.add_argument("--json", help="also write the report as JSON")
    a = ap.parse_args()
    rep = analyse(a.ulog)
    print_report(rep)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rep, f, indent=1, default=str)
    return 0 if rep["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
