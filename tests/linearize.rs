//! The linear model of `sixdof linearize` (src/sim/linearize.rs) against the nonlinear model
//! it comes from: its columns at two step sizes, a small perturbation flown by the world
//! against the linear prediction, and its eigenvalues against the modes `sixdof trim`
//! prints (src/sim/modes.rs, themselves tested against the sources in tests/vehicles.rs).

use nalgebra::{Complex, DMatrix, DVector};
use sixdof::dynamics::RigidBodyState;
use sixdof::frames::{Vec3, quat_from_euler};
use sixdof::sim::World;
use sixdof::sim::linearize::{
    ModeKind, STATE_NAMES, STATE_STEPS, STATES, linearize, roots, state_matrix_with_steps,
};
use sixdof::sim::modes::modes;
use sixdof::sim::trim::{Trim, TrimRequest, trim, world_over};

/// The fixed wings at the conditions of tests/vehicles.rs `linear_modes_match_the_sources`.
const CASES: [(&str, f64, f64); 4] = [
    ("plane", 17.0, 100.0),
    ("aerosonde", 25.0, 100.0),
    ("bizjet", 102.0, 3050.0),
    ("cessna172", 55.0, 100.0),
];

fn trimmed(airframe: &str, airspeed: f64, alt_m: f64) -> (World, Trim) {
    let world = world_over(airframe, alt_m, 0.0).unwrap_or_else(|e| panic!("{e}"));
    let t = trim(
        &world,
        &TrimRequest {
            airspeed_mps: Some(airspeed),
            climb_rad: 0.0,
            turn_rate_rps: 0.0,
            heading_rad: 0.0,
        },
    );
    assert!(t.converged, "{airframe} trims");
    (world, t)
}

/// Central differences at the documented steps and at a tenth of them agree: every entry of
/// A within 1e-5 of the largest entry of its column (measured: at most 3e-7; the truncation
/// error falls 100-fold with the step, so the difference is the error of the larger step).
#[test]
fn state_matrix_columns_agree_at_two_step_sizes() {
    for (airframe, v, alt) in CASES {
        let (w, t) = trimmed(airframe, v, alt);
        let a1 = state_matrix_with_steps(&w, &t, &STATE_STEPS);
        let a2 = state_matrix_with_steps(&w, &t, &STATE_STEPS.map(|h| h / 10.0));
        let mut worst: (f64, usize, usize) = (0.0, 0, 0);
        for j in 0..STATES {
            let scale = (0..STATES).map(|i| a1[(i, j)].abs()).fold(0.0, f64::max);
            for i in 0..STATES {
                let d = (a1[(i, j)] - a2[(i, j)]).abs() / scale.max(1e-12);
                if scale > 0.0 && d > worst.0 {
                    worst = (d, i, j);
                }
            }
        }
        eprintln!(
            "{airframe}: worst relative difference {:.2e} at d({})/d({})",
            worst.0, STATE_NAMES[worst.1], STATE_NAMES[worst.2]
        );
        assert!(worst.0 < 1e-5, "{airframe}: {worst:?}");
    }
}

/// The 12 linear states of the world now: body velocity, NED position (the flat Earth's
/// frame E), Earth-relative body rates, Euler angles.
fn linear_state(w: &World) -> DVector<f64> {
    let s = w.state();
    let a = w.aux();
    let (n, r, e) = (s.position_e, a.omega_earth_b, a.euler);
    DVector::from_vec(vec![
        s.velocity_b.x,
        s.velocity_b.y,
        s.velocity_b.z,
        n.x,
        n.y,
        n.z,
        r.x,
        r.y,
        r.z,
        e.phi_rad,
        e.theta_rad,
        e.psi_rad,
    ])
}

/// RK4 of x' = A x + b over `steps` of `dt`, the state at every step.
fn linear_response(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    x0: &DVector<f64>,
    dt: f64,
    steps: usize,
) -> Vec<DVector<f64>> {
    let f = |x: &DVector<f64>| a * x + b;
    let mut x = x0.clone();
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&(&x + &k1 * (dt / 2.0)));
        let k3 = f(&(&x + &k2 * (dt / 2.0)));
        let k4 = f(&(&x + &k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        out.push(x.clone());
    }
    out
}

/// Fly `w` for 3 s from the trim plus `dx` with the trim's commands plus `du` on B's column
/// `col`, and return, per state, the largest linear deviation from trim and the largest
/// difference between the world's deviation and the linear prediction (RK4 of
/// x' = A x + B du at the world's step).
fn flown_against_linear(
    w: &mut World,
    t: &Trim,
    lin: &sixdof::sim::linearize::Linear,
    dx: [f64; STATES],
    col: usize,
    du: f64,
) -> ([f64; STATES], [f64; STATES]) {
    let dt = w.dt_s();
    let steps = (3.0 / dt) as usize;
    let x = RigidBodyState {
        position_e: t.state.position_e + Vec3::new(dx[3], dx[4], dx[5]),
        velocity_b: t.state.velocity_b + Vec3::new(dx[0], dx[1], dx[2]),
        attitude: quat_from_euler(t.phi_rad + dx[9], t.theta_rad + dx[10], t.psi_rad + dx[11]),
        omega_b: t.state.omega_b + Vec3::new(dx[6], dx[7], dx[8]),
    };
    let mut cmd = t.channels;
    cmd[lin.channels[col]] += du;
    let x_trim = {
        let mut w0 = w.clone();
        w0.set_initial_state(t.state);
        w0.settle_effectors(&t.channels, true);
        linear_state(&w0)
    };
    w.set_initial_state(x);
    w.settle_effectors(&cmd, true);
    let b = lin.b.column(col) * du;
    let predicted = linear_response(&lin.a, &b, &DVector::from_row_slice(&dx), dt, steps);
    let mut worst = [0.0f64; STATES];
    let mut largest = [0.0f64; STATES];
    for p in &predicted {
        w.step(&cmd, true);
        let got = linear_state(w) - &x_trim;
        for i in 0..STATES {
            worst[i] = worst[i].max((got[i] - p[i]).abs());
            largest[i] = largest[i].max(p[i].abs());
        }
    }
    (largest, worst)
}

/// The business jet (no engine or servo lag: the world's effectors are the linear model's
/// steady ones) flown by the world for 3 s from its trim, first with a perturbation of every
/// dynamic state (1 m/s, 0.5 m/s, 0.5 m/s, 2 m of height, 0.01 rad/s, 0.01 and 0.005 rad),
/// then with a step of 0.01 of the stabilator command, against the linear prediction through
/// A and B. What is left is second order: halving the input divides each state's difference
/// by 3 or more (exactly 4 for a pure second-order remainder; measured 3.9-4.0), and at half
/// amplitude every state is within 2 % of its largest deviation (measured: at most 1.4 %, v).
/// The stabilator moves no lateral state (below 1e-9).
#[test]
fn the_linear_model_predicts_a_small_perturbation_and_a_control_step() {
    let (mut w, t) = trimmed("bizjet", 102.0, 3050.0);
    let lin = linearize(&w, &t);
    let stab = lin
        .channels
        .iter()
        .position(|&ch| w.vehicle().channel_label(ch) == "stabilator")
        .expect("B has the stabilator");
    let dx = [
        1.0, 0.5, 0.5, 0.0, 0.0, -2.0, 0.01, 0.01, 0.01, 0.01, 0.005, 0.0,
    ];
    // (name, dx, du, states compared, states that must not move); north and east are
    // integrals of the velocity, compared through it
    let compared = vec![0, 1, 2, 5, 6, 7, 8, 9, 10, 11];
    type Case = (&'static str, [f64; STATES], f64, Vec<usize>, Vec<usize>);
    let cases: [Case; 2] = [
        ("perturbation", dx, 0.0, compared, vec![]),
        (
            "stabilator step",
            [0.0; STATES],
            0.01,
            vec![0, 2, 5, 7, 10],
            vec![1, 4, 6, 8, 9, 11],
        ),
    ];
    for (name, dx, du, states, unmoved) in cases {
        let (_, full) = flown_against_linear(&mut w, &t, &lin, dx, stab, du);
        let (largest, half) =
            flown_against_linear(&mut w, &t, &lin, dx.map(|v| v / 2.0), stab, du / 2.0);
        for i in 0..STATES {
            if unmoved.contains(&i) {
                assert!(
                    largest[i] < 1e-9 && half[i] < 1e-9,
                    "{name}: {} moves",
                    STATE_NAMES[i]
                );
                continue;
            }
            if !states.contains(&i) {
                continue;
            }
            let rel = half[i] / largest[i];
            eprintln!(
                "{name}: {}: largest deviation {:.3e}, difference {:.3e} ({:.2} %), falls {:.2}-fold at half input",
                STATE_NAMES[i],
                largest[i],
                half[i],
                100.0 * rel,
                full[i] / half[i]
            );
            assert!(
                rel < 0.02,
                "{name}: {} off by {:.2} %",
                STATE_NAMES[i],
                100.0 * rel
            );
            assert!(
                full[i] / half[i] > 3.0,
                "{name}: {} not second order",
                STATE_NAMES[i]
            );
        }
    }
}

fn find(roots: &[sixdof::sim::linearize::Root], kind: ModeKind) -> Vec<Complex<f64>> {
    roots
        .iter()
        .filter(|r| r.kind == kind)
        .map(|r| r.eigenvalue)
        .collect()
}

/// Every eigenvalue of the whole A is named, and the named ones equal the modes `sixdof trim`
/// prints (src/sim/modes.rs: the longitudinal set u, w, q, theta and the lateral set v, p,
/// r, phi of the same A, without the couplings between them or with the height). Short
/// period, Dutch roll and roll: omega_n within 1 %, zeta within 0.01 (measured: 0.2 %,
/// 0.004). Phugoid: omega_n within 3 %, zeta within 0.01: the height couples into it, most
/// for the jet, whose thrust lapses with density (measured 2.6 %, 0.0045). Spiral: within
/// 5 % but for the Ultra Stick, whose propeller's gyroscopic coupling of pitch and yaw (A's
/// d(q')/d(r) = -1.23 1/s) moves its slow spiral root from -0.0187 1/s to -0.0064 1/s; for it
/// only the sign (stable) is asked. Three neutral roots (north, east, heading) are exactly 0
/// and one height root is real and slow (|lambda| < 0.01 1/s).
#[test]
fn eigenvalues_of_a_equal_the_printed_modes() {
    for (airframe, v, alt) in CASES {
        let (w, t) = trimmed(airframe, v, alt);
        let lin = linearize(&w, &t);
        let r = roots(&lin.a, false);
        let m = modes(&w, &t);
        assert_eq!(r.len(), STATES);
        assert!(
            r.iter().all(|x| x.kind != ModeKind::Unclassified),
            "{airframe}: {r:?}"
        );
        let neutral = find(&r, ModeKind::Neutral);
        assert!(
            neutral.len() == 3 && neutral.iter().all(|l| l.norm() == 0.0),
            "{airframe}"
        );
        let height = find(&r, ModeKind::Height);
        assert!(
            height.len() == 1 && height[0].im == 0.0 && height[0].re.abs() < 0.01,
            "{airframe}: height {height:?}"
        );
        let osc = |kind: ModeKind, printed: Option<sixdof::sim::modes::Oscillation>, tol_w: f64| {
            let p = printed.unwrap_or_else(|| panic!("{airframe}: printed {kind:?}"));
            let l = find(&r, kind);
            assert_eq!(l.len(), 2, "{airframe}: {kind:?} is a pair");
            let (wn, zeta) = (l[0].norm(), -l[0].re / l[0].norm());
            eprintln!(
                "{airframe} {}: A {wn:.5} rad/s, zeta {zeta:.5}; printed {:.5}, {:.5}",
                kind.name(),
                p.omega_n_rps,
                p.zeta
            );
            assert!(
                (wn / p.omega_n_rps - 1.0).abs() < tol_w,
                "{airframe} {kind:?} omega_n"
            );
            assert!((zeta - p.zeta).abs() < 0.01, "{airframe} {kind:?} zeta");
        };
        osc(ModeKind::ShortPeriod, m.short_period, 0.01);
        osc(ModeKind::Phugoid, m.phugoid, 0.03);
        osc(ModeKind::DutchRoll, m.dutch_roll, 0.01);
        let real = |kind: ModeKind, printed: Option<f64>, tol: Option<f64>| {
            let p = printed.unwrap_or_else(|| panic!("{airframe}: printed {kind:?}"));
            let l = find(&r, kind);
            assert_eq!(l.len(), 1, "{airframe}: one {kind:?} root");
            eprintln!(
                "{airframe} {}: A {:.5} 1/s; printed {p:.5}",
                kind.name(),
                l[0].re
            );
            match tol {
                Some(tol) => assert!((l[0].re / p - 1.0).abs() < tol, "{airframe} {kind:?}"),
                None => assert!(l[0].re.signum() == p.signum(), "{airframe} {kind:?} sign"),
            }
        };
        real(ModeKind::Roll, m.roll, Some(0.01));
        real(
            ModeKind::Spiral,
            m.spiral,
            (airframe != "plane").then_some(0.05),
        );
    }
}

/// Stengel's FLIGHT (2015 release, `AeroModelMach.m` business jet, run in Octave with tight
/// trim tolerances) at TAS 98.5070654 m/s, 3052 m (Mach 0.3 in FLIGHT's atmosphere), its
/// flat Earth with g0: trim alpha 3.98229 deg, stabilator -2.13976 deg (trailing edge up),
/// throttle 0.187928; the eigenvalues of its 12-state A. `sixdof linearize bizjet` on the
/// same flat Earth with constant gravity (`--gravity constant`) gives every eigenvalue within
/// 1 % in real and imaginary part (the height root 5 %: FLIGHT's tabulated density falls
/// 1.6 % faster with height at 3 km than US-1976's), the trim alpha within 0.01 deg
/// (FLIGHT's tabulated density is 0.24 % below US-1976's there, which alone lifts its alpha
/// by about 0.01 deg) and three roots exactly zero. Measured: at most 0.29 % (spiral), the
/// height root 1.6 %, alpha 0.0083 deg.
#[test]
fn the_bizjet_linearizes_as_stengels_flight() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "linearize",
            "bizjet",
            "--altitude",
            "3052",
            "--airspeed",
            "98.5070654",
            "--gravity",
            "constant",
        ])
        .output()
        .expect("runs sixdof");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let trim = &doc["trim"];
    let alpha = trim["alpha_deg"].as_f64().expect("alpha");
    eprintln!("bizjet trim alpha {alpha:.5} deg (FLIGHT 3.98229)");
    assert!((alpha - 3.98229).abs() < 0.01, "alpha {alpha}");
    let command = |label: &str| {
        trim["channels"]
            .as_array()
            .expect("channels")
            .iter()
            .find(|c| c["label"] == label)
            .and_then(|c| c["command"].as_f64())
            .expect("the channel")
    };
    // the stabilator channel is reversed, +-10 deg: +1 = 10 deg trailing edge up
    let (stab_deg, throttle) = (-10.0 * command("stabilator"), command("engines throttle"));
    eprintln!(
        "bizjet stabilator {stab_deg:.5} deg (FLIGHT -2.13976), throttle {throttle:.6} (0.187928)"
    );
    assert!((stab_deg / -2.13976 - 1.0).abs() < 0.01, "{stab_deg}");
    assert!((throttle / 0.187928 - 1.0).abs() < 0.01, "{throttle}");
    let modes = doc["modes"].as_array().expect("modes");
    let roots = |name: &str| -> Vec<(f64, f64)> {
        modes
            .iter()
            .filter(|m| m["mode"] == name)
            .map(|m| (m["real"].as_f64().unwrap(), m["imag"].as_f64().unwrap()))
            .collect()
    };
    let flight: [(&str, f64, f64, f64); 6] = [
        ("short period", -1.23108, 2.71131, 0.01),
        ("dutch roll", -0.114927, 1.34592, 0.01),
        ("roll", -1.15878, 0.0, 0.01),
        ("phugoid", -0.00689465, 0.133003, 0.01),
        ("spiral", 0.0104365, 0.0, 0.01),
        ("height", -0.000648705, 0.0, 0.05),
    ];
    for (name, re, im, tol) in flight {
        let found = roots(name);
        assert_eq!(
            found.len(),
            if im > 0.0 { 2 } else { 1 },
            "{name}: {found:?}"
        );
        let (r, i) = found
            .iter()
            .copied()
            .find(|&(_, i)| i >= 0.0)
            .expect("the upper root");
        let (dr, di) = (
            (r / re - 1.0).abs(),
            if im > 0.0 {
                (i / im - 1.0).abs()
            } else {
                i.abs()
            },
        );
        eprintln!(
            "bizjet {name}: {r:.6} {i:+.6}i against FLIGHT {re} {im:+}i: {:.2} %, {:.2} %",
            100.0 * dr,
            100.0 * di
        );
        assert!(dr < tol && di < tol, "{name}: {r} {i} against {re} {im}");
    }
    let zeros = roots("neutral");
    assert_eq!(zeros.len(), 3, "{zeros:?}");
    assert!(
        zeros.iter().all(|&(r, i)| r == 0.0 && i == 0.0),
        "{zeros:?}"
    );
}
