//! The vehicles as whole aircraft: trim, hover, dynamic modes against their sources, the
//! response to an elevator doublet, flight past the stall, rest on the ground, and crashes.

use sixdof::frames::Vec3;
use sixdof::sim::modes::{Oscillation, modes};
use sixdof::sim::trim::{Trim, TrimRequest, trim, world_over};
use sixdof::sim::{CHANNELS, Scenario, Stop, World};
use std::path::Path;

fn level(airspeed: Option<f64>) -> TrimRequest {
    TrimRequest::level(airspeed)
}

/// A world trimmed for level flight (or hover) at `alt_m` over a sea-level home, started
/// in that condition.
fn trimmed(airframe: &str, airspeed: Option<f64>, alt_m: f64) -> (World, Trim) {
    let mut world = world_over(airframe, alt_m, 0.0).unwrap_or_else(|e| panic!("{e}"));
    let t = trim(&world, &level(airspeed));
    assert!(t.converged, "{airframe} trims (residual {:e})", t.residual);
    world.set_initial_state(t.state);
    world.settle_effectors(&t.channels, true);
    (world, t)
}

/// Vertical acceleration of the CG, NED down positive, m/s^2.
fn vertical_acceleration(w: &World) -> f64 {
    let a = w.aux();
    (a.attitude_ned * a.specific_force_b).z
        + w.environment().earth.gravity_e(&w.state().position_e).z
}

/// quadx at the hover command `sixdof trim` finds: the vertical acceleration stays within
/// 0.05 m/s^2 of zero for 10 s (the test's bound; measured ~1e-9, round-off).
#[test]
fn quadx_holds_its_height_at_the_trimmed_hover_command() {
    let (mut w, t) = trimmed("quadx", None, 100.0);
    assert!(t.hover);
    let mut worst: f64 = 0.0;
    for _ in 0..2500 {
        w.step(&t.channels, true);
        worst = worst.max(vertical_acceleration(&w).abs());
    }
    assert!(worst < 0.05, "vertical acceleration up to {worst} m/s^2");
    assert!((w.aux().geodetic.alt_m - 100.0).abs() < 0.01, "height held");
}

/// The classic modes of the shipped fixed wings, from the linearised full model at the
/// reference's condition, against the reference figures of docs/linear-modes.md (each
/// figure, where it comes from, and why ours may differ).
///
/// Tolerances: natural frequencies within 10 % and damping ratios within 10 % relative, and
/// every damping ratio positive (every reference mode is stable; a sign change is an unstable
/// mode whatever its size). The references hold the propeller quasi-static and leave out
/// details such as the aero-centre offset; measured, our frequencies sit within 4.1 % and our
/// damping ratios within 5.3 % of them, so 10 % leaves a margin of about 2 while a phugoid
/// or Dutch roll damping off by a tenth (0.006-0.009 on the bizjet's 0.056-0.085) fails. One
/// exception, documented there as an open discrepancy: the Aerosonde's phugoid damping is
/// 27 % above its reference, held to 35 %.
#[test]
fn linear_modes_match_the_sources() {
    /// omega_n (rad/s), zeta, and the relative tolerance on zeta.
    type Mode = (f64, f64, f64);
    const ZETA_TOL: f64 = 0.10;
    struct Case {
        airframe: &'static str,
        airspeed: f64,
        alt_m: f64,
        short_period: Mode,
        phugoid: Mode,
        dutch_roll: Mode,
    }
    let cases = [
        Case {
            airframe: "plane",
            airspeed: 17.0,
            alt_m: 100.0,
            short_period: (15.1, 0.78, ZETA_TOL),
            phugoid: (0.576, 0.28, ZETA_TOL),
            dutch_roll: (5.54, 0.33, ZETA_TOL),
        },
        Case {
            airframe: "aerosonde",
            airspeed: 25.0,
            alt_m: 100.0,
            short_period: (11.0, 0.44, ZETA_TOL),
            // open discrepancy (docs/linear-modes.md): ours 0.267
            phugoid: (0.50, 0.21, 0.35),
            dutch_roll: (4.8, 0.24, ZETA_TOL),
        },
        Case {
            airframe: "bizjet",
            airspeed: 102.0,
            alt_m: 3050.0,
            short_period: (3.0, 0.41, ZETA_TOL),
            phugoid: (0.13, 0.056, ZETA_TOL),
            dutch_roll: (1.35, 0.085, ZETA_TOL),
        },
        Case {
            airframe: "cessna172",
            airspeed: 55.0,
            alt_m: 100.0,
            short_period: (7.7, 0.64, ZETA_TOL),
            // the reference holds the thrust constant (dT/dV = 0); the propeller at constant
            // throttle has dT/dV = -10.4 N/(m/s), which adds -dT/dV / (2 m omega_n) =
            // 10.4 / (2 x 852.75 kg x 0.218 rad/s) = 0.028 to the phugoid's damping ratio
            // (phugoid approximation 2 zeta omega_n = -X_u, docs/linear-modes.md)
            phugoid: (0.218, 0.083 + 10.4 / (2.0 * 852.75 * 0.218), ZETA_TOL),
            dutch_roll: (2.9, 0.23, ZETA_TOL),
        },
    ];
    let close = |name: &str, got: Option<Oscillation>, want: Mode, who: &str| {
        let got = got.unwrap_or_else(|| panic!("{who}: no {name} mode"));
        let (omega_ref, zeta_ref, zeta_tol) = want;
        let omega_err = got.omega_n_rps / omega_ref - 1.0;
        let zeta_err = got.zeta / zeta_ref - 1.0;
        eprintln!(
            "{who} {name}: omega_n {:.4} ({:+.1} %), zeta {:.4} ({:+.1} %)",
            got.omega_n_rps,
            100.0 * omega_err,
            got.zeta,
            100.0 * zeta_err
        );
        assert!(
            got.zeta > 0.0,
            "{who} {name}: unstable, zeta {:.4}",
            got.zeta
        );
        assert!(
            omega_err.abs() < 0.10,
            "{who} {name}: omega_n {:.3} rad/s, reference {omega_ref:.3} ({:+.1} %, 10 % allowed)",
            got.omega_n_rps,
            100.0 * omega_err
        );
        assert!(
            zeta_err.abs() < zeta_tol,
            "{who} {name}: zeta {:.4}, reference {zeta_ref:.4} ({:+.1} %, {:.0} % allowed)",
            got.zeta,
            100.0 * zeta_err,
            100.0 * zeta_tol
        );
    };
    for c in &cases {
        let (w, t) = trimmed(c.airframe, Some(c.airspeed), c.alt_m);
        let m = modes(&w, &t);
        close("short period", m.short_period, c.short_period, c.airframe);
        close("phugoid", m.phugoid, c.phugoid, c.airframe);
        close("dutch roll", m.dutch_roll, c.dutch_roll, c.airframe);
    }
}

/// Channel of the elevator (a surface that moves only the elevator).
fn elevator_channel(w: &World) -> usize {
    w.vehicle()
        .actuators
        .surfaces()
        .iter()
        .find(|s| s.mix[1] != 0.0 && s.mix[0] == 0.0 && s.mix[2] == 0.0 && s.mix[3] == 0.0)
        .map(|s| s.channel)
        .expect("an elevator")
}

/// An elevator doublet from trim excites a quick, damped short-period response in pitch
/// rate and then the slow phugoid exchange of speed and height, whose period in the
/// nonlinear simulation matches the linear phugoid of the same model within 10 % (the
/// doublet is small, 0.05 of full travel, so the response is nearly linear).
#[test]
fn an_elevator_doublet_shows_the_short_period_and_the_phugoid() {
    for (airframe, airspeed, alt) in [
        ("aerosonde", 25.0, 1000.0),
        ("cessna172", 55.0, 1000.0),
        ("bizjet", 102.0, 3050.0),
    ] {
        let (mut w, t) = trimmed(airframe, Some(airspeed), alt);
        let m = modes(&w, &t);
        let phugoid = m.phugoid.expect("phugoid");
        let ch = elevator_channel(&w);
        let dt = w.dt_s();
        let duration = 4.0 * phugoid.period_s() + 5.0;
        let mut peak_q_early: f64 = 0.0;
        let mut peak_q_late: f64 = 0.0;
        let mut crossings = Vec::new();
        let mut prev = 0.0;
        for i in 0..(duration / dt) as usize {
            let time = i as f64 * dt;
            let mut cmd = t.channels;
            if time < 0.5 {
                cmd[ch] += 0.05;
            } else if time < 1.0 {
                cmd[ch] -= 0.05;
            }
            w.step(&cmd, true);
            assert!(w.stop().is_none(), "{airframe} flies on");
            let q = w.aux().omega_earth_b.y.abs();
            if time < 2.0 {
                peak_q_early = peak_q_early.max(q);
            } else if time > 3.0 && time < 5.0 {
                peak_q_late = peak_q_late.max(q);
            }
            let dv = w.aux().aero.tas_mps - airspeed;
            if time > 5.0 && prev < 0.0 && dv >= 0.0 {
                crossings.push(time);
            }
            prev = dv;
        }
        assert!(
            peak_q_early > 0.0 && peak_q_late < 0.5 * peak_q_early,
            "{airframe}: short period decays"
        );
        assert!(
            crossings.len() >= 2,
            "{airframe}: the airspeed oscillates ({crossings:?})"
        );
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        assert!(
            (period / phugoid.period_s() - 1.0).abs() < 0.10,
            "{airframe}: simulated phugoid period {period:.2} s, linear {:.2} s",
            phugoid.period_s()
        );
    }
}

/// Every fixed wing thrown to an angle of attack of 45 deg (beyond every shipped stall
/// angle, the highest being the Aerosonde's 27 deg) at its trim speed, then held with full
/// nose-up elevator at idle for 20 s: nothing becomes NaN and the simulation goes on.
#[test]
fn flight_past_the_stall_stays_finite() {
    for (airframe, airspeed) in [
        ("plane", 17.0),
        ("aerosonde", 25.0),
        ("cessna172", 55.0),
        ("bizjet", 102.0),
    ] {
        let (mut w, t) = trimmed(airframe, Some(airspeed), 2000.0);
        let mut x = *w.state();
        let a = 45f64.to_radians();
        x.velocity_b = Vec3::new(a.cos(), 0.0, a.sin()) * airspeed;
        w.set_initial_state(x);
        let ch = elevator_channel(&w);
        let mut cmd = t.channels;
        cmd[ch] = 1.0; // nose up on every shipped airframe (their channel docs)
        for (c, v) in cmd.iter_mut().enumerate() {
            if w.vehicle().propulsors.iter().any(|p| p.channel == c) {
                *v = 0.0;
            }
        }
        let mut max_alpha: f64 = 0.0;
        for _ in 0..(20.0 / w.dt_s()) as usize {
            w.step(&cmd, true);
            let a = w.aux();
            assert!(
                w.state().is_finite()
                    && a.aero.alpha_rad.is_finite()
                    && a.specific_force_b.iter().all(|v| v.is_finite())
            );
            max_alpha = max_alpha.max(a.aero.alpha_rad);
        }
        assert!(w.stop().is_none(), "{airframe}: {:?}", w.stop());
        assert!(
            max_alpha > 40f64.to_radians(),
            "{airframe} flew past the stall: max alpha {:.1} deg",
            max_alpha.to_degrees()
        );
    }
}

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml("<test>", text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"))
}

/// 60 s at rest on the ground at home, disarmed: position drift < 1 mm, attitude drift
/// < 0.01 deg (the bounds of the rest tests in tests/ground_rest.rs), and the true specific force
/// steady to 0.001 m/s^2, a tenth of the IMU's per-sample noise (0.01 m/s^2:
/// 6.37e-4 m/s^2/sqrt(Hz) at 250 Hz), so no gear oscillation can show.
#[test]
fn quadx_and_plane_rest_on_the_ground_for_a_minute_without_drift() {
    for airframe in ["quadx", "plane"] {
        let s = scenario(&format!(
            "airframe = \"{airframe}\"\nduration_s = 60.0\narmed = false\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 488.0\non_ground = true\neuler_deg = [0.0, 0.0, 30.0]\n"
        ));
        let mut w = s.world();
        let p0 = w.aux().ned_from_home_m;
        let q0 = w.aux().attitude_ned;
        let (mut sum, mut sum2, mut n) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        for _ in 0..s.steps() {
            w.step(&[0.0; CHANNELS], false);
            let f = w.aux().specific_force_b;
            sum += f;
            sum2 += f.component_mul(&f);
            n += 1.0;
        }
        let drift = (w.aux().ned_from_home_m - p0).norm();
        let turn = w.aux().attitude_ned.angle_to(&q0).to_degrees();
        let var = sum2 / n - (sum / n).component_mul(&(sum / n));
        let std = var.map(|v| v.max(0.0).sqrt()).max();
        assert!(drift < 1e-3, "{airframe}: drift {drift} m");
        assert!(turn < 0.01, "{airframe}: attitude drift {turn} deg");
        assert!(std < 1e-3, "{airframe}: specific-force std {std} m/s^2");
        assert!(w.stop().is_none());
    }
}

/// A 10 m/s vertical impact is a crash: reported, the state frozen from then on, never NaN,
/// and time (and the sensors) go on.
#[test]
fn a_ten_metre_per_second_vertical_impact_is_a_crash() {
    let s = scenario(
        "airframe = \"quadx\"\nduration_s = 2.0\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 488.3\nhome_alt_m = 488.0\nvelocity_body_mps = [0.0, 0.0, 10.0]\n",
    );
    let mut w = s.world();
    let mut crashed_at = None;
    for _ in 0..s.steps() {
        w.step(&[0.0; CHANNELS], false);
        if crashed_at.is_none()
            && let Some(Stop::Crashed { .. }) = w.stop()
        {
            crashed_at = Some((w.time_s(), *w.state()));
        }
    }
    let (t, frozen) = crashed_at.expect("the impact is a crash");
    assert!(t < 0.1, "reported at the impact, t = {t} s");
    assert_eq!(*w.state(), frozen, "state held after the crash");
    assert!(w.state().is_finite());
    assert!((w.time_s() - 2.0).abs() < 1e-9, "time goes on");
    assert!(
        w.sensors()
            .imu
            .value
            .accel_b_mps2
            .iter()
            .all(|v| v.is_finite())
    );
}

/// A gentle touchdown (1 m/s) is not a crash.
#[test]
fn a_one_metre_per_second_touchdown_is_not_a_crash() {
    let s = scenario(
        "airframe = \"quadx\"\nduration_s = 3.0\narmed = false\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 488.3\nhome_alt_m = 488.0\nvelocity_body_mps = [0.0, 0.0, 1.0]\n",
    );
    let mut w = s.world();
    for _ in 0..s.steps() {
        w.step(&[0.0; CHANNELS], false);
    }
    assert!(w.stop().is_none(), "{:?}", w.stop());
    assert!(
        w.ground_contact().weight_on_wheels,
        "it came to rest on its skids"
    );
}
