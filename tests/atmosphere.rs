//! The atmosphere and wind models against their references: the JSBSim US-1976 oracle
//! (`tests/data/oracles/isa_us1976_jsbsim.csv`, see the README there), published US-1976
//! table values (NOAA-S/T 76-1562, Table I), MIL-F-8785C (Dryden turbulence, discrete gust)
//! and NESC check case 8 (NASA/TM-2015-218675, wind shear).

use sixdof::atmosphere::{
    self, DrydenParameters, GustConfig, Severity, TurbulenceConfig, Wind, WindConfig, WindInput,
    geometric_from_geopotential, geopotential_from_geometric, us1976,
};
use sixdof::frames::Vec3;
use sixdof::units::{M_PER_FT, MPS_PER_KT};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Rows of the oracle: alt_geometric_m, alt_geopotential_m, temp_k, press_pa, rho_kgpm3,
/// sound_mps.
fn oracle_rows() -> Vec<[f64; 6]> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/oracles/isa_us1976_jsbsim.csv"
    );
    let text = std::fs::read_to_string(path).expect("oracle CSV");
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "alt_geometric_m,alt_geopotential_m,temp_k,press_pa,rho_kgpm3,sound_mps"
    );
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect()
}

/// JSBSim 1.3.3 FGStandardAtmosphere at 39 altitudes from 0 to 86 km, incl. every layer top.
/// Tolerances: T, p, rho 1e-4 relative, a 1e-5. JSBSim's own constants differ from the
/// standard's (p0 = 101325.5 Pa, M = 28.9645 g/mol), which the oracle README bounds at 4e-5
/// (p, rho) and 2e-6 (a); the tolerances leave a factor 2.5-5 over that and are still ~100x
/// tighter than any error in a layer constant or the geopotential conversion would give.
#[test]
fn us1976_matches_the_jsbsim_oracle_at_all_39_altitudes() {
    let rows = oracle_rows();
    assert_eq!(rows.len(), 39);
    let mut max = [0.0_f64; 5]; // H, T, p, rho, a
    for r in &rows {
        let air = us1976(r[0], 0.0);
        let e = [
            (geopotential_from_geometric(r[0]) - r[1]).abs(),
            rel(air.temperature_k, r[2]),
            rel(air.pressure_pa, r[3]),
            rel(air.density_kgpm3, r[4]),
            rel(air.speed_of_sound_mps, r[5]),
        ];
        for k in 0..5 {
            max[k] = max[k].max(e[k]);
        }
        assert!(e[0] < 1e-6, "H at z = {} m: {} m off", r[0], e[0]);
        assert!(e[1] < 1e-4, "T at z = {} m: {:e}", r[0], e[1]);
        assert!(e[2] < 1e-4, "p at z = {} m: {:e}", r[0], e[2]);
        assert!(e[3] < 1e-4, "rho at z = {} m: {:e}", r[0], e[3]);
        assert!(e[4] < 1e-5, "a at z = {} m: {:e}", r[0], e[4]);
    }
    println!(
        "max vs JSBSim oracle: H {:.2e} m, T {:.2e}, p {:.2e}, rho {:.2e}, a {:.2e} (relative)",
        max[0], max[1], max[2], max[3], max[4]
    );
}

/// US-1976 Table I (and Table 4 for the layer bases), geopotential altitudes: the printed
/// values have 5 significant digits, so the tolerance is half a unit of the last printed digit.
#[test]
fn us1976_reproduces_published_table_values() {
    // (H m, T K, p Pa, half unit of the last printed digit of p)
    let table = [
        (0.0, 288.15, 101_325.0, 0.5),
        (11_000.0, 216.65, 22_632.0, 0.5),
        (20_000.0, 216.65, 5_474.9, 0.05),
        (32_000.0, 228.65, 868.02, 0.005),
        (47_000.0, 270.65, 110.91, 0.005),
        (51_000.0, 270.65, 66.939, 0.0005),
        (71_000.0, 214.65, 3.9564, 0.00005),
        (84_852.0, 186.946, 0.37338, 0.000005),
    ];
    for (h, t, p, tol) in table {
        let air = us1976(geometric_from_geopotential(h), 0.0);
        assert!((air.temperature_k - t).abs() < 1e-9, "T at H = {h}");
        assert!(
            (air.pressure_pa - p).abs() < tol,
            "p at H = {h}: {}",
            air.pressure_pa
        );
    }
    let sea = us1976(0.0, 0.0);
    // Table I sea level: rho 1.2250 kg/m^3, a 340.29 m/s, mu 1.7894e-5 Pa s.
    assert!((sea.density_kgpm3 - 1.2250).abs() < 0.00005);
    assert!((sea.speed_of_sound_mps - 340.29).abs() < 0.005);
    assert!((sea.viscosity_pas - 1.7894e-5).abs() < 0.00005e-5);
    // Table I, 11 km geopotential: mu 1.4216e-5 Pa s.
    let tropopause = us1976(geometric_from_geopotential(11_000.0), 0.0);
    assert!((tropopause.viscosity_pas - 1.4216e-5).abs() < 0.00005e-5);
    // Table I, 86 km geometric: p 3.7338e-1 Pa, rho 6.958e-6 kg/m^3.
    let top = us1976(86_000.0, 0.0);
    assert!((top.pressure_pa - 0.37338).abs() < 0.000005);
    assert!((top.density_kgpm3 - 6.958e-6).abs() < 0.0005e-6);
}

/// ISA + 15 K (JSBSim convention): at sea level T = 303.15 K, pressure unchanged, density
/// scaled by 288.15 / 303.15 (gas law at constant p); a and mu follow the new T. Round-off
/// tolerance 1e-12.
#[test]
fn isa_plus_15_k_warms_the_air_at_constant_pressure() {
    let std = us1976(0.0, 0.0);
    let hot = us1976(0.0, 15.0);
    assert!((hot.temperature_k - 303.15).abs() < 1e-12);
    assert_eq!(hot.pressure_pa, std.pressure_pa);
    assert!(rel(hot.density_kgpm3, std.density_kgpm3 * 288.15 / 303.15) < 1e-12);
    assert!(
        rel(
            hot.speed_of_sound_mps,
            std.speed_of_sound_mps * (303.15_f64 / 288.15).sqrt()
        ) < 1e-12
    );
    // the same holds aloft: p at a given altitude does not depend on the offset
    let (a, b) = (us1976(5_000.0, 0.0), us1976(5_000.0, -20.0));
    assert_eq!(a.pressure_pa, b.pressure_pa);
    assert!((b.temperature_k - (a.temperature_k - 20.0)).abs() < 1e-12);
}

/// Still air at -10 km, 0 and 100 km (clamped beyond -5/86 km): everything finite and > 0.
#[test]
fn us1976_is_finite_at_minus_10_0_and_100_km() {
    for z in [-10_000.0, 0.0, 100_000.0] {
        for dt in [0.0, 30.0, -60.0] {
            let a = us1976(z, dt);
            for v in [
                a.temperature_k,
                a.pressure_pa,
                a.density_kgpm3,
                a.speed_of_sound_mps,
                a.viscosity_pas,
            ] {
                assert!(v.is_finite() && v > 0.0, "z = {z}, dT = {dt}: {a:?}");
            }
        }
    }
}

/// NESC check case 8 (NASA/TM-2015-218675): east wind linear in altitude, 70 ft/s at
/// 30,000 ft to -20 ft/s at 0 ft, so 25 ft/s at 15,000 ft. Written as a scenario would,
/// in SI. Tolerance 1e-12 m/s (ft conversion round-off).
#[test]
fn shear_reproduces_nesc_case_8_profile() {
    let cfg: WindConfig = toml::from_str(
        "[shear]\n\
         ref_alt_agl_m = 9144.0\n\
         wind_at_ref_ned_mps = [0.0, 21.336, 0.0]\n\
         wind_at_ground_ned_mps = [0.0, -6.096, 0.0]\n",
    )
    .unwrap();
    cfg.validate().unwrap();
    let wind = Wind::new(&cfg, 0);
    for (alt_ft, east_ftps) in [(0.0, -20.0), (15_000.0, 25.0), (30_000.0, 70.0)] {
        let w = wind.wind_ned(alt_ft * M_PER_FT);
        assert!(
            (w.y - east_ftps * M_PER_FT).abs() < 1e-12,
            "{alt_ft} ft: {w}"
        );
        assert_eq!((w.x, w.z), (0.0, 0.0));
    }
}

/// The shear adds to the steady wind and extrapolates linearly above the reference.
#[test]
fn shear_adds_to_steady_wind_and_extrapolates() {
    let cfg: WindConfig = toml::from_str(
        "steady_ned_mps = [1.0, 0.0, 0.0]\n\
         [shear]\nref_alt_agl_m = 100.0\nwind_at_ref_ned_mps = [0.0, 10.0, 0.0]\n",
    )
    .unwrap();
    let wind = Wind::new(&cfg, 0);
    assert_eq!(wind.wind_ned(0.0), Vec3::new(1.0, 0.0, 0.0));
    assert!((wind.wind_ned(200.0) - Vec3::new(1.0, 20.0, 0.0)).norm() < 1e-12);
}

/// A time-based 1 - cosine gust (MIL-F-8785C 3.7.4 shape, full pulse): zero before the start
/// and after the end, the full amplitude in the middle, and (A/2)(1 - cos(2 pi t/len)) in
/// between (1e-12 relative: same formula, round-off only).
#[test]
fn gust_is_a_one_minus_cosine_pulse_in_time() {
    let amp = [2.0, -1.0, -5.0];
    let cfg = WindConfig {
        gust: Some(GustConfig {
            start_s: 10.0,
            duration_s: Some(4.0),
            length_m: None,
            amplitude_ned_mps: amp,
        }),
        ..WindConfig::default()
    };
    cfg.validate().unwrap();
    let mut wind = Wind::new(&cfg, 0);
    let dt = 0.01;
    let amp = Vec3::from(amp);
    let mut peak = Vec3::zeros();
    for k in 0..2000 {
        let t = k as f64 * dt;
        wind.update(&WindInput {
            t_s: t,
            dt_s: dt,
            alt_agl_m: 100.0,
            airspeed_mps: 20.0,
            heading_rad: 0.0,
        });
        let w = wind.wind_ned(100.0);
        if !(10.0..=14.0).contains(&t) {
            assert_eq!(w, Vec3::zeros(), "t = {t}");
        } else {
            let expect = amp * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * (t - 10.0) / 4.0).cos());
            assert!(
                (w - expect).norm() <= 1e-12 * amp.norm(),
                "t = {t}: {w} vs {expect}"
            );
        }
        if w.norm() > peak.norm() {
            peak = w;
        }
        if k == 1200 {
            // t = 12 s, the middle of the gust
            assert!((w - amp).norm() < 1e-12, "middle: {w}");
        }
    }
    assert!((peak - amp).norm() < 1e-12);
    // a quarter of the way through: half the amplitude
    assert!((atmosphere::one_minus_cosine(1.0, 4.0) - 0.5).abs() < 1e-15);
}

/// Dryden run: `n` steps at `dt`, returns the turbulence (NED, heading 0: u = north,
/// v = east, w = down, no mean wind).
fn dryden_run(cfg: TurbulenceConfig, seed: u64, n: usize, dt: f64, v: f64, h: f64) -> Vec<Vec3> {
    let mut wind = Wind::new(
        &WindConfig {
            turbulence: Some(cfg),
            ..WindConfig::default()
        },
        seed,
    );
    (1..=n)
        .map(|k| {
            wind.update(&WindInput {
                t_s: k as f64 * dt,
                dt_s: dt,
                alt_agl_m: h,
                airspeed_mps: v,
                heading_rad: 0.0,
            });
            wind.wind_ned(h)
        })
        .collect()
}

fn std_dev(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Sample autocorrelation coefficient at a lag of `k` samples.
fn autocorrelation(x: &[f64], k: usize) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let var: f64 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let cov: f64 = (0..n - k)
        .map(|i| (x[i] - mean) * (x[i + k] - mean))
        .sum::<f64>()
        / (n - k) as f64;
    cov / var
}

/// MIL-F-8785C Dryden, moderate, 100 ft above ground, 200 m/s, 2,000 s at 100 Hz:
/// * sample standard deviations of u, v, w within 10 % of the specified sigma (u: 1.716 x
///   sigma_w at this height, w: 0.1 W20 = 3 kt). Correlation times are T_u = L_u/V = 0.77 s
///   and T_w = 0.15 s, so the run holds ~2,600 (u) to ~13,000 (w) correlation times and the
///   standard error of the sample sigma is ~1.4 % (u) to ~0.6 % (w): 10 % is > 7 SE;
/// * the autocorrelation of u at lag L_u/V equals exp(-1) (first-order spectrum) within
///   0.06, and of w at lag L_w/V equals (1 - 1/2) exp(-1) = 0.184 (Dryden second-order
///   spectrum) within 0.04. Over 40 seeds the error of the u value had a standard deviation
///   of 0.014 (Bartlett's formula: 0.015) and a worst case of 0.034, the w value a worst case
///   of 0.017; both tolerances are > 4 SE and still reject a scale length wrong by 25 %
///   (which moves either value by ~0.08).
#[test]
fn dryden_reproduces_mil_spec_sigma_and_correlation() {
    let (dt, v, h) = (0.01, 200.0, 100.0 * M_PER_FT);
    let cfg = TurbulenceConfig {
        severity: Severity::Moderate,
        ..TurbulenceConfig::default()
    };
    let spec = DrydenParameters::mil_f_8785c(Severity::Moderate, None, h);
    assert!((spec.sigma_uvw_mps[2] - 3.0 * MPS_PER_KT).abs() < 1e-12);
    let samples = dryden_run(cfg, 42, 200_000, dt, v, h);
    let u: Vec<f64> = samples.iter().map(|s| s.x).collect();
    let vv: Vec<f64> = samples.iter().map(|s| s.y).collect();
    let w: Vec<f64> = samples.iter().map(|s| s.z).collect();
    let ratio = [
        std_dev(&u) / spec.sigma_uvw_mps[0],
        std_dev(&vv) / spec.sigma_uvw_mps[1],
        std_dev(&w) / spec.sigma_uvw_mps[2],
    ];
    println!("Dryden sigma ratio (sample / spec) u, v, w: {ratio:.4?}");
    for (i, r) in ratio.iter().enumerate() {
        assert!((r - 1.0).abs() < 0.10, "component {i}: ratio {r}");
    }
    let lag_u = (spec.length_uvw_m[0] / v / dt).round() as usize;
    let tau_u = lag_u as f64 * dt * v / spec.length_uvw_m[0];
    let rho_u = autocorrelation(&u, lag_u);
    let lag_w = (spec.length_uvw_m[2] / v / dt).round() as usize;
    let tau_w = lag_w as f64 * dt * v / spec.length_uvw_m[2];
    let rho_w = autocorrelation(&w, lag_w);
    println!(
        "Dryden autocorrelation u at {lag_u} samples: {rho_u:.4} (expect {:.4}); \
         w at {lag_w} samples: {rho_w:.4} (expect {:.4})",
        (-tau_u).exp(),
        (1.0 - tau_w / 2.0) * (-tau_w).exp()
    );
    assert!((rho_u - (-tau_u).exp()).abs() < 0.06);
    assert!((rho_w - (1.0 - tau_w / 2.0) * (-tau_w).exp()).abs() < 0.04);
}

/// The Dryden autocorrelation of MIL-F-8785C 3.7.2.2 at a lag of `x` = tau / T (T = L / V),
/// the Fourier pair of the spectra of src/atmosphere/turbulence.rs: the first-order
/// longitudinal form exp(-x) (u, axis 0), the second-order lateral and vertical form
/// (1 - x/2) exp(-x) (v and w, axes 1 and 2), which crosses zero at x = 2.
fn dryden_correlation(axis: usize, x: f64) -> f64 {
    let x = x.abs();
    if axis == 0 {
        (-x).exp()
    } else {
        (1.0 - 0.5 * x) * (-x).exp()
    }
}

/// Bartlett's large-sample standard deviation of the sample autocorrelation r_k of `n`
/// samples of a process whose autocorrelation is `rho` (M. S. Bartlett, Suppl. J. R.
/// Statist. Soc. 8, 1946, p. 27; as Box & Jenkins, "Time Series Analysis", chapter 2, give it):
/// var r_k = (1/n) sum_m [rho_m^2 + rho_(m+k) rho_(m-k) - 4 rho_k rho_m rho_(m-k) +
/// 2 rho_k^2 rho_m^2], summed while rho lives (here to 40 correlation times `t_samples`
/// past the lag, where the Dryden forms are below 1e-16).
fn bartlett_sd(rho: impl Fn(i64) -> f64, k: i64, n: usize, t_samples: f64) -> f64 {
    let m_max = k + (40.0 * t_samples).ceil() as i64;
    let rk = rho(k);
    let var: f64 = (-m_max..=m_max)
        .map(|m| {
            let rm = rho(m);
            rm * rm + rho(m + k) * rho(m - k) - 4.0 * rk * rm * rho(m - k) + 2.0 * rk * rk * rm * rm
        })
        .sum();
    (var / n as f64).sqrt()
}

/// Sample cross-correlation coefficient of `x` and `y` at a lag of `k` samples (y later).
fn cross_correlation(x: &[f64], y: &[f64], k: i64) -> f64 {
    let n = x.len();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
    let (mx, my) = (mean(x), mean(y));
    let sd = |v: &[f64], m: f64| (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (i0, j0) = if k >= 0 {
        (0, k as usize)
    } else {
        ((-k) as usize, 0)
    };
    let len = n - k.unsigned_abs() as usize;
    let cov = (0..len)
        .map(|i| (x[i0 + i] - mx) * (y[j0 + i] - my))
        .sum::<f64>()
        / len as f64;
    cov / (sd(x, mx) * sd(y, my))
}

/// The two heights of the correlation tests: MIL-F-8785C's low-altitude model, where
/// L_u = L_v = h / (0.177 + 0.000823 h)^1.2 and L_w = h (h in ft), so the lateral scale
/// length is 5.05 times the vertical one at 100 ft (505 ft against 100 ft) and 1.89 times
/// at 500 ft (944 ft against 500 ft); the light severity, a sample every 0.02 s at 50 m/s
/// for 20,000 s (10^6 samples: 3,500 to 33,000 correlation times T = L/V), a seed each.
const CORRELATION_HEIGHTS_FT: [(f64, u64); 2] = [(100.0, 26), (500.0, 27)];
const CORRELATION_RUN: (usize, f64, f64) = (1_000_000, 0.02, 50.0);

/// The turbulence u, v, w (north, east, down at heading 0 in a calm) at `h_ft` and its
/// MIL-F-8785C parameters.
fn correlation_run(h_ft: f64, seed: u64) -> ([Vec<f64>; 3], DrydenParameters) {
    let (n, dt, v) = CORRELATION_RUN;
    let h = h_ft * M_PER_FT;
    let spec = DrydenParameters::mil_f_8785c(Severity::Light, None, h);
    let samples = dryden_run(TurbulenceConfig::default(), seed, n, dt, v, h);
    let axes = [0, 1, 2].map(|i| samples.iter().map(|s| s[i]).collect::<Vec<f64>>());
    (axes, spec)
}

/// The autocorrelation of each component at lags of 1/2, 1, 2 and 3 of its own correlation
/// time T = L/V is the MIL-F-8785C form of that component ([`dryden_correlation`]) with its
/// own scale length: u's exp(-tau/T_u), v's (1 - tau/2T_v) exp(-tau/T_v) with L_v, w's with
/// L_w, at two heights where L_v and L_w differ (by 5.05x and 1.89x). Tolerance: 4.5
/// standard errors of the sample autocorrelation (Bartlett's formula on the expected form
/// and the 10^6 samples: 0.003 for w at 100 ft and tau = T/2 to 0.017 for u at 500 ft and
/// 3 T), a chance of 7e-6 per value for a correct model (over 20 other seeds the 480
/// errors had an RMS of 0.99 standard errors and a worst of 3.0); the seeds are fixed, so
/// the test is deterministic. A v filtered with L_w moves v's value at tau = T_v to that of
/// tau/T = 5.05 or 1.89 (0.184 -> -0.01 or 0.008), 14 standard errors and more.
#[test]
fn dryden_autocorrelation_of_u_v_w_has_the_mil_spec_form_and_scale_length_of_each_axis() {
    let (n, dt, v) = CORRELATION_RUN;
    let mut off = Vec::new();
    for (h_ft, seed) in CORRELATION_HEIGHTS_FT {
        let (axes, spec) = correlation_run(h_ft, seed);
        let l = spec.length_uvw_m;
        assert!(
            l[1] > 1.8 * l[2],
            "at {h_ft} ft L_v {} m, L_w {} m",
            l[1],
            l[2]
        );
        assert_eq!(l[0], l[1], "MIL-F-8785C low altitude: L_u = L_v");
        for axis in 0..3 {
            let t_samples = l[axis] / v / dt;
            let rho = |m: i64| dryden_correlation(axis, m as f64 / t_samples);
            let mut worst: f64 = 0.0;
            for x in [0.5, 1.0, 2.0, 3.0] {
                let k = (x * t_samples).round() as i64;
                let r = autocorrelation(&axes[axis], k as usize);
                let sd = bartlett_sd(rho, k, n, t_samples);
                let z = (r - rho(k)) / sd;
                worst = worst.max(z.abs());
                println!(
                    "Dryden {h_ft} ft axis {}: L {:.1} m, lag {k} samples (tau/T {:.3}): \
                     r {r:.4}, MIL-F-8785C {:.4}, error {:+.4} = {z:+.2} SE (SE {sd:.4})",
                    ["u", "v", "w"][axis],
                    l[axis],
                    k as f64 / t_samples,
                    rho(k),
                    r - rho(k)
                );
                if z.abs() >= 4.5 {
                    off.push(format!(
                        "{h_ft} ft, axis {axis}, tau/T {x}: r {r:.4} against {:.4} ({z:+.2} SE)",
                        rho(k)
                    ));
                }
            }
            println!("Dryden {h_ft} ft axis {axis}: worst |error| {worst:.2} SE");
        }
    }
    assert!(
        off.is_empty(),
        "not the MIL-F-8785C forms:\n{}",
        off.join("\n")
    );
}

/// The three components are independent processes (each filter has its own white noise):
/// the cross-correlation of every pair (uv, uw, vw) at lags 0 and +-T of the pair's shorter
/// correlation time is zero within 4.5 standard errors, the large-sample standard error of
/// the cross-correlation of two independent series, sqrt(sum_m rho_x(m) rho_y(m) / n)
/// (M. S. Bartlett, J. R. Statist. Soc. 98, 1935, p. 536; Box & Jenkins, "Time Series
/// Analysis", on the estimated cross-correlation function): 0.005 to 0.015 here.
#[test]
fn dryden_components_are_uncorrelated_with_each_other() {
    let (n, dt, v) = CORRELATION_RUN;
    let mut correlated = Vec::new();
    for (h_ft, seed) in CORRELATION_HEIGHTS_FT {
        let (axes, spec) = correlation_run(h_ft, seed);
        let t = spec.length_uvw_m.map(|l| l / v / dt);
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let m_max = (40.0 * t[a].max(t[b])).ceil() as i64;
            let sum: f64 = (-m_max..=m_max)
                .map(|m| {
                    dryden_correlation(a, m as f64 / t[a]) * dryden_correlation(b, m as f64 / t[b])
                })
                .sum();
            let sd = (sum / n as f64).sqrt();
            let k = t[a].min(t[b]).round() as i64;
            for lag in [-k, 0, k] {
                let r = cross_correlation(&axes[a], &axes[b], lag);
                println!(
                    "Dryden {h_ft} ft axes {a}{b} lag {lag}: cross-correlation {r:+.4} ({:+.2} SE, SE {sd:.4})",
                    r / sd
                );
                if (r / sd).abs() >= 4.5 {
                    correlated.push(format!("{h_ft} ft, axes {a} and {b}, lag {lag}: {r:+.4}"));
                }
            }
        }
    }
    assert!(correlated.is_empty(), "{}", correlated.join("\n"));
}

/// Medium/high altitude (10,000 ft, severe: Fig. 7 between 7,500 and 15,000 ft,
/// 23.6 - 1.5/3 = 23.1 ft/s; L = 1750 ft) with explicit overrides off; sigma within 10 %
/// over 2,000 s at 250 m/s (T = 2.1 s, ~950 correlation times, SE ~2.3 %).
#[test]
fn dryden_high_altitude_sigma_matches_fig_7() {
    let (dt, v, h) = (0.01, 250.0, 10_000.0 * M_PER_FT);
    let cfg = TurbulenceConfig {
        severity: Severity::Severe,
        ..TurbulenceConfig::default()
    };
    let spec = DrydenParameters::mil_f_8785c(Severity::Severe, None, h);
    assert!((spec.sigma_uvw_mps[0] - 23.1 * M_PER_FT).abs() < 1e-9);
    let samples = dryden_run(cfg, 7, 200_000, dt, v, h);
    let u: Vec<f64> = samples.iter().map(|s| s.x).collect();
    let w: Vec<f64> = samples.iter().map(|s| s.z).collect();
    let ratio = [
        std_dev(&u) / spec.sigma_uvw_mps[0],
        std_dev(&w) / spec.sigma_uvw_mps[2],
    ];
    println!("Dryden high-altitude sigma ratio u, w: {ratio:.4?}");
    assert!(ratio.iter().all(|r| (r - 1.0).abs() < 0.10), "{ratio:?}");
}

/// Explicit sigma and length overrides are used as given (sigma within 10 %, as above:
/// L = 50 m at 50 m/s gives T = 1 s, 2,000 correlation times in 2,000 s).
#[test]
fn dryden_overrides_replace_the_mil_spec_values() {
    let cfg = TurbulenceConfig {
        sigma_mps: Some([1.0, 2.0, 0.5]),
        length_m: Some([50.0, 50.0, 50.0]),
        ..TurbulenceConfig::default()
    };
    let samples = dryden_run(cfg, 9, 200_000, 0.01, 50.0, 3000.0);
    let s = [
        std_dev(&samples.iter().map(|s| s.x).collect::<Vec<_>>()),
        std_dev(&samples.iter().map(|s| s.y).collect::<Vec<_>>()),
        std_dev(&samples.iter().map(|s| s.z).collect::<Vec<_>>()),
    ];
    println!("Dryden override sigma u, v, w: {s:.4?} (spec 1, 2, 0.5)");
    for (got, want) in s.iter().zip([1.0, 2.0, 0.5]) {
        assert!((got / want - 1.0).abs() < 0.10, "{got} vs {want}");
    }
}

/// Same seed: bit-identical sequence; different seed: a different one.
#[test]
fn dryden_sequence_is_reproducible_from_the_seed() {
    let cfg = TurbulenceConfig::default();
    let a = dryden_run(cfg, 1234, 1000, 0.004, 30.0, 50.0);
    let b = dryden_run(cfg, 1234, 1000, 0.004, 30.0, 50.0);
    let c = dryden_run(cfg, 1235, 1000, 0.004, 30.0, 50.0);
    assert_eq!(a, b);
    assert!(a.iter().zip(&c).all(|(x, y)| x != y));
}

/// Never NaN: every part of the wind at -10 km, 0 and 100 km above ground, at airspeed 0,
/// and with NaN/inf inputs to update (the model's state must survive them).
#[test]
fn wind_is_finite_at_extreme_altitudes_and_zero_airspeed() {
    let cfg: WindConfig = toml::from_str(
        "steady_ned_mps = [3.0, -2.0, 0.0]\n\
         [shear]\nref_alt_agl_m = 9144.0\nwind_at_ref_ned_mps = [0.0, 21.336, 0.0]\n\
         [turbulence]\nseverity = \"severe\"\n\
         [gust]\nstart_s = 0.5\nlength_m = 10.0\namplitude_ned_mps = [0.0, 0.0, 3.0]\n",
    )
    .unwrap();
    cfg.validate().unwrap();
    let mut wind = Wind::new(&cfg, 5);
    let mut t = 0.0;
    for h in [-10_000.0, 0.0, 100_000.0] {
        for v in [0.0, f64::NAN, f64::INFINITY, -5.0, 40.0] {
            for _ in 0..50 {
                t += 0.01;
                wind.update(&WindInput {
                    t_s: t,
                    dt_s: 0.01,
                    alt_agl_m: h,
                    airspeed_mps: v,
                    heading_rad: f64::NAN,
                });
                let w = wind.wind_ned(h);
                assert!(w.iter().all(|c| c.is_finite()), "h = {h}, V = {v}: {w}");
            }
        }
    }
    // NaN altitude and dt in update do not poison the state.
    wind.update(&WindInput {
        t_s: f64::NAN,
        dt_s: f64::NAN,
        alt_agl_m: f64::NAN,
        airspeed_mps: f64::NAN,
        heading_rad: f64::NAN,
    });
    wind.update(&WindInput {
        t_s: t + 0.01,
        dt_s: 0.01,
        alt_agl_m: 10.0,
        airspeed_mps: 10.0,
        heading_rad: 0.0,
    });
    assert!(wind.wind_ned(10.0).iter().all(|c| c.is_finite()));
}
