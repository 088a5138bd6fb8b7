#!/usr/bin/env python3
"""Stability derivatives of a lift-drag segment model (Gazebo's LiftDragPlugin), for the
`[aero]` table of an airframe file.

PX4's Gazebo-classic VTOLs (PX4-SITL_gazebo-classic models/standard_vtol and
models/tiltrotor, @807b67bb) are flown by four `libLiftDragPlugin.so` segments: a left and
a right wing half, an elevator and a rudder, each a flat lifting surface at its centre of
pressure `cp` with a lift slope, a drag slope and a stall break (src/liftdrag_plugin/
liftdrag_plugin.cpp, LiftDragPlugin::OnUpdate). This script evaluates that segment model
(re-derived here from the plugin's documented equations) at one flight condition and
differentiates it, so that sixdof's stability-derivative model reproduces it:

* the static curves CL(alpha), CD(alpha), Cm(alpha) at zero rates and deflections, as
  alpha tables (`cl0`, `cd0`, `cm0`, every breakpoint of the segments' stall breaks kept);
* CY, Croll, Cn per radian of sideslip, per unit of the nondimensional rates p b/2V,
  q c/2V, r b/2V, and per radian of the equivalent aileron and elevator, by central
  differences at the given airspeed and angle of attack.

Per segment (FLU body axes, as the plugin): the velocity of the cp through the air
v = v_cg + omega x cp; the lift-drag plane is spanned by `forward` and `upward`, its normal
`span = forward x upward`; sweep = asin(span . v/|v|); the flow angle in the plane
alpha = a0 +- angle(lift direction, upward); q = rho |v_plane|^2 / 2;
cl = cla alpha cos(sweep) below the stall angle and
(cla alpha_stall + cla_stall (alpha - alpha_stall)) cos(sweep) beyond it (kept >= 0),
mirrored for negative alpha; cl += rad_to_cl * (control joint angle); cd = |cda alpha cos(sweep)|
likewise with cda_stall; lift along span x v_plane, drag along -v_plane; no force when the
flow comes from behind (forward . v <= 0). Moments about the CG: cp x F (cma = 0 here).

Usage: tools/liftdrag_derivatives.py standard_vtol [--airspeed 18] [--alpha-deg 0]
    [--reference-csv FILE]
Prints the `[aero]` keys (TOML); --reference-csv also writes the segment model's body force
and moment about the CG at a set of flight conditions around the given one (airspeed,
alpha, beta, body rates, equivalent aileron and elevator), the reference tests/vtol.rs holds
the derived model to.
"""

import argparse
import math

import numpy as np

# The four segments of models/standard_vtol/standard_vtol.sdf.jinja @807b67bb (the same in
# models/tiltrotor/tiltrotor.sdf.jinja): cp in FLU metres from base_link, area m^2.
WING = dict(a0=0.05984281113, cla=4.752798721, cda=0.6417112299, alpha_stall=0.3391428111,
            cla_stall=-3.85, cda_stall=-0.9233984055)
SEGMENTS = {
    "standard_vtol": [
        dict(WING, name="left_wing", cp=(-0.05, 0.3, 0.05), area=0.5, forward=(1, 0, 0),
             upward=(0, 0, 1), control="left_elevon", rad_to_cl=-1.0),
        dict(WING, name="right_wing", cp=(-0.05, -0.3, 0.05), area=0.5, forward=(1, 0, 0),
             upward=(0, 0, 1), control="right_elevon", rad_to_cl=-1.0),
        dict(WING, name="elevator", a0=-0.2, cp=(-0.5, 0.0, 0.0), area=0.01,
             forward=(1, 0, 0), upward=(0, 0, 1), control="elevator", rad_to_cl=-12.0),
        dict(WING, name="rudder", a0=0.0, cp=(-0.5, 0.0, 0.05), area=0.02,
             forward=(1, 0, 0), upward=(0, 1, 0), control=None, rad_to_cl=0.0),
    ],
}


def unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def segment_wrench(seg, v_cg, omega, rho, joints):
    """Force and moment about the CG (FLU) of one segment."""
    cp = np.array(seg["cp"], float)
    vel = v_cg + np.cross(omega, cp)
    zero = (np.zeros(3), np.zeros(3))
    if np.linalg.norm(vel) <= 0.01:
        return zero
    fwd = np.array(seg["forward"], float)
    up = np.array(seg["upward"], float)
    if fwd.dot(vel) <= 0.0:
        return zero
    vel_i = unit(vel)
    span = unit(np.cross(fwd, up))
    sweep = math.asin(max(-1.0, min(1.0, span.dot(vel_i))))
    cos_sweep = math.sqrt(1.0 - math.sin(sweep) ** 2)
    v_plane = vel - vel.dot(span) * span
    drag_dir = unit(-v_plane)
    lift_dir = unit(np.cross(span, v_plane))
    cos_alpha = max(-1.0, min(1.0, lift_dir.dot(up)))
    a = seg["a0"] + math.acos(cos_alpha) if lift_dir.dot(fwd) >= 0 else seg["a0"] - math.acos(cos_alpha)
    while abs(a) > 0.5 * math.pi:
        a = a - math.pi if a > 0 else a + math.pi
    q = 0.5 * rho * v_plane.dot(v_plane)
    s = seg["alpha_stall"]

    def curve(slope, slope_stall, clip):
        if a > s:
            c = (slope * s + slope_stall * (a - s)) * cos_sweep
            return max(0.0, c) if clip else c
        if a < -s:
            c = (-slope * s + slope_stall * (a + s)) * cos_sweep
            return min(0.0, c) if clip else c
        return slope * a * cos_sweep

    cl = curve(seg["cla"], seg["cla_stall"], True)
    if seg["control"]:
        cl += seg["rad_to_cl"] * joints.get(seg["control"], 0.0)
    cd = abs(curve(seg["cda"], seg["cda_stall"], False))
    force = (cl * lift_dir + cd * drag_dir) * q * seg["area"]
    return force, np.cross(cp, force)


def frd(v):
    return np.array([v[0], -v[1], -v[2]])


def wrench_frd(segs, v_air_frd, omega_frd, rho, joints, cg_flu):
    """Total force and moment about the CG, FRD, of the segments (cp measured from base_link,
    the CG at cg_flu from base_link)."""
    f = np.zeros(3)
    m = np.zeros(3)
    v = frd(v_air_frd)
    w = frd(omega_frd)
    for seg in segs:
        seg = dict(seg, cp=tuple(np.array(seg["cp"]) - cg_flu))
        fs, ms = segment_wrench(seg, v, w, rho, joints)
        f += fs
        m += ms
    return frd(f), frd(m)


def coefficients(f, m, alpha, beta, qbar, S, b, c):
    """CL, CD, CY (wind axes) and Croll, Cm, Cn (body axes) from body force and moment."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    x_w = np.array([ca * cb, sb, sa * cb])
    y_w = np.array([-ca * sb, cb, -sa * sb])
    z_s = np.array([-sa, 0.0, ca])
    return (-f.dot(z_s) / (qbar * S), -f.dot(x_w) / (qbar * S), f.dot(y_w) / (qbar * S),
            m[0] / (qbar * S * b), m[1] / (qbar * S * c), m[2] / (qbar * S * b))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", choices=sorted(SEGMENTS))
    ap.add_argument("--airspeed", type=float, default=18.0)
    ap.add_argument("--alpha-deg", type=float, default=0.0)
    ap.add_argument("--rho", type=float, default=1.2041, help="kg/m^3 (the plugin's air_density)")
    ap.add_argument("--cg-flu", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                    help="CG from base_link, FLU, m")
    ap.add_argument("--s-ref", type=float, default=1.0)
    ap.add_argument("--b-ref", type=float, default=2.144)
    ap.add_argument("--reference-csv", help="also write reference forces and moments here")
    args = ap.parse_args()
    segs = SEGMENTS[args.model]
    S, b = args.s_ref, args.b_ref
    c = S / b
    V, rho = args.airspeed, args.rho
    qbar = 0.5 * rho * V * V
    cg = np.array(args.cg_flu)

    def coeffs(alpha, beta=0.0, p=0.0, q=0.0, r=0.0, joints=None):
        v = V * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                          math.sin(alpha) * math.cos(beta)])
        f, m = wrench_frd(segs, v, np.array([p, q, r]), rho, joints or {}, cg)
        return np.array(coefficients(f, m, alpha, beta, qbar, S, b, c))

    a0 = math.radians(args.alpha_deg)
    h = 1e-4
    d = lambda fn: (fn(h) - fn(-h)) / (2 * h)
    d_beta = d(lambda e: coeffs(a0, beta=e))
    d_p = d(lambda e: coeffs(a0, p=e * 2 * V / b))
    d_q = d(lambda e: coeffs(a0, q=e * 2 * V / c))
    d_r = d(lambda e: coeffs(a0, r=e * 2 * V / b))
    # equivalent deflections, trailing edge down positive (a joint's positive angle lowers
    # cl: trailing edge up): aileron = (d_right - d_left)/2, elevator = the tail's own
    d_ail = d(lambda e: coeffs(a0, joints={"right_elevon": -e, "left_elevon": e}))
    d_elev = d(lambda e: coeffs(a0, joints={"elevator": -e}))

    # static curves: every degree to +-30, then coarser, with the stall breaks of each
    # segment (alpha_seg = alpha + a0 = +-alpha_stall) as breakpoints
    grid = set(range(-30, 31)) | {-90, -75, -60, -45, 45, 60, 75, 90}
    for seg in segs:
        if seg["upward"] == (0, 0, 1):
            for sgn in (1, -1):
                grid.add(round(math.degrees(sgn * seg["alpha_stall"] - seg["a0"]), 4))
    grid = sorted(x for x in grid if -90 <= x <= 90)
    # lift and drag along the wind axes at alpha; moments about the CG
    rows = [coeffs(math.radians(x)) for x in grid]
    fmt = lambda xs: "[" + ", ".join(f"{x:.6g}" for x in xs) + "]"
    print(f"# {args.model}: segment model at V = {V} m/s, alpha = {args.alpha_deg} deg, "
          f"rho = {rho}, S = {S} m^2, b = {b} m, cbar = {c:.6f} m, CG from base_link (FLU) {list(cg)}")
    print(f"cl0 = {{ alpha_deg = {fmt(grid)}, value = {fmt([r[0] for r in rows])} }}")
    print(f"cd0 = {{ alpha_deg = {fmt(grid)}, value = {fmt([r[1] for r in rows])} }}")
    print(f"cm0 = {{ alpha_deg = {fmt(grid)}, value = {fmt([r[4] for r in rows])} }}")
    if args.reference_csv:
        write_reference(args.reference_csv, segs, rho, cg, V, a0)
    names = ["cl", "cd", "cy", "croll", "cm", "cn"]
    for label, dv, keep in (("beta", d_beta, (2, 3, 5)), ("p", d_p, (2, 3, 5)),
                            ("q", d_q, (0, 4)), ("r", d_r, (2, 3, 5)),
                            ("aileron", d_ail, (2, 3, 5)), ("elevator", d_elev, (0, 1, 4))):
        for i in keep:
            print(f"{names[i]}_{label} = {dv[i]:.6g}")


def write_reference(path, segs, rho, cg, V, alpha0):
    """Body force (N) and moment (N m) about the CG, FRD, of the segment model at a grid
    of conditions around (V, alpha0): one variable at a time and a few together."""
    import csv as _csv
    rows = []
    base = dict(v=V, alpha_deg=math.degrees(alpha0), beta_deg=0.0, p=0.0, q=0.0, r=0.0,
                aileron_rad=0.0, elevator_rad=0.0)
    cases = [{}]
    for a in (-6, -3, 3, 6, 10):
        cases.append({"alpha_deg": a})
    for b in (-5, -2, 2, 5):
        cases.append({"beta_deg": b})
    for k, vals in (("p", (-0.5, 0.5)), ("q", (-0.3, 0.3)), ("r", (-0.3, 0.3)),
                    ("aileron_rad", (-0.1, 0.1)), ("elevator_rad", (-0.3, -0.1, 0.1))):
        for x in vals:
            cases.append({k: x})
    cases += [{"v": 10.0}, {"v": 22.0}, {"alpha_deg": 5, "q": 0.2, "elevator_rad": -0.2},
              {"beta_deg": 3, "p": 0.3, "r": -0.2, "aileron_rad": 0.05}]
    for c in cases:
        d = dict(base, **c)
        a, b = math.radians(d["alpha_deg"]), math.radians(d["beta_deg"])
        v = d["v"] * np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
        # equivalent deflections, trailing edge down: the joints' positive angle is up
        joints = {"right_elevon": -d["aileron_rad"], "left_elevon": d["aileron_rad"],
                  "elevator": -d["elevator_rad"]}
        f, m = wrench_frd(segs, v, np.array([d["p"], d["q"], d["r"]]), rho, joints, cg)
        rows.append([d[k] for k in base] + list(f) + list(m))
    with open(path, "w", newline="") as fh:
        w = _csv.writer(fh)
        w.writerow(["v_mps", "alpha_deg", "beta_deg", "p_rps", "q_rps", "r_rps",
                    "aileron_rad", "elevator_rad", "fx_n", "fy_n", "fz_n", "mx_nm", "my_nm",
                    "mz_nm"])
        for r in rows:
            w.writerow([repr(float(x)) for x in r])


if __name__ == "__main__":
    main()
