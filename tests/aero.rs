//! Specification tests of the stability-derivative aerodynamic model (`sixdof::aero`).
//!
//! Each test names its reference. Expected values are computed here in the textbook form
//! (with the divisions by V that the model avoids) from the published numbers, and the
//! hand-rounded results are written next to them. Unless said otherwise the tolerance is
//! 1e-12 relative: the model and the hand formula are algebraically identical, so only
//! floating-point rounding (a few ulp per operation, ~1e-15) separates them.

use sixdof::aero::{self, AeroConfig, AeroInput, AeroModel, Deflections};
use sixdof::frames::Vec3;

fn model(toml_text: &str) -> AeroModel {
    let cfg: AeroConfig = toml::from_str(toml_text).expect("the [aero] text parses");
    cfg.build().expect("the [aero] text validates")
}

fn build_error(toml_text: &str) -> sixdof::config::ValidationError {
    let cfg: AeroConfig = toml::from_str(toml_text).expect("the [aero] text parses");
    cfg.build().expect_err("the [aero] text must be rejected")
}

fn flight(v_air_b: Vec3, omega_b: Vec3, density_kgpm3: f64) -> AeroInput<'static> {
    AeroInput {
        v_air_b,
        omega_b,
        alpha_dot_rps: 0.0,
        density_kgpm3,
        speed_of_sound_mps: 340.294,
        deflections: Deflections::default(),
        altitude_m: 0.0,
        channels: &[],
        surface_rad: &[],
    }
}

fn from_alpha_beta(v: f64, alpha_rad: f64, beta_rad: f64) -> Vec3 {
    // Stevens & Lewis eq. 2.3-6 inverted: u = V ca cb, v = V sb, w = V sa cb.
    v * Vec3::new(
        alpha_rad.cos() * beta_rad.cos(),
        beta_rad.sin(),
        alpha_rad.sin() * beta_rad.cos(),
    )
}

fn close(actual: f64, expected: f64, rel: f64) -> bool {
    (actual - expected).abs() <= rel * expected.abs().max(1e-300)
}

/// NESC sphere (NASA/TM-2015-218675, atmospheric cases 4-10): CD = 0.1, S = 0.1963495 ft^2.
const SPHERE: &str = "s_ref_m2 = 0.0182414654525\ncd0 = 0.1\n";

/// NESC brick of check case 3 (NASA/TM-2015-218675): S = 0.22222 ft^2, b = 0.33333 ft,
/// cbar = 0.66667 ft, damping only, Clp = Cmq = Cnr = -1 per rad, body axes.
const BRICK: &str = "s_ref_m2 = 0.0206449135488\nb_ref_m = 0.101598984\ncbar_ref_m = 0.203201016\n\
                     moment_axes = \"body\"\ncroll_p = -1.0\ncm_q = -1.0\ncn_r = -1.0\n";

/// Aerosonde UAV, Beard & McLain, *Small Unmanned Aircraft* (Princeton, 2012), Appendix E,
/// Table E.2 (longitudinal and lateral coefficients; rho = 1.2682 kg/m^3 there). Body-axis
/// moments and rates as in their ch. 4. Their delta_a rolls right (C_ell_delta_a > 0);
/// ours rolls left, so the aileron derivatives are entered negated.
fn aerosonde_toml() -> String {
    format!(
        "s_ref_m2 = 0.55\nb_ref_m = 2.8956\ncbar_ref_m = 0.18994\n\
         force_axes = \"stability\"\nmoment_axes = \"body\"\n\
         cl0 = 0.28\ncl_alpha = 3.45\ncl_q = 0.0\ncl_elevator = -0.36\n\
         cd0 = 0.0437\ncd_q = 0.0\ncd_elevator = 0.0\n\
         cm0 = -0.02338\ncm_alpha = -0.38\ncm_q = -3.6\ncm_elevator = -0.5\n\
         cy0 = 0.0\ncy_beta = -0.98\ncy_p = 0.0\ncy_r = 0.0\ncy_aileron = -0.0\ncy_rudder = -0.17\n\
         croll0 = 0.0\ncroll_beta = -0.12\ncroll_p = -0.26\ncroll_r = 0.14\ncroll_aileron = -0.08\ncroll_rudder = 0.105\n\
         cn0 = 0.0\ncn_beta = 0.25\ncn_p = 0.022\ncn_r = -0.35\ncn_aileron = -0.06\ncn_rudder = -0.032\n\
         [cd_polar]\noswald_e = 0.9\nlift = \"linear_alpha\"\n\
         [stall]\nalpha0_deg = {}\ntransition_rate_per_rad = 50.0\n",
        0.4712f64.to_degrees()
    )
}

#[test]
fn sphere_drag_is_half_rho_v_squared_s_cd_opposite_the_air_velocity() {
    // NESC sphere: D = 0.5 rho V^2 S CD along -V. An oblique air velocity with sideslip
    // (wind axes, the default) must still give drag exactly opposite it.
    let m = model(SPHERE);
    let v_air = Vec3::new(30.0, -12.0, 7.0);
    let rho = 0.458;
    let out = aero::forces(&m, &flight(v_air, Vec3::new(0.3, -0.2, 0.1), rho));
    let v = v_air.norm(); // 33.0606...
    let drag = 0.5 * rho * v * v * 0.0182414654525 * 0.1; // 0.45656... N
    let expected = -drag * v_air / v;
    assert!(
        (out.force_b - expected).norm() <= 1e-12 * drag,
        "{:?} vs {:?}",
        out.force_b,
        expected
    );
    assert!(close(out.cd, 0.1, 1e-12));
    assert_eq!(out.moment_b, Vec3::zeros());
}

#[test]
fn brick_damping_moments_are_qbar_s_b_clp_p_b_over_2v() {
    // NESC check case 3 damping: L = qbar S b Clp (p b / 2V), M = qbar S c Cmq (q c / 2V),
    // N = qbar S b Cnr (r b / 2V), body rates 10, 20, 30 deg/s, V = 30 m/s, rho = 0.458.
    // Hand: qbar = 206.1 Pa; L = -1.27760e-4, M = -1.02211e-3, N = -3.83281e-4 N m.
    let m = model(BRICK);
    let (v, rho) = (30.0, 0.458);
    let (p, q, r) = (10f64.to_radians(), 20f64.to_radians(), 30f64.to_radians());
    let out = aero::forces(&m, &flight(Vec3::new(v, 0.0, 0.0), Vec3::new(p, q, r), rho));
    let qbar = 0.5 * rho * v * v;
    let (s, b, c) = (0.0206449135488, 0.101598984, 0.203201016);
    let (clp, cmq, cnr) = (-1.0, -1.0, -1.0);
    let l = qbar * s * b * clp * (p * b / (2.0 * v));
    let mm = qbar * s * c * cmq * (q * c / (2.0 * v));
    let n = qbar * s * b * cnr * (r * b / (2.0 * v));
    assert!(close(out.moment_b.x, l, 1e-12) && close(l, -1.27760e-4, 1e-5));
    assert!(close(out.moment_b.y, mm, 1e-12) && close(mm, -1.02211e-3, 1e-5));
    assert!(close(out.moment_b.z, n, 1e-12) && close(n, -3.83281e-4, 1e-5));
    assert_eq!(out.force_b, Vec3::zeros());
}

#[test]
fn rate_terms_fade_out_linearly_as_airspeed_goes_to_zero() {
    // qbar (p b / 2V) = rho V p b / 4: the brick's roll damping at V = 1e-6 m/s is
    // rho V S b^2 Clp p / 4 and halves with V. No division by V anywhere, so no blow-up.
    let m = model(BRICK);
    let rho = 1.225;
    let omega = Vec3::new(2.0, -1.0, 3.0);
    let at = |v: f64| aero::forces(&m, &flight(Vec3::new(v, 0.0, 0.0), omega, rho)).moment_b;
    let m1 = at(1e-6);
    let (clp, p) = (-1.0, 2.0);
    let expected = rho * 1e-6 * 0.0206449135488 * 0.101598984f64.powi(2) * clp * p / 4.0;
    assert!(close(m1.x, expected, 1e-12));
    assert!((at(2e-6) - 2.0 * m1).norm() <= 1e-12 * m1.norm());
}

#[test]
fn zero_airspeed_gives_exactly_zero_and_finite_outputs() {
    // Every term present (Aerosonde, stall, polar) plus rates, alpha-dot and deflections:
    // at V = 0 the force and moment are exactly zero and every output is finite.
    let m = model(&aerosonde_toml());
    let mut input = flight(Vec3::zeros(), Vec3::new(1.0, -2.0, 0.5), 1.2682);
    input.alpha_dot_rps = 3.0;
    input.deflections = Deflections {
        aileron_rad: 0.1,
        elevator_rad: -0.2,
        rudder_rad: 0.3,
        flap_rad: 0.4,
        stabilator_rad: 0.05,
    };
    let out = aero::forces(&m, &input);
    assert_eq!(out.force_b, Vec3::zeros());
    assert_eq!(out.moment_b, Vec3::zeros());
    assert_eq!(
        (
            out.alpha_rad,
            out.beta_rad,
            out.tas_mps,
            out.qbar_pa,
            out.mach
        ),
        (0.0, 0.0, 0.0, 0.0, 0.0)
    );
    for c in [out.cl, out.cd, out.cy, out.croll, out.cm, out.cn] {
        assert!(c.is_finite());
    }
}

#[test]
fn alpha_90_and_180_deg_and_beta_90_deg_give_finite_outputs() {
    // Beyond stall (Beard & McLain's sigmoid and flat plate, polar drag, every derivative)
    // and a stability-axes model with clamped tables: finite at the corners of the sphere
    // of air-velocity directions and on a 5-deg grid over all of it.
    let table = "s_ref_m2 = 20.0\nb_ref_m = 10.0\ncbar_ref_m = 2.0\nmoment_axes = \"stability\"\n\
                 cl0 = { alpha_deg = [-10.0, 0.0, 15.0, 20.0], value = [-0.7, 0.1, 1.3, 1.1] }\n\
                 cm_q = { alpha_deg = [-10.0, 30.0], value = [-20.0, -5.0] }\n\
                 croll_p = -0.5\ncn_r = -0.2\ncd0 = 0.03\n[cd_polar]\nk = 0.06\n";
    let models = [model(&aerosonde_toml()), model(table)];
    let omega = Vec3::new(0.5, -0.4, 0.3);
    let mut directions = vec![
        from_alpha_beta(25.0, std::f64::consts::FRAC_PI_2, 0.0),
        from_alpha_beta(25.0, -std::f64::consts::FRAC_PI_2, 0.0),
        from_alpha_beta(25.0, std::f64::consts::PI, 0.0),
        from_alpha_beta(25.0, 0.0, std::f64::consts::FRAC_PI_2),
        from_alpha_beta(25.0, 0.0, -std::f64::consts::FRAC_PI_2),
        Vec3::new(-25.0, 0.0, 0.0),
    ];
    for a in (-36..=36).map(|i| f64::from(i * 5).to_radians()) {
        for b in (-18..=18).map(|i| f64::from(i * 5).to_radians()) {
            directions.push(from_alpha_beta(25.0, a, b));
        }
    }
    for m in &models {
        for v_air in &directions {
            let mut input = flight(*v_air, omega, 1.2682);
            input.alpha_dot_rps = 0.7;
            input.deflections.elevator_rad = -0.3;
            let out = aero::forces(m, &input);
            let all = [
                out.force_b.norm(),
                out.moment_b.norm(),
                out.cl,
                out.cd,
                out.cy,
                out.croll,
                out.cm,
                out.cn,
            ];
            assert!(
                all.iter().all(|x| x.is_finite()),
                "non-finite at v_air {v_air:?}: {out:?}"
            );
        }
    }
}

#[test]
fn aerosonde_longitudinal_case_matches_a_hand_calculation() {
    // Beard & McLain (2012) Table E.2 Aerosonde, their eq. 4.9-4.11 (stall blend, polar
    // drag) and eq. 4.19 (stability -> body). V = 25 m/s, alpha = 5 deg, beta = 0,
    // q = 0.2 rad/s, delta_e = -5 deg, rho = 1.2682 kg/m^3.
    //   alpha = 0.0872665 rad, delta_e = -0.0872665 rad, qbar = 0.5 1.2682 25^2 = 396.3125 Pa
    //   sigma (eq. 4.10, M = 50, alpha0 = 0.4712) = 4.6032e-9
    //   CL_lin = 0.28 + 3.45 alpha = 0.5810693; flat plate 2 sin^2 a cos a = 0.0151344
    //   CL(alpha) = (1 - sigma) CL_lin + sigma 0.0151344 = 0.5810693
    //   q^ = q c / 2V = 0.2 0.18994 / 50 = 7.5976e-4
    //   CL = CL(alpha) + 0 q^ - 0.36 (-0.0872665) = 0.6124852
    //   AR = 2.8956^2 / 0.55 = 15.24454; CD = 0.0437 + 0.5810693^2 / (pi 0.9 15.24454)
    //      = 0.0437 + 0.0078334 = 0.0515334
    //   Cm = -0.02338 - 0.38 alpha - 3.6 q^ - 0.5 (-0.0872665) = -0.0156432
    //   X = qbar S (-CD cos a + CL sin a) = 0.44561 N
    //   Z = qbar S (-CD sin a - CL cos a) = -133.97553 N
    //   M = qbar S c Cm = -0.64765 N m
    let m = model(&aerosonde_toml());
    let (v, alpha, q, de) = (25.0, 5f64.to_radians(), 0.2, (-5f64).to_radians());
    let mut input = flight(
        from_alpha_beta(v, alpha, 0.0),
        Vec3::new(0.0, q, 0.0),
        1.2682,
    );
    input.deflections.elevator_rad = de;
    let out = aero::forces(&m, &input);

    let qbar = 0.5 * 1.2682 * v * v;
    let (s, b, c) = (0.55, 2.8956, 0.18994);
    let (a0, mm) = (0.4712, 50.0);
    let e1 = (-mm * (alpha - a0)).exp();
    let e2 = (mm * (alpha + a0)).exp();
    let sigma = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
    let cl_lin = 0.28 + 3.45 * alpha;
    let flat = 2.0 * alpha.sin().powi(2) * alpha.cos();
    let q_hat = q * c / (2.0 * v);
    let cl = (1.0 - sigma) * cl_lin + sigma * flat + 0.0 * q_hat - 0.36 * de;
    let aspect_ratio = b * b / s;
    let cd = 0.0437 + cl_lin * cl_lin / (std::f64::consts::PI * 0.9 * aspect_ratio);
    let cm = -0.02338 - 0.38 * alpha - 3.6 * q_hat - 0.5 * de;
    let x = qbar * s * (-cd * alpha.cos() + cl * alpha.sin());
    let z = qbar * s * (-cd * alpha.sin() - cl * alpha.cos());
    let pitch = qbar * s * c * cm;

    // The hand-rounded figures above pin the arithmetic (5e-6 relative: 6-7 digits kept).
    assert!(close(sigma, 4.6032e-9, 1e-4));
    assert!(
        close(cl, 0.6124852, 5e-7) && close(cd, 0.0515334, 5e-6) && close(cm, -0.0156432, 5e-6)
    );
    assert!(close(x, 0.44561, 2e-5) && close(z, -133.97553, 5e-7) && close(pitch, -0.64765, 5e-6));
    // Model vs hand formula. X is a difference of two ~10 N terms, so its relative
    // rounding is ~30x that of the terms: 1e-11 there.
    assert!(close(out.cl, cl, 1e-12) && close(out.cd, cd, 1e-12) && close(out.cm, cm, 1e-12));
    assert!(
        close(out.force_b.x, x, 1e-11),
        "X {} vs {}",
        out.force_b.x,
        x
    );
    assert!(
        close(out.force_b.z, z, 1e-12),
        "Z {} vs {}",
        out.force_b.z,
        z
    );
    assert!(
        close(out.moment_b.y, pitch, 1e-12),
        "M {} vs {}",
        out.moment_b.y,
        pitch
    );
    assert!(
        out.force_b.y.abs() < 1e-12 && out.moment_b.x.abs() < 1e-12 && out.moment_b.z.abs() < 1e-12
    );
}

#[test]
fn aerosonde_lateral_case_matches_a_hand_calculation() {
    // Beard & McLain (2012) Table E.2, eq. 4.14-4.15 (body axes) and eq. 4.19 (Y = qbar S CY):
    // V = 25 m/s, alpha = 5 deg, beta = 2 deg, p = 0.3, r = -0.1 rad/s, their delta_a = +3 deg
    // (ours -3 deg, derivatives negated), delta_r = -2 deg.
    //   p^ = p b / 2V = 0.0173736, r^ = -0.0057912
    //   CY = -0.98 beta - 0.17 delta_r = -0.0282743
    //   Cl = -0.12 beta - 0.26 p^ + 0.14 r^ + 0.08 (3 deg) + 0.105 delta_r = -0.0089931
    //   Cn = 0.25 beta + 0.022 p^ - 0.35 r^ + 0.06 (3 deg) - 0.032 delta_r = 0.0153944
    //   Y = qbar S CY = -6.16301 N, L = qbar S b Cl = -5.67608 N m, N = qbar S b Cn = 9.71631 N m
    let m = model(&aerosonde_toml());
    let (v, alpha, beta, p, r) = (25.0, 5f64.to_radians(), 2f64.to_radians(), 0.3, -0.1);
    let (da_beard, dr) = (3f64.to_radians(), (-2f64).to_radians());
    let mut input = flight(
        from_alpha_beta(v, alpha, beta),
        Vec3::new(p, 0.0, r),
        1.2682,
    );
    input.deflections.aileron_rad = -da_beard;
    input.deflections.rudder_rad = dr;
    let out = aero::forces(&m, &input);

    let qbar = 0.5 * 1.2682 * v * v;
    let (s, b) = (0.55, 2.8956);
    let (p_hat, r_hat) = (p * b / (2.0 * v), r * b / (2.0 * v));
    let cy = -0.98 * beta - 0.17 * dr;
    let cl = -0.12 * beta - 0.26 * p_hat + 0.14 * r_hat + 0.08 * da_beard + 0.105 * dr;
    let cn = 0.25 * beta + 0.022 * p_hat - 0.35 * r_hat + 0.06 * da_beard - 0.032 * dr;
    let (y, l, n) = (qbar * s * cy, qbar * s * b * cl, qbar * s * b * cn);
    assert!(close(y, -6.16301, 1e-5) && close(l, -5.67608, 1e-5) && close(n, 9.71631, 1e-5));
    // Sums of terms of either sign: relative rounding up to ~10x a single term's, 1e-11.
    assert!(
        close(out.force_b.y, y, 1e-11),
        "Y {} vs {}",
        out.force_b.y,
        y
    );
    assert!(
        close(out.moment_b.x, l, 1e-11),
        "L {} vs {}",
        out.moment_b.x,
        l
    );
    assert!(
        close(out.moment_b.z, n, 1e-11),
        "N {} vs {}",
        out.moment_b.z,
        n
    );
    assert!(close(out.croll, cl, 1e-11) && close(out.cy, cy, 1e-11) && close(out.cn, cn, 1e-11));
}

#[test]
fn alpha_tables_interpolate_linearly_and_clamp_at_the_ends() {
    // cl0 holds a whole static lift curve (as Stengel's high-alpha business jet): by hand,
    // 5 deg -> halfway 0.2..1.0 = 0.6; 15 deg -> halfway 1.0..1.2 = 1.1; beyond the ends
    // the end values -0.6 and 1.2. A cm_alpha table is multiplied by alpha:
    // at 5 deg, cm_alpha = -0.5 + (5/20) (-0.3 - -0.5) = -0.45, so Cm = -0.45 alpha; at
    // 90 deg it is clamped to -0.3, Cm = -0.3 (pi/2).
    let m = model(
        "s_ref_m2 = 1.0\ncbar_ref_m = 1.0\n\
         cl0 = { alpha_deg = [-10, 0, 10, 20], value = [-0.6, 0.2, 1.0, 1.2] }\n\
         cm_alpha = { alpha_deg = [0, 20], value = [-0.5, -0.3] }\n",
    );
    let at = |deg: f64| {
        aero::forces(
            &m,
            &flight(
                from_alpha_beta(30.0, deg.to_radians(), 0.0),
                Vec3::zeros(),
                1.225,
            ),
        )
    };
    // Tolerance 1e-12: rounding of the deg -> rad conversion and one interpolation.
    assert!(close(at(5.0).cl, 0.6, 1e-12));
    assert!(close(at(15.0).cl, 1.1, 1e-12));
    assert_eq!(at(-60.0).cl, -0.6);
    assert_eq!(at(170.0).cl, 1.2);
    assert!(close(at(5.0).cm, -0.45 * 5f64.to_radians(), 1e-12));
    assert!(close(at(90.0).cm, -0.3 * 90f64.to_radians(), 1e-12));
}

#[test]
fn prandtl_glauert_scales_the_derivatives_by_1_25_at_mach_0_6() {
    // 1 / sqrt(1 - 0.6^2) = 1 / 0.8 = 1.25 exactly (Anderson, Modern Compressible Flow,
    // eq. 9.36). cl0 (a constant term) and drag are not scaled:
    // CL = 0.2 + 1.25 * 5.0 * alpha, CD = 0.02.
    let m = model(
        "s_ref_m2 = 1.0\nmach_correction = \"prandtl_glauert\"\ncl0 = 0.2\ncl_alpha = 5.0\ncd0 = 0.02\n",
    );
    assert!(close(m.mach_factor(0.6), 1.25, 1e-15));
    let alpha = 4f64.to_radians();
    let mut input = flight(from_alpha_beta(204.0, alpha, 0.0), Vec3::zeros(), 0.5);
    input.speed_of_sound_mps = 340.0; // M = 204 / 340 = 0.6
    let out = aero::forces(&m, &input);
    assert!(close(out.mach, 0.6, 1e-15));
    assert!(close(out.cl, 0.2 + 1.25 * 5.0 * alpha, 1e-14));
    assert!(close(out.cd, 0.02, 1e-14));
}

#[test]
fn prandtl_glauert_is_limited_and_can_be_normalised_to_a_reference_mach() {
    // Above mach_limit (default 0.95) the factor stays 1/sqrt(1 - 0.95^2) = 3.2026, finite
    // through M = 1. Stengel's business jet normalises its factor to M = 0.1734
    // (FLIGHT AeroModelMach.m: PrFac = 1 / (sqrt(1 - M^2) 1.015)); with mach_reference =
    // 0.1734 our factor at M = 0.6 is sqrt(1 - 0.1734^2)/0.8 = 1.23105, Stengel's
    // 1/(0.8 1.015) = 1.23153: his 1.015 is sqrt(1 - 0.1734^2)^-1 rounded, so they agree to
    // 4e-4 relative.
    let m = model("s_ref_m2 = 1.0\nmach_correction = \"prandtl_glauert\"\ncl_alpha = 5.0\n");
    let limit = 1.0 / (1.0 - 0.95f64 * 0.95).sqrt();
    assert!(close(m.mach_factor(1.0), limit, 1e-15) && close(m.mach_factor(3.0), limit, 1e-15));
    assert!(close(limit, 3.2026, 1e-4));
    let stengel = model(
        "s_ref_m2 = 1.0\nmach_correction = \"prandtl_glauert\"\nmach_reference = 0.1734\ncl_alpha = 5.0\n",
    );
    assert!(close(
        stengel.mach_factor(0.6),
        (1.0 - 0.1734f64 * 0.1734).sqrt() / 0.8,
        1e-15
    ));
    assert!(close(stengel.mach_factor(0.6), 1.0 / (0.8 * 1.015), 4e-4));
    assert!(close(stengel.mach_factor(0.1734), 1.0, 1e-15));
}

#[test]
fn stability_axis_moments_are_rotated_by_alpha_into_body_axes() {
    // Stevens & Lewis eq. 2.3-1: L_b = L_s cos a - N_s sin a, N_b = L_s sin a + N_s cos a.
    // croll0 = 0.01, cn0 = 0.02 at alpha = 20 deg; in body axes the same keys are body
    // moments unchanged. qbar S b = 0.5 1.225 30^2 2 5 = 5512.5 N m.
    let text = |axes: &str| {
        format!(
            "s_ref_m2 = 2.0\nb_ref_m = 5.0\nmoment_axes = \"{axes}\"\ncroll0 = 0.01\ncn0 = 0.02\n"
        )
    };
    let alpha = 20f64.to_radians();
    let input = flight(from_alpha_beta(30.0, alpha, 0.0), Vec3::zeros(), 1.225);
    let qsb = 0.5 * 1.225 * 30.0 * 30.0 * 2.0 * 5.0;
    let stab = aero::forces(&model(&text("stability")), &input).moment_b;
    let body = aero::forces(&model(&text("body")), &input).moment_b;
    let expected_stab = qsb
        * Vec3::new(
            0.01 * alpha.cos() - 0.02 * alpha.sin(),
            0.0,
            0.01 * alpha.sin() + 0.02 * alpha.cos(),
        );
    assert!((stab - expected_stab).norm() <= 1e-12 * qsb);
    assert!((body - qsb * Vec3::new(0.01, 0.0, 0.02)).norm() <= 1e-12 * qsb);
}

#[test]
fn moment_reference_offset_adds_r_cross_f() {
    // A force at the reference point r (relative to the CG) has the moment r x F about
    // the CG. NESC sphere drag along -x at 40 m/s: F = (-D, 0, 0), D = 0.5 1.225 40^2 S 0.1
    // = 1.78766 N; r = (0.5, 0.1, -0.2) m. By hand,
    // r x F = (r_y F_z - r_z F_y, r_z F_x - r_x F_z, r_x F_y - r_y F_x)
    //       = (0, (-0.2)(-D), -(0.1)(-D)) = (0, 0.2 D, 0.1 D).
    let m = model(&format!("{SPHERE}moment_ref_m = [0.5, 0.1, -0.2]\n"));
    let out = aero::forces(&m, &flight(Vec3::new(40.0, 0.0, 0.0), Vec3::zeros(), 1.225));
    let d = 0.5 * 1.225 * 1600.0 * 0.0182414654525 * 0.1;
    assert!(close(d, 1.78766, 1e-5));
    assert!((out.force_b - Vec3::new(-d, 0.0, 0.0)).norm() <= 1e-12 * d);
    assert!((out.moment_b - Vec3::new(0.0, 0.2 * d, 0.1 * d)).norm() <= 1e-12 * d);
}

#[test]
fn static_margin_is_minus_cm_alpha_over_cl_alpha_corrected_for_the_reference_point() {
    // Etkin & Reid eq. 2.3,14: h_n - h = -Cm_alpha / CL_alpha = 0.38 / 3.45 = 0.110145 for the
    // Aerosonde; a reference point 0.01 m ahead of the CG removes 0.01/0.18994 = 0.052648.
    let sm = model(&aerosonde_toml()).static_margin().unwrap();
    assert!(close(sm, 0.38 / 3.45, 1e-15) && close(sm, 0.110145, 1e-5));
    let ahead = model(&format!(
        "moment_ref_m = [0.01, 0.0, 0.0]\n{}",
        aerosonde_toml()
    ));
    assert!(close(
        ahead.static_margin().unwrap(),
        0.38 / 3.45 - 0.01 / 0.18994,
        1e-14
    ));
    // The numerical figure from the whole model agrees for a drag-free linear model (central
    // differences of linear functions: rounding only, ~1e-16 / 2e-4 ~ 1e-12; allow 1e-9).
    let linear = model(
        "s_ref_m2 = 1.0\ncbar_ref_m = 0.5\ncl0 = 0.2\ncl_alpha = 5.0\ncm0 = 0.05\ncm_alpha = -0.75\n",
    );
    assert!(close(
        linear.static_margin_at(0.0, 0.0).unwrap(),
        0.15,
        1e-9
    ));
    // With only tables there is no constant slope, but the numerical figure exists.
    let tables = model(
        "s_ref_m2 = 1.0\ncbar_ref_m = 0.5\ncl0 = { alpha_deg = [-10, 10], value = [-0.8, 1.2] }\n\
         cm0 = { alpha_deg = [-10, 10], value = [0.2, -0.2] }\n",
    );
    assert!(tables.static_margin().is_none());
    // dCL/da = 2.0 / 20 deg, dCm/da = -0.4 / 20 deg: SM = 0.2.
    assert!(close(tables.static_margin_at(0.0, 0.0).unwrap(), 0.2, 1e-9));
}

#[test]
fn documented_example_parses_and_builds() {
    // The schema example given in the module documentation and the hand-over report.
    let m = model(
        r#"
s_ref_m2 = 16.2
b_ref_m = 10.9
cbar_ref_m = 1.49
moment_ref_m = [0.0, 0.0, 0.0]
force_axes = "wind"
moment_axes = "stability"
mach_correction = "none"
cl0 = 0.31
cl_alpha = 5.143
cl_q = 3.9
cl_alpha_dot = 1.7
cl_elevator = 0.43
cl_flap = { alpha_deg = [-5.0, 10.0, 20.0], value = [0.9, 0.8, 0.5] }
cd0 = 0.031
cd_beta2 = 0.17
cd_elevator = 0.06
cy_beta = -0.31
cy_p = -0.037
cy_r = 0.21
cy_rudder = 0.187
croll_beta = -0.089
croll_p = -0.47
croll_r = 0.096
croll_aileron = -0.178
croll_rudder = 0.0147
cm0 = -0.015
cm_alpha = -0.89
cm_q = -12.4
cm_alpha_dot = -5.2
cm_elevator = -1.28
cn_beta = 0.065
cn_p = -0.03
cn_r = -0.099
cn_aileron = 0.053
cn_rudder = -0.0657

[cd_polar]
k = 0.054
cl_min_drag = 0.1
lift = "total"

[stall]
alpha0_deg = 16.0
transition_rate_per_rad = 30.0
"#,
    );
    assert!(close(m.static_margin().unwrap(), 0.89 / 5.143, 1e-15));
    assert!(close(m.aspect_ratio().unwrap(), 10.9 * 10.9 / 16.2, 1e-15));
    let mut report = String::new();
    m.report_into(&mut report, 1043.0);
    assert!(report.contains("static margin: 17.3 % of cbar"), "{report}");
}

#[test]
fn non_increasing_alpha_table_is_rejected_with_its_key_path() {
    let e = build_error(
        "s_ref_m2 = 1.0\ncbar_ref_m = 1.0\ncm_alpha = { alpha_deg = [0, 10, 10], value = [1, 2, 3] }\n",
    );
    assert_eq!(e.key_path, "aero.cm_alpha.alpha_deg");
    let e = build_error("s_ref_m2 = 1.0\ncl0 = { alpha_deg = [0, -5], value = [1, 2] }\n");
    assert_eq!(e.key_path, "aero.cl0.alpha_deg");
}

#[test]
fn table_length_mismatch_is_rejected_with_its_key_path() {
    let e = build_error(
        "s_ref_m2 = 1.0\ncbar_ref_m = 1.0\ncm_alpha = { alpha_deg = [0, 10, 20], value = [1, 2] }\n",
    );
    assert_eq!(e.key_path, "aero.cm_alpha.value");
    assert!(
        e.message.contains("2 entries") && e.message.contains("3 breakpoints"),
        "{}",
        e.message
    );
}

#[test]
fn missing_reference_lengths_and_axes_are_rejected_naming_the_term_that_needs_them() {
    let e = build_error("s_ref_m2 = 1.0\nmoment_axes = \"body\"\ncroll_p = -0.4\n");
    assert_eq!(e.key_path, "aero.b_ref_m");
    assert!(e.message.contains("aero.croll_p"), "{}", e.message);
    let e = build_error("s_ref_m2 = 1.0\ncl_q = 4.0\n");
    assert_eq!(e.key_path, "aero.cbar_ref_m");
    let e = build_error("s_ref_m2 = 1.0\nb_ref_m = 2.0\ncn_r = -0.1\n");
    assert_eq!(e.key_path, "aero.moment_axes");
}

#[test]
fn other_bad_values_are_rejected_with_their_key_paths() {
    assert_eq!(build_error("s_ref_m2 = 0.0\n").key_path, "aero.s_ref_m2");
    assert_eq!(
        build_error("s_ref_m2 = 1.0\nb_ref_m = -2.0\n").key_path,
        "aero.b_ref_m"
    );
    assert_eq!(
        build_error("s_ref_m2 = 1.0\n[stall]\nalpha0_deg = 95.0\ntransition_rate_per_rad = 50.0\n")
            .key_path,
        "aero.stall.alpha0_deg"
    );
    assert_eq!(
        build_error("s_ref_m2 = 1.0\nb_ref_m = 2.0\n[cd_polar]\nk = 0.05\noswald_e = 0.8\n")
            .key_path,
        "aero.cd_polar"
    );
    assert_eq!(
        build_error("s_ref_m2 = 1.0\n[cd_polar]\noswald_e = 0.8\n").key_path,
        "aero.b_ref_m"
    );
    assert_eq!(
        build_error("s_ref_m2 = 1.0\nmach_limit = 0.9\n").key_path,
        "aero.mach_limit"
    );
    assert_eq!(
        build_error("s_ref_m2 = 1.0\nmach_correction = \"prandtl_glauert\"\nmach_limit = 1.2\n")
            .key_path,
        "aero.mach_limit"
    );
}

#[test]
fn unknown_keys_and_malformed_tables_fail_to_parse() {
    // Lift has no p term: `cl_p` is a typo for the roll damping `croll_p`, never accepted.
    for text in [
        "s_ref_m2 = 1.0\ncl_p = -0.4\n",
        "s_ref_m2 = 1.0\ncd = 0.1\n",
        "s_ref_m2 = 1.0\ncl0 = { alpha = [0, 1], value = [0, 1] }\n",
        "s_ref_m2 = 1.0\ncl0 = { alpha_deg = [0, 1] }\n",
        "s_ref_m2 = 1.0\ncl0 = { alpha_deg = [0, 1], mach = [0, 1], value = [0, 1] }\n",
        "s_ref_m2 = 1.0\ncl0 = \"0.3\"\n",
    ] {
        assert!(
            toml::from_str::<AeroConfig>(text).is_err(),
            "accepted: {text}"
        );
    }
}

/// A stabilator deflection adds `cl_stabilator ds` to CL and `cm_stabilator ds` to Cm
/// (the model's equations, src/aero/mod.rs), and nothing to the lateral coefficients; here
/// Stengel's business-jet values (FLIGHT AeroModelMach.m: CLdS 1.08, CmdS -2.291 per rad) at
/// one flight condition. Tolerance 1e-12: the sums are exact but for rounding.
#[test]
fn a_stabilator_deflection_adds_its_own_lift_and_pitching_moment() {
    let m = model(
        "s_ref_m2 = 21.5\nb_ref_m = 10.4\ncbar_ref_m = 2.14\nforce_axes = \"stability\"\n\
         moment_axes = \"body\"\ncl0 = 0.1095\ncl_alpha = 5.6575\ncm_alpha = -1.231\n\
         cl_elevator = 0.5774\ncm_elevator = -1.398\n\
         cl_stabilator = 1.08\ncm_stabilator = -2.291\n",
    );
    let input = flight(from_alpha_beta(100.0, 0.05, 0.0), Vec3::zeros(), 1.0);
    let base = aero::forces(&m, &input);
    let mut deflected = input;
    deflected.deflections.stabilator_rad = 0.02;
    let out = aero::forces(&m, &deflected);
    assert!(
        (out.cl - base.cl - 1.08 * 0.02).abs() < 1e-12,
        "CL {}",
        out.cl
    );
    assert!(
        (out.cm - base.cm + 2.291 * 0.02).abs() < 1e-12,
        "Cm {}",
        out.cm
    );
    assert_eq!((out.cy, out.croll, out.cn), (base.cy, base.croll, base.cn));
}
