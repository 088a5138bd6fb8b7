//! Air density in the propulsion models (src/propulsion/) and what it does to a vehicle:
//! each propulsor kind's thrust against its density law (blade-element theory for the
//! rotor, the coefficient forms for propellers, Stengel's lapse for the jet), and the
//! quadrotor's hover throttle and hover ceiling against momentum theory.

mod common;

use common::propulsor as one;
use sixdof::atmosphere::{RHO0_KGPM3, us1976};
use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, Propulsor, PropulsorState};
use sixdof::sim::trim::{TrimRequest, trim, world_for};
use std::f64::consts::PI;

/// US-1976 density at 10 km: 0.41351 kg/m^3 (Table I), sigma = 0.33756.
fn rho_10km() -> f64 {
    us1976(10_000.0, 0.0).density_kgpm3
}

/// Still air, or axial inflow `v` (m/s along a body-x thrust axis), at `rho`.
fn air(rho: f64, v: f64, omega: Vec3) -> PropulsionInput {
    PropulsionInput {
        v_air_b: Vec3::new(v, 0.0, 0.0),
        omega_b: omega,
        density_kgpm3: rho,
        altitude_m: 0.0,
    }
}

fn at_speed(w: f64) -> PropulsorState {
    PropulsorState {
        value: w,
        target: w,
        armed: true,
        quasi_static: false,
    }
}

/// `a` is `b` to `tol` relative.
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs()
}

// ------------------------------------------------------------------------------------------
// One test per propulsor kind

/// Rotor (Gazebo's model with the density ratio; blade-element theory: every aerodynamic
/// force at a given speed is proportional to rho): thrust, reaction torque, rotor drag and
/// rolling moment at rho are rho / rho0 times their values at rho0, at the same speed, in
/// a 6 m/s crosswind with the rotor 0.2 m off the CG. Tolerance 1e-12 relative: a few
/// roundings of the same products.
#[test]
fn rotor_forces_scale_with_the_density_ratio() {
    let r = one(r#"
        [[propulsors]]
        kind = "rotor"
        name = "r"
        channel = 0
        position_m = [0.0, 0.2, 0.0]
        axis = [0.0, 0.0, -1.0]
        spin = "ccw"
        thrust_coefficient_n_per_rad2ps2 = 5.84e-6
        moment_coefficient_m = 0.06
        max_speed_radps = 1100.0
        time_constant_up_s = 0.0125
        time_constant_down_s = 0.025
        rotor_drag_coefficient = 1.75e-4
        rolling_moment_coefficient = 1e-6
        "#);
    let s = at_speed(800.0);
    let input = |rho| PropulsionInput {
        v_air_b: Vec3::new(6.0, 0.0, 0.0),
        ..air(rho, 0.0, Vec3::zeros())
    };
    let sea = r.wrench(&s, &input(RHO0_KGPM3));
    let high = r.wrench(&s, &input(rho_10km()));
    let sigma = rho_10km() / RHO0_KGPM3;
    assert!(
        close(sea.thrust_n, 5.84e-6 * 800.0 * 800.0, 1e-12),
        "{}",
        sea.thrust_n
    );
    assert!(
        close(high.thrust_n, sigma * sea.thrust_n, 1e-12),
        "{}",
        high.thrust_n
    );
    assert!(close(high.torque_nm, sigma * sea.torque_nm, 1e-12));
    // Drag (x) and thrust (z) forces; every moment component (r x F, reaction, rolling).
    for k in 0..3 {
        let (f0, f) = (sea.wrench.force_b[k], high.wrench.force_b[k]);
        let (m0, m) = (sea.wrench.moment_b[k], high.wrench.moment_b[k]);
        assert!(
            (f - sigma * f0).abs() <= 1e-12 * sea.thrust_n,
            "F[{k}] {f} vs {f0}"
        );
        assert!(
            (m - sigma * m0).abs() <= 1e-12 * sea.thrust_n,
            "M[{k}] {m} vs {m0}"
        );
    }
    assert!(
        sea.wrench.force_b.x < 0.0,
        "the crosswind drags the rotor back"
    );
}

fn propeller(extra: &str) -> Propulsor {
    one(&format!(
        r#"
        [[propulsors]]
        kind = "propeller"
        name = "p"
        channel = 4
        position_m = [0.3, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        spin = "ccw"
        diameter_m = 0.254
        ct = {{ j = [0.0, 0.4, 0.8], value = [0.110, 0.088, 0.030] }}
        cp = {{ j = [0.0, 0.4, 0.8], value = [0.052, 0.047, 0.024] }}
        {extra}
        "#
    ))
}

/// Speed-command propeller, T = CT(J) rho n^2 D^4, Q = CP(J) rho n^2 D^5 / (2 pi)
/// (McCormick sec. 6.2): at the same speed and inflow (so the same J = 0.3), thrust and
/// torque at rho are rho / rho0 times their values at rho0. Tolerance 1e-12 relative.
#[test]
fn propeller_thrust_and_torque_scale_with_density_at_a_given_speed() {
    let p = propeller("max_speed_radps = 1047.0\ntime_constant_s = 0.05");
    let w = 1000.0;
    let v = 0.3 * (w / (2.0 * PI)) * 0.254;
    let sea = p.wrench(&at_speed(w), &air(RHO0_KGPM3, v, Vec3::zeros()));
    let high = p.wrench(&at_speed(w), &air(rho_10km(), v, Vec3::zeros()));
    let sigma = rho_10km() / RHO0_KGPM3;
    assert!(sea.thrust_n > 0.0);
    assert!(
        close(high.thrust_n, sigma * sea.thrust_n, 1e-12),
        "{}",
        high.thrust_n
    );
    assert!(
        close(high.torque_nm, sigma * sea.torque_nm, 1e-12),
        "{}",
        high.torque_nm
    );
}

/// Power-mode propeller at constant shaft power P, static: the torque balance
/// P = CP(0) rho n^3 D^5 gives n ~ rho^(-1/3), so T = CT(0) rho n^2 D^4 ~ rho^(1/3) (the
/// thinner air lets the propeller speed up, and it loses less thrust than at a fixed
/// speed). Tolerance 1e-9 relative: the equilibrium is bisected to 1e-13 in speed.
#[test]
fn power_mode_static_thrust_scales_as_the_cube_root_of_density() {
    let p = propeller("max_power_w = 250.0\nrotor_inertia_kgm2 = 1.3e-4");
    let static_at = |rho: f64| {
        let input = air(rho, 0.0, Vec3::zeros());
        p.wrench(&p.steady_state_at(1.0, true, &input), &input)
    };
    let (sea, high) = (static_at(RHO0_KGPM3), static_at(rho_10km()));
    let sigma = rho_10km() / RHO0_KGPM3;
    let n0 = (250.0 / (0.052 * RHO0_KGPM3 * 0.254f64.powi(5))).cbrt();
    assert!(
        close(sea.speed_radps, 2.0 * PI * n0, 1e-9),
        "{}",
        sea.speed_radps
    );
    assert!(close(
        high.speed_radps,
        sea.speed_radps / sigma.cbrt(),
        1e-9
    ));
    assert!(
        close(high.thrust_n, sea.thrust_n * sigma.cbrt(), 1e-9),
        "{}",
        high.thrust_n
    );
    // At one shaft speed the coefficient form holds for power mode too: T ~ rho.
    let w = sea.speed_radps;
    let fixed = |rho| {
        p.wrench(&at_speed(w), &air(rho, 0.0, Vec3::zeros()))
            .thrust_n
    };
    assert!(close(fixed(rho_10km()), sigma * fixed(RHO0_KGPM3), 1e-12));
}

/// Beard & McLain's electric propeller, static: T = rho n^2 D^4 C_T0 at whatever speed
/// the motor's torque balance sets, so T(rho) / T(rho0) = (rho / rho0) (n / n0)^2; and the
/// speed rises in thin air (the propeller's torque a W^2 falls with rho). Tolerance 1e-12
/// relative on the ratio (the same products at two densities).
#[test]
fn electric_prop_thrust_follows_rho_n_squared() {
    let p = one(common::AEROSONDE_PROP);
    let s = p.steady_state(0.8, true);
    let sea = p.wrench(&s, &air(RHO0_KGPM3, 0.0, Vec3::zeros()));
    let high = p.wrench(&s, &air(rho_10km(), 0.0, Vec3::zeros()));
    let sigma = rho_10km() / RHO0_KGPM3;
    assert!(
        high.speed_radps > sea.speed_radps,
        "{} {}",
        high.speed_radps,
        sea.speed_radps
    );
    let n = high.speed_radps / sea.speed_radps;
    assert!(
        close(high.thrust_n, sea.thrust_n * sigma * n * n, 1e-12),
        "{} vs {}",
        high.thrust_n,
        sea.thrust_n * sigma * n * n
    );
    let n0 = sea.speed_radps / (2.0 * PI);
    let t0 = RHO0_KGPM3 * n0 * n0 * 0.508f64.powi(4) * 0.09357;
    assert!(close(sea.thrust_n, t0, 1e-12), "{} vs {t0}", sea.thrust_n);
}

/// Jet (Stengel's FLIGHT): T = delta_t T_static (rho / rho0)^0.7 with the default
/// reference rho0 = US-1976 sea level: full thrust at rho0, sigma^0.7 of it at 10 km
/// (0.46757, from Table I's 0.41351 kg/m^3). Tolerance 1e-12 relative (one powf).
#[test]
fn jet_thrust_is_full_at_rho0_and_lapses_as_sigma_to_the_0_7() {
    let jet = one(r#"
        [[propulsors]]
        kind = "jet"
        name = "engines"
        channel = 4
        position_m = [0.0, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        static_thrust_n = 26243.2
        time_constant_s = 0.0
        "#);
    let s = jet.steady_state(1.0, true);
    let sea = jet
        .wrench(&s, &air(RHO0_KGPM3, 0.0, Vec3::zeros()))
        .thrust_n;
    let high = jet
        .wrench(&s, &air(rho_10km(), 0.0, Vec3::zeros()))
        .thrust_n;
    assert!(close(sea, 26243.2, 1e-12), "{sea}");
    let lapse = (rho_10km() / RHO0_KGPM3).powf(0.7);
    assert!(close(high, lapse * sea, 1e-12), "{high}");
    assert!(close(lapse, 0.46757, 1e-4), "{lapse}");
}

// ------------------------------------------------------------------------------------------
// The quadrotor's hover against momentum theory

/// quadx (airframes/quadx.toml, the Gazebo Iris): kF, idle and full speed, mass.
const KF: f64 = 5.84e-6;
const W_IDLE: f64 = 100.0;
const W_MAX: f64 = 1100.0;
const MASS_KG: f64 = 1.55;

fn hover() -> TrimRequest {
    TrimRequest::level(None)
}

/// Momentum (and blade-element) theory for a fixed-pitch rotor: T = C_T rho A (w R)^2 with
/// C_T set by the blades, so hover needs 4 sigma kF w^2 = m g, w_h = sqrt(m g / (4 sigma
/// kF)), and through quadx's command map w = w_idle + u (w_max - w_idle) the hover command
/// u_h = (w_h - w_idle) / (w_max - w_idle). sigma and g at altitude `h`: US-1976 and the
/// world's normal gravity.
fn theory_hover_command(h: f64) -> f64 {
    let world = world_for("quadx", h).unwrap();
    let sigma = us1976(h, 0.0).density_kgpm3 / RHO0_KGPM3;
    let w = (MASS_KG * world.aux().gravity_mps2 / (4.0 * sigma * KF)).sqrt();
    (w - W_IDLE) / (W_MAX - W_IDLE)
}

/// The rms rotor speed of a trim's four motor commands, as a hover command: the thrusts
/// add up to the weight, so it is the one command that would hover with all four equal.
fn trimmed_hover_command(h: f64) -> Option<f64> {
    let world = world_for("quadx", h).unwrap();
    let t = trim(&world, &hover());
    if !t.converged {
        return None;
    }
    let ms: f64 = t.channels[..4]
        .iter()
        .map(|u| (W_IDLE + u * (W_MAX - W_IDLE)).powi(2))
        .sum::<f64>()
        / 4.0;
    Some((ms.sqrt() - W_IDLE) / (W_MAX - W_IDLE))
}

/// The hover command rises with altitude as w_h ~ 1 / sqrt(rho): 0.7299 at 588 m (100 m
/// over PX4's home; 0.7067 at sea level), 0.8858 at 4,000 m (an independent evaluation of
/// the US-1976 and WGS-84 normal-gravity formulas gives the same to 1e-10). `sixdof trim`'s motor
/// commands (rms rotor speed) match theory to 1e-6: the trim's residual, < 1e-7 m/s^2,
/// leaves 1e-8 of the thrust, and the CG offset's unequal thrusts change the sum of w^2
/// not at all. Without the density ratio the trim would give 0.7067 at both.
#[test]
fn quadx_hover_command_rises_with_altitude_as_momentum_theory_says() {
    for (h, expected) in [(588.0, 0.7299), (4_000.0, 0.8858)] {
        let theory = theory_hover_command(h);
        assert!(
            (theory - expected).abs() < 5e-5,
            "theory at {h} m: {theory}"
        );
        let trimmed = trimmed_hover_command(h).unwrap_or_else(|| panic!("trims at {h} m"));
        assert!(
            (trimmed - theory).abs() < 1e-6,
            "at {h} m: trim {trimmed}, theory {theory}"
        );
    }
}

/// The hover ceiling: full speed on all four rotors lifts the weight where
/// sigma = m g / (4 kF w_max^2) = 0.5368 (g at 6 km), i.e. rho = 0.6576 kg/m^3 at 6,034 m
/// (US-1976, found by bisection here). 100 m below it the trim hovers with the motors near full
/// (within 1.5 % of the command range: 100 m is 1 % in density, 0.5 % in speed); 100 m above
/// it, and at 10,000 m (sigma 0.338: 63 % of the weight at full speed), it cannot: the trim
/// reports no convergence with the motors at their limit.
#[test]
fn quadx_cannot_hover_above_its_density_ceiling() {
    let world = world_for("quadx", 6_000.0).unwrap();
    let g = world.aux().gravity_mps2;
    let sigma_c = MASS_KG * g / (4.0 * KF * W_MAX * W_MAX);
    let (mut lo, mut hi) = (0.0, 20_000.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if us1976(mid, 0.0).density_kgpm3 / RHO0_KGPM3 > sigma_c {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let ceiling = 0.5 * (lo + hi);
    assert!((ceiling - 6_034.0).abs() < 10.0, "ceiling {ceiling} m");
    let below = trimmed_hover_command(ceiling - 100.0).expect("hovers below the ceiling");
    assert!(below > 0.985 && below < 1.0, "command {below} 100 m below");
    for h in [ceiling + 100.0, 10_000.0] {
        let t = trim(&world_for("quadx", h).unwrap(), &hover());
        assert!(
            !t.converged,
            "hover trimmed at {h} m: {:?}",
            &t.channels[..4]
        );
        // Flat out: the front pair at the limit, the rear pair 0.4 % lower, where the solver
        // keeps the pitching moment of the CG offset (0.48 mm ahead of the rotors) balanced.
        let u = &t.channels[..4];
        assert!(u.contains(&1.0), "at {h} m: {u:?}");
        assert!(u.iter().all(|u| *u > 0.99), "at {h} m: {u:?}");
    }
}
