#!/usr/bin/env python3
"""Check the plant's simulation parameters over MAVLink with pymavlink, as a script would.

    python3 tools/check_params.py --port 14551 --count 22 [--timeout 20]

The plant must be sending its ground-station telemetry to 127.0.0.1:PORT (`sixdof run --gcs
udp:127.0.0.1:PORT`). This script listens there (`mavutil.mavlink_connection("udpin:...")`,
as a ground station), waits for the plant's HEARTBEAT, and checks the parameter protocol
(mavlink.io, "Parameter Protocol"):

* list: PARAM_REQUEST_LIST gives COUNT PARAM_VALUEs, each with param_count COUNT, every
  param_index 0..COUNT-1 once, names starting SIM_, finite values;
* read: PARAM_REQUEST_READ by name (index -1) and by index give the same parameter;
* set: PARAM_SET SIM_WIND_SPD 6.5 is echoed with 6.5, and a read gives 6.5 back;
* refuse: PARAM_SET SIM_GPS_DISABLE 2 (a flag) gets a STATUSTEXT naming it and a PARAM_VALUE
  with the value still in force (0); PARAM_SET of an unknown name gets a STATUSTEXT.

Prints one line per check and "check_params: RESULT PASS|FAIL"; exit 0 pass, 1 fail,
2 no plant heard, 4 pymavlink missing.
"""

import argparse
import math
import sys
import time

try:
    from pymavlink import mavutil
except ImportError:  # pragma: no cover - depends on the environment
    print("check_params: pymavlink missing; pip install -r tools/requirements.txt", file=sys.stderr)
    sys.exit(4)


def name_of(m):
    pid = m.param_id
    if isinstance(pid, bytes):
        pid = pid.decode(errors="replace")
    return pid.rstrip("\x00")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--count", type=int, required=True, help="parameters the plant has")
    ap.add_argument("--timeout", type=float, default=20.0, help="wall seconds per exchange")
    args = ap.parse_args(argv)

    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{args.port}", source_system=255,
                                      source_component=190)
    hb = conn.wait_heartbeat(timeout=args.timeout)
    if hb is None:
        print("check_params: no HEARTBEAT from the plant")
        return 2
    sysid, compid = hb.get_srcSystem(), hb.get_srcComponent()
    print(f"check_params: plant is system {sysid}, component {compid}")
    failures = []

    def check(ok, what):
        print(f"check_params: {'ok  ' if ok else 'FAIL'} {what}")
        if not ok:
            failures.append(what)

    def wait(types, pred=lambda m: True, timeout=args.timeout):
        end = time.time() + timeout
        while time.time() < end:
            m = conn.recv_match(type=types, blocking=True, timeout=0.5)
            if m is not None and m.get_srcSystem() == sysid and pred(m):
                return m
        return None

    # list
    conn.mav.param_request_list_send(sysid, compid)
    seen = {}
    end = time.time() + args.timeout
    while len(seen) < args.count and time.time() < end:
        m = wait("PARAM_VALUE", timeout=1.0)
        if m is not None:
            seen[m.param_index] = m
    counts = {m.param_count for m in seen.values()}
    check(sorted(seen) == list(range(args.count)),
          f"list: indices 0..{args.count - 1} once each (got {len(seen)})")
    check(counts == {args.count}, f"list: param_count {counts}")
    check(all(name_of(m).startswith("SIM_") and math.isfinite(m.param_value) for m in seen.values()),
          "list: SIM_ names, finite values")

    # read by name and by index
    conn.mav.param_request_read_send(sysid, compid, b"SIM_GPS_DISABLE", -1)
    by_name = wait("PARAM_VALUE", lambda m: name_of(m) == "SIM_GPS_DISABLE")
    index = by_name.param_index if by_name is not None else 0
    conn.mav.param_request_read_send(sysid, compid, b"", index)
    by_index = wait("PARAM_VALUE", lambda m: m.param_index == index)
    check(by_name is not None and by_index is not None and name_of(by_index) == "SIM_GPS_DISABLE",
          f"read: by name and by index {index} give SIM_GPS_DISABLE")

    # set
    conn.mav.param_set_send(sysid, compid, b"SIM_WIND_SPD", 6.5,
                            mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    echo = wait("PARAM_VALUE", lambda m: name_of(m) == "SIM_WIND_SPD")
    check(echo is not None and echo.param_value == 6.5, f"set: SIM_WIND_SPD echoed {getattr(echo, 'param_value', None)}")
    conn.mav.param_request_read_send(sysid, compid, b"SIM_WIND_SPD", -1)
    back = wait("PARAM_VALUE", lambda m: name_of(m) == "SIM_WIND_SPD")
    check(back is not None and back.param_value == 6.5, "set: read back 6.5")

    # refuse: out of range, then unknown
    conn.mav.param_set_send(sysid, compid, b"SIM_GPS_DISABLE", 2.0,
                            mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    text = wait("STATUSTEXT", lambda m: "SIM_GPS_DISABLE" in m.text)
    value = wait("PARAM_VALUE", lambda m: name_of(m) == "SIM_GPS_DISABLE")
    check(text is not None, f"refuse: STATUSTEXT {getattr(text, 'text', None)!r}")
    check(value is not None and value.param_value == 0.0, "refuse: the value in force (0) is sent back")
    conn.mav.param_set_send(sysid, compid, b"SIM_NO_SUCH", 1.0,
                            mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    text = wait("STATUSTEXT", lambda m: "unknown parameter" in m.text)
    check(text is not None, f"refuse: unknown name, STATUSTEXT {getattr(text, 'text', None)!r}")

    print(f"check_params: RESULT {'PASS' if not failures else 'FAIL'}", flush=True)
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
