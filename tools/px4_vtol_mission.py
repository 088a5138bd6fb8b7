"""The VTOL mission of tools/px4_sitl_flight.py (`--vehicle vtol` on airframes/quadplane.toml,
PX4 1040; `--vehicle tiltrotor` on airframes/tiltrotor.toml, PX4 1042): a vertical take-off to
20 m, the transition to fixed-wing flight, a loiter and a waypoint, and a VTOL landing with
its back-transition, as PX4's mission items say it (MAV_CMD_NAV_VTOL_TAKEOFF 84, LOITER_TIME,
WAYPOINT, MAV_CMD_NAV_VTOL_LAND 85; PX4 flies the take-off straight up in multicopter mode,
transitions toward the take-off waypoint, and back-transitions on the approach to the land
waypoint).

Scored: each VTOL state PX4 reports in EXTENDED_SYS_STATE.vtol_state (MAV_VTOL_STATE_MC 3,
TRANSITION_TO_FW 1, FW 4, TRANSITION_TO_MC 2) seen in that order, the take-off climbing to
20 m in multicopter mode before the transition, every mission item reached, the loiter's laps
and radius from GLOBAL_POSITION_INT, the landing on the ground within 10 m of the land point
and disarmed. The ULog is scored by tools/ulog_report.py as every flight's.
"""

import math

from mavgcs import VTOL_STATE, LoiterLaps, mav, offset_latlon, vtol_sequence_seen, vtol_state


def fly_vtol(g, args, log, res, rel_alt, landed_state):
    hp = g.last["HOME_POSITION"]
    lat0, lon0 = hp.latitude * 1e-7, hp.longitude * 1e-7
    f = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    nan = float("nan")
    alt_to = args.vtol_takeoff_alt
    alt = args.vtol_alt
    r = args.vtol_loiter_radius
    takeoff_pt = offset_latlon(lat0, lon0, 300.0, 0.0)
    loiter_c = offset_latlon(lat0, lon0, 600.0, 0.0)
    wp = offset_latlon(lat0, lon0, 400.0, 400.0)
    loiter_s = 2 * math.pi * r / args.cruise_mps  # one lap at the cruise airspeed
    items = [
        (f, mav.MAV_CMD_NAV_VTOL_TAKEOFF, 0, 0, 0, nan, *takeoff_pt, alt_to),
        (f, mav.MAV_CMD_NAV_LOITER_TIME, loiter_s, 0, r, 1.0, *loiter_c, alt),
        (f, mav.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, nan, *wp, alt),
        (f, mav.MAV_CMD_NAV_VTOL_LAND, 0, 0, 0, nan, lat0, lon0, 0.0),
    ]
    if not g.upload_mission(items):
        log("mission upload failed")
        return False
    log(f"mission uploaded: VTOL take-off to {alt_to:.0f} m toward 300 m north, loiter "
        f"{loiter_s:.0f} s r {r:.0f} m at {alt:.0f} m, waypoint 400 m N 400 m E, VTOL land at home")
    if not g.arm():
        return False
    states = []
    climb = {"mc_max_alt_m": 0.0}
    laps = LoiterLaps(loiter_c, r)

    def watch():
        s = vtol_state(g)
        if s is not None and (not states or states[-1] != s):
            states.append(s)
            log(f"vtol state {VTOL_STATE.get(s, s)} at {g.t_boot_s or 0:.1f} s, height "
                f"{rel_alt(g):.1f} m, mode {g.mode}")
        if s == mav.MAV_VTOL_STATE_MC and all(x == mav.MAV_VTOL_STATE_MC for x in states):
            climb["mc_max_alt_m"] = max(climb["mc_max_alt_m"], rel_alt(g))
        mc, gp = g.last.get("MISSION_CURRENT"), g.last.get("GLOBAL_POSITION_INT")
        if mc is not None and gp is not None and mc.seq == 1:
            laps.update(gp)
        return landed_state(g) == mav.MAV_LANDED_STATE_ON_GROUND and len(g.reached) >= 3 \
            and not g.armed

    r_ = g.command(mav.MAV_CMD_MISSION_START, 0, len(items) - 1)
    log(f"mission start (result {r_})")
    done = g.wait(watch, args.vtol_timeout, "landed and disarmed after the mission")
    names = [VTOL_STATE.get(s, str(s)) for s in states]
    res["vtol_states"] = "-".join(names)
    res["vtol_sequence_ok"] = vtol_sequence_seen(names)
    res["mc_climb_max_m"] = climb["mc_max_alt_m"]
    res["mission_reached"] = sorted(g.reached)
    res["loiter_laps"] = laps.laps
    res["loiter_radius_mean_m"] = laps.mean_radius_m
    res["loiter_radius_err_max_m"] = laps.max_radius_error_m
    res["land_dist_m"] = g.distance_from_m(lat0, lon0)
    res["landed_disarmed"] = done
    climbed = climb["mc_max_alt_m"] > alt_to - 2.0
    reached = set(range(len(items) - 1)) <= g.reached
    landed_near = res["land_dist_m"] < 10.0
    log(f"vtol states {res['vtol_states']} (sequence {'ok' if res['vtol_sequence_ok'] else 'NOT'}"
        f" seen), multicopter climb to {climb['mc_max_alt_m']:.1f} m, reached "
        f"{res['mission_reached']}, loiter {laps.laps:.2f} laps r {laps.mean_radius_m:.1f} m, "
        f"landed {res['land_dist_m']:.1f} m from the land point, disarmed {done}")
    return done and res["vtol_sequence_ok"] and climbed and reached and landed_near \
        and laps.laps >= 0.9
