#!/usr/bin/env python3
"""Check MAVLink 2 signing on the plant's ground-station link with pymavlink, an
implementation of the signing spec (mavlink.io, "Message Signing") independent of the plant's.

    python3 tools/check_signing.py sign --key HEX --timestamp T --link-id L
    python3 tools/check_signing.py params --port P --key HEX --wrong-key HEX
    python3 tools/check_signing.py verify --port P --key HEX --count 1000
    python3 tools/check_signing.py fuzz --port P --key HEX --count 100000 --seconds 20

The plant runs `sixdof run --gcs udp:127.0.0.1:P --gcs-key FILE` with the key HEX (64 hex
digits) in FILE; this script listens on P as a ground station (system 255, component 190).

* sign: print, one per line in hex, the frames pymavlink's `sign_packet` makes of a
  PARAM_SET (SIM_WIND_SPD 7, to system 200) and a COMMAND_LONG (arm, trailing zeros trimmed)
  with that key and link id, both at sequence 0 (pack() does not count it), the first at
  the timestamp given, the second one tick later; the plant's frames are compared with
  them byte for byte.
* params: signed (`setup_signing`), read SIM_WIND_SPD and set it (4.5, then 6.25 with the
  frame kept, then 5.5); then a PARAM_SET of 9 and a PARAM_REQUEST_READ unsigned, the same
  signed with the wrong key, and the kept signed PARAM_SET of 6.25 replayed, all written
  while the connection checks nothing (an answer to any would be seen): none may be
  answered, and the value read back signed after each kind must still be 5.5.
* verify: COUNT plant messages whose signatures pymavlink's `check_signature` accepts (its
  replay check included: each stream's timestamps must increase), none rejected; a signed
  PARAM_REQUEST_LIST every 0.25 s makes the plant talk faster than its telemetry alone.
* fuzz: COUNT forged or mutated frames at the plant over SECONDS, each from one of six
  kinds: bit flips of a signed frame left with its CRC; bit flips in the header, payload,
  link id, timestamp or signature of a signed frame with the CRC made good again (so that
  only the signature check can refuse it); replays of signed frames the plant accepted;
  frames signed with another key; frames signed with the key but a timestamp ten minutes
  old on a new stream; unsigned MAVLink 2 and MAVLink 1 frames. The frames carry
  PARAM_SET (SIM_WIND_SPD 20, SIM_ENGINE_FAIL 1, SIM_GPS_DISABLE 1), COMMAND_LONG arm and
  MANUAL_CONTROL. Then the parameters read back signed must be unchanged.

Each mode prints one line per check, a `check_signing-figures:` line of key=value figures
and "check_signing: RESULT PASS|FAIL"; exit 0 pass, 1 fail, 2 no plant heard, 4 pymavlink
missing.
"""

import argparse
import os
import random
import socket
import struct
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
try:
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import common as mav
except ImportError:  # pragma: no cover - depends on the environment
    print("check_signing: pymavlink missing; pip install -r tools/requirements.txt", file=sys.stderr)
    sys.exit(4)

NAME = "SIM_WIND_SPD"
REAL32 = mav.MAV_PARAM_TYPE_REAL32
EPOCH_UNIX_S = 1420070400  # the signing epoch, 2015-01-01 00:00:00 UTC
TEN_MINUTES = 10 * 60 * 100_000  # in the signature's 10 us units


def now_timestamp():
    """The signing timestamp of the wall clock now (10 us units since 2015-01-01)."""
    return int((time.time() - EPOCH_UNIX_S) * 100_000)


def name_of(m):
    pid = m.param_id
    if isinstance(pid, bytes):
        pid = pid.decode(errors="replace")
    return pid.rstrip("\x00")


class Checks:
    def __init__(self):
        self.failures = []

    def check(self, ok, what):
        print(f"check_signing: {'ok  ' if ok else 'FAIL'} {what}", flush=True)
        if not ok:
            self.failures.append(what)

    def result(self, figures):
        print("check_signing-figures: " + " ".join(f"{k}={v}" for k, v in figures.items()))
        verdict = "PASS" if not self.failures else "FAIL"
        print(f"check_signing: RESULT {verdict}", flush=True)
        return 0 if verdict == "PASS" else 1


def encoder(key, link_id=0, timestamp=None, system=255, component=190):
    """A pymavlink MAVLink 2 encoder that signs with `key` (None: unsigned)."""
    m = mav.MAVLink(None, srcSystem=system, srcComponent=component)
    if key is not None:
        m.signing.secret_key = key
        m.signing.link_id = link_id
        m.signing.timestamp = now_timestamp() if timestamp is None else timestamp
        m.signing.sign_outgoing = True
    return m


def cmd_sign(args):
    m = encoder(bytes.fromhex(args.key), args.link_id, args.timestamp)
    print(m.param_set_encode(200, 1, NAME.encode(), 7.0, REAL32).pack(m).hex())
    arm = m.command_long_encode(200, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    print(arm.pack(m).hex())
    return 0


def connect(args):
    """The ground-station connection on `args.port` and the plant's HEARTBEAT, then signing
    with `args.key` (no `allow_unsigned_callback`: unsigned messages are refused); None for
    the HEARTBEAT when none came (said)."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{args.port}", source_system=255,
                                      source_component=190)
    hb = conn.wait_heartbeat(timeout=args.timeout)
    if hb is None:
        print("check_signing: no HEARTBEAT from the plant")
    else:
        conn.setup_signing(bytes.fromhex(args.key), sign_outgoing=True)
    return conn, hb


def drain(conn):
    """Read away what has arrived, so that an answer waited for is to the request sent next
    (an answer to an earlier request left queued would pass for it)."""
    while conn.recv_msg() is not None:
        pass


def answer(conn, pred, timeout):
    """The first PARAM_VALUE within `timeout` that `pred` takes, or None."""
    end = time.time() + timeout
    while time.time() < end:
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=max(0.01, end - time.time()))
        if m is not None and pred(m):
            return m
    return None


def cmd_params(args):
    key, wrong = bytes.fromhex(args.key), bytes.fromhex(args.wrong_key)
    conn, hb = connect(args)
    if hb is None:
        return 2
    c = Checks()
    # a HEARTBEAT that arrived before signing was set up is not checked: take a new one
    hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=args.timeout)
    c.check(hb is not None and hb.get_signed(), "the plant's HEARTBEAT is signed with the key")
    sysid = hb.get_srcSystem() if hb is not None else 200
    named = lambda m: name_of(m) == NAME  # noqa: E731

    def read(timeout):
        drain(conn)
        conn.mav.param_request_read_send(sysid, 1, NAME.encode(), -1)
        m = answer(conn, named, timeout)
        return None if m is None else m.param_value

    def set_(value, timeout):
        drain(conn)
        conn.mav.param_set_send(sysid, 1, NAME.encode(), value, REAL32)
        m = answer(conn, lambda m: named(m) and m.param_value == value, timeout)
        return None if m is None else m.param_value

    v0 = read(args.timeout)
    c.check(v0 is not None, f"signed PARAM_REQUEST_READ {NAME} answered: {v0}")
    c.check(set_(4.5, args.timeout) == 4.5, f"signed PARAM_SET {NAME} 4.5 echoed")
    kept = conn.mav.param_set_encode(sysid, 1, NAME.encode(), 6.25, REAL32).pack(conn.mav)
    drain(conn)
    conn.write(kept)
    c.check(answer(conn, lambda m: named(m) and m.param_value == 6.25, args.timeout) is not None,
            f"signed PARAM_SET {NAME} 6.25 echoed (the frame kept for the replay)")
    c.check(set_(5.5, args.timeout) == 5.5, f"signed PARAM_SET {NAME} 5.5 echoed")

    # The refused frames are written raw while the connection itself checks nothing, so
    # that an answer to any of them would be seen; after each kind, the value is read back
    # signed.
    def refused(frames, what):
        conn.disable_signing()
        for frame, wanted in frames:
            drain(conn)
            conn.write(frame)
            got = answer(conn, wanted, args.refused_wait)
            c.check(got is None, f"{what}: {'not answered' if got is None else got}")
        conn.setup_signing(key, sign_outgoing=True)
        v = read(args.timeout)
        c.check(v == 5.5, f"{NAME} read back signed after {what}: {v} (5.5, unchanged)")
        return v

    def set_and_read(m):
        return [
            (m.param_set_encode(sysid, 1, NAME.encode(), 9.0, REAL32).pack(m), named),
            (m.param_request_read_encode(sysid, 1, NAME.encode(), -1).pack(m), named),
        ]

    refused(set_and_read(encoder(None)), "unsigned PARAM_SET 9 and PARAM_REQUEST_READ")
    refused(set_and_read(encoder(wrong)), "PARAM_SET 9 and PARAM_REQUEST_READ with another key")
    v = refused([(kept, named)], "the kept signed PARAM_SET 6.25 replayed")
    return c.result({"unsigned_sent": 2, "bad_signature_sent": 2, "replayed_sent": 1,
                     "value": v})


def cmd_verify(args):
    conn, hb = connect(args)
    if hb is None:
        return 2
    c = Checks()
    s = conn.mav.signing
    good0, bad0, rejected0 = s.goodsig_count, s.badsig_count, s.reject_count
    kinds, first, last, plant = {}, None, None, None
    end, ask = time.time() + args.timeout, 0.0
    sysid = hb.get_srcSystem()
    while s.goodsig_count - good0 < args.count and time.time() < end:
        if time.time() >= ask:
            conn.mav.param_request_list_send(sysid, 1)
            ask = time.time() + 0.25
        m = conn.recv_msg()
        if m is None:
            time.sleep(0.001)
            continue
        if m.get_type() == "BAD_DATA" or not m.get_signed():
            continue
        kinds[m.get_type()] = kinds.get(m.get_type(), 0) + 1
        plant = (0, m.get_srcSystem(), m.get_srcComponent())
        t = s.stream_timestamps.get(plant)
        first = t if first is None else first
        last = t
    good, bad = s.goodsig_count - good0, s.badsig_count - bad0
    rejected = s.reject_count - rejected0
    wall = now_timestamp()
    c.check(good >= args.count, f"{good} plant messages with good signatures (want {args.count})")
    c.check(bad == 0 and rejected == 0, f"{bad} bad signatures, {rejected} unsigned rejected")
    # telemetry (5 kinds) and the parameter answers; a short run may see fewer
    want_kinds = 5 if args.count >= 500 else 1
    c.check(len(kinds) >= want_kinds, f"of {len(kinds)} kinds: {kinds}")
    lag = None if last is None else (wall - last) / 1e5
    c.check(lag is not None and abs(lag) < 5.0,
            f"the plant's last timestamp is the wall clock's (behind it by {lag} s)")
    return c.result({"good": good, "bad": bad, "rejected": rejected, "first_timestamp": first,
                     "last_timestamp": last, "kinds": len(kinds)})


def x25(data):
    """MAVLink's CRC-16/MCRF4XX (pymavlink's x25crc)."""
    return mavutil.x25crc(data).crc


def recrc(frame):
    """`frame` (a v2 frame, signed or not) with its CRC made good for its header and payload;
    unchanged if its message id is unknown to the dialect."""
    n = frame[1]
    msgid = frame[7] | frame[8] << 8 | frame[9] << 16
    extra = mav.mavlink_map[msgid].crc_extra if msgid in mav.mavlink_map else None
    if extra is None or 10 + n + 2 > len(frame):
        return frame
    crc = x25(bytes(frame[1:10 + n]) + bytes([extra]))
    frame[10 + n:12 + n] = struct.pack("<H", crc)
    return frame


def flip(frame, lo, hi, rng):
    """One to three distinct random bits of frame[lo:hi] flipped (hi exclusive): never the
    frame as signed, which the plant would rightly accept."""
    for bit in rng.sample(range(8 * lo, 8 * hi), min(8 * (hi - lo), rng.randint(1, 3))):
        frame[bit // 8] ^= 1 << (bit % 8)
    return frame


def attacks(m, sysid):
    """The frames of the messages an intruder would send, packed by `m`."""
    return [
        m.param_set_encode(sysid, 1, b"SIM_WIND_SPD", 20.0, REAL32).pack(m),
        m.param_set_encode(sysid, 1, b"SIM_ENGINE_FAIL", 1.0, REAL32).pack(m),
        m.param_set_encode(sysid, 1, b"SIM_GPS_DISABLE", 1.0, REAL32).pack(m),
        m.command_long_encode(sysid, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 21196, 0, 0, 0, 0, 0).pack(m),
        m.manual_control_encode(sysid, 0, 0, 1000, 500, 0).pack(m),
    ]


def forgery(kind, rng, signed, replays, sysid):
    """One frame of `kind` (module documentation; "stale" frames are made by the caller,
    "unsigned" ones here, their CRC good or not)."""
    if kind == "flip":
        f = bytearray(rng.choice(signed))
        return flip(f, 0, len(f), rng)
    if kind == "flip_recrc":
        f = bytearray(rng.choice(signed))
        n = f[1]
        region = rng.choice(["header", "payload", "link", "timestamp", "signature"])
        lo, hi = {"header": (2, 10), "payload": (10, 10 + n), "link": (12 + n, 13 + n),
                  "timestamp": (13 + n, 19 + n), "signature": (19 + n, 25 + n)}[region]
        return recrc(flip(f, lo, hi, rng))
    if kind == "replay":
        return rng.choice(replays)
    if kind == "other_key":
        m = encoder(rng.randbytes(32), rng.randrange(256))
        return rng.choice(attacks(m, sysid))
    m = mav.MAVLink(None, srcSystem=255, srcComponent=190)
    f = rng.choice(attacks(m, sysid))
    return f if rng.random() < 0.5 else bytes(recrc(bytearray(f)))


def cmd_fuzz(args):
    key = bytes.fromhex(args.key)
    conn, hb = connect(args)
    if hb is None:
        return 2
    c = Checks()
    sysid = hb.get_srcSystem()
    plant = next(iter(conn.clients))  # the address the plant sends from
    rng = random.Random(args.seed)
    legit = 0

    def read_all():
        nonlocal legit
        values = {}
        for name in ("SIM_WIND_SPD", "SIM_ENGINE_FAIL", "SIM_GPS_DISABLE"):
            drain(conn)
            conn.mav.param_request_read_send(sysid, 1, name.encode(), -1)
            legit += 1
            m = answer(conn, lambda m, name=name: name_of(m) == name, args.timeout)
            values[name] = None if m is None else m.param_value
        return values

    before = read_all()
    c.check(None not in before.values(), f"signed reads before: {before}")
    # frames the plant accepted, kept for replaying: the reads just sent, again
    me = encoder(key, 0, conn.mav.signing.timestamp + 1)
    replays = []
    for name in ("SIM_WIND_SPD", "SIM_ENGINE_FAIL", "SIM_GPS_DISABLE"):
        f = me.param_request_read_encode(sysid, 1, name.encode(), -1).pack(me)
        conn.write(f)
        legit += 1
        replays.append(f)
    time.sleep(0.2)
    conn.mav.signing.timestamp = max(conn.mav.signing.timestamp, me.signing.timestamp) + 1
    # templates: signed with the key at timestamps ahead of all, never sent themselves
    ahead = encoder(key, 0, conn.mav.signing.timestamp + 10 * args.count)
    signed = [bytes(f) for _ in range(20) for f in attacks(ahead, sysid)]
    stale = encoder(key, 0, now_timestamp() - TEN_MINUTES)
    kinds = ["flip", "flip_recrc", "replay", "other_key", "stale", "unsigned"]
    sent = {k: 0 for k in kinds}
    sock = conn.port
    t0 = time.time()
    batch = max(1, args.count // max(1, int(args.seconds * 100)))
    for i in range(args.count):
        kind = kinds[i % len(kinds)] if i < len(kinds) else rng.choice(kinds)
        if kind == "stale":
            stale.srcComponent = rng.randrange(256)  # a new stream each time
            stale.signing.timestamp = now_timestamp() - TEN_MINUTES - rng.randrange(TEN_MINUTES)
            frame = rng.choice(attacks(stale, sysid))
        elif kind == "unsigned" and rng.random() < 0.3:
            m1 = mav.MAVLink(None, srcSystem=255, srcComponent=190)
            frame = m1.param_set_encode(sysid, 1, b"SIM_WIND_SPD", 20.0, REAL32).pack(m1, force_mavlink1=True)
        else:
            frame = forgery(kind, rng, signed, replays, sysid)
        sock.sendto(bytes(frame), plant)
        sent[kind] += 1
        if (i + 1) % batch == 0:
            # pace the flood: the plant reads the GCS socket between steps
            target = t0 + (i + 1) / args.count * args.seconds
            time.sleep(max(0.0, target - time.time()))
    flood_s = time.time() - t0
    time.sleep(0.5)
    after = read_all()
    c.check(after == before, f"signed reads after {args.count} forgeries: {after} (unchanged)")
    figures = {"sent": args.count, "flood_s": f"{flood_s:.2f}", "legit": legit}
    figures.update({f"sent_{k}": v for k, v in sent.items()})
    return c.result(figures)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("sign")
    s.add_argument("--key", required=True)
    s.add_argument("--timestamp", type=int, required=True)
    s.add_argument("--link-id", type=int, default=0)
    for name in ("params", "verify", "fuzz"):
        p = sub.add_parser(name)
        p.add_argument("--port", type=int, required=True)
        p.add_argument("--key", required=True)
        p.add_argument("--timeout", type=float, default=20.0, help="wall seconds per exchange")
        if name == "params":
            p.add_argument("--wrong-key", required=True)
            p.add_argument("--refused-wait", type=float, default=1.5,
                           help="wall seconds a refused request waits for no answer")
        if name in ("verify", "fuzz"):
            p.add_argument("--count", type=int, default=1000)
        if name == "fuzz":
            p.add_argument("--seconds", type=float, default=20.0, help="wall seconds of the flood")
            p.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    return {"sign": cmd_sign, "params": cmd_params, "verify": cmd_verify, "fuzz": cmd_fuzz}[args.mode](args)


if __name__ == "__main__":
    sys.exit(main())
