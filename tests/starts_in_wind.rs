//! An airborne start in moving air: the `[initial]` of docs/scenario.md gives either a true
//! airspeed along `alpha_deg` and `beta_deg` ("the wind at the start is added to it") or an
//! Earth-relative `velocity_body_mps`. Either way the wind triangle holds at t = 0, before
//! any step: V_ground = V_air + W (Etkin & Reid, "Dynamics of Flight", 2.4; Stevens & Lewis,
//! "Aircraft Control and Simulation", 2.6), with the air data of the airspeed form exactly
//! as written, V = |V_air|, alpha = atan2(w_air, u_air), beta = asin(v_air / V).
//!
//! Each start is written once and flown through every door into a world: a scenario file
//! (`sixdof fly`), a world file (`sixdof run --world`, held until the autopilot arms) and the
//! typed builder ([`sixdof::sim::WorldBuilder`]). The expected values are computed here from
//! the numbers written (the 3-2-1 direction cosine matrix written out, the wind profile of
//! docs/scenario.md), not from the plant's own frames code. Tolerance 1e-9 (m/s, rad):
//! the quantities are tens of m/s, so a correct start is at the rounding of a few
//! products (~1e-14); a wrong sign of the wind moves them by metres per second.

use sixdof::frames::Vec3;
use sixdof::link::{self, RunConfig};
use sixdof::sim::{World, WorldBuilder, WorldFile};
use std::path::Path;

const TOL: f64 = 1e-9;

/// One airborne start of the plane over home (47.397742, 8.545594) at `alt_m`, home at
/// 488 m: the `[initial]` values, and `air` (the `[environment]` and `[params]` tables).
struct Start {
    name: &'static str,
    alt_m: f64,
    /// `airspeed_mps`, `alpha_deg`, `beta_deg`; or None with `velocity_body_mps` instead.
    airspeed: Option<(f64, f64, f64)>,
    velocity_body_mps: [f64; 3],
    euler_deg: [f64; 3],
    air: &'static str,
    /// The wind (steady + shear) at the start's height above home, NED, m/s, from the
    /// numbers of `air`.
    wind_ned: [f64; 3],
}

const HOME_ALT_M: f64 = 488.0;

impl Start {
    /// The text of the world file (the scenario file adds its airframe and duration).
    fn world_text(&self) -> String {
        let motion = match self.airspeed {
            Some((v, a, b)) => {
                format!("airspeed_mps = {v:?}\nalpha_deg = {a:?}\nbeta_deg = {b:?}\n")
            }
            None => format!("velocity_body_mps = {:?}\n", self.velocity_body_mps),
        };
        format!(
            "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = {:?}\n\
             home_alt_m = {HOME_ALT_M:?}\non_ground = false\n{motion}euler_deg = {:?}\n{}",
            self.alt_m, self.euler_deg, self.air
        )
    }

    /// Body -> NED direction cosine matrix of the 3-2-1 Euler angles, written out
    /// (Stevens & Lewis eq. 1.3-20, transposed), row by row.
    fn body_to_ned(&self) -> [[f64; 3]; 3] {
        let [phi, theta, psi] = self.euler_deg.map(f64::to_radians);
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = psi.sin_cos();
        [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ]
    }

    /// The expected air velocity in body axes and ground velocity NED at t = 0.
    fn expected(&self) -> (Vec3, Vec3) {
        let c = self.body_to_ned();
        let to_ned = |b: Vec3| Vec3::from_fn(|i, _| (0..3).map(|j| c[i][j] * b[j]).sum());
        let to_body = |n: Vec3| Vec3::from_fn(|j, _| (0..3).map(|i| c[i][j] * n[i]).sum());
        let wind = Vec3::from(self.wind_ned);
        match self.airspeed {
            Some((v, a, b)) => {
                let (a, b) = (a.to_radians(), b.to_radians());
                let air_b = Vec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos()) * v;
                (air_b, to_ned(air_b) + wind)
            }
            None => {
                let ground_b = Vec3::from(self.velocity_body_mps);
                (ground_b - to_body(wind), to_ned(ground_b))
            }
        }
    }
}

/// The wind of the shear cases: steady [0.5, 0, 0] plus a shear from [1, 1, 0] at the ground
/// to [6, -9, 0] at 800 m, at 512 m above home: [0.5 + 1 + 5 x 0.64, 1 - 10 x 0.64, 0].
const SHEAR: &str = "[environment.wind]\nsteady_ned_mps = [0.5, 0.0, 0.0]\n\
    [environment.wind.shear]\nref_alt_agl_m = 800.0\nwind_at_ref_ned_mps = [6.0, -9.0, 0.0]\n\
    wind_at_ground_ned_mps = [1.0, 1.0, 0.0]\n";
const SHEAR_AT_512_M: [f64; 3] = [4.7, -5.4, 0.0];

/// 30 m/s north in a 10 m/s wind from the west: 36 m/s through the air if the wind were
/// subtracted instead of added.
#[test]
fn an_airspeed_start_in_a_steady_crosswind_flies_at_the_airspeed_written() {
    check(&Start {
        name: "airspeed, steady crosswind",
        alt_m: 1000.0,
        airspeed: Some((30.0, 0.0, 0.0)),
        velocity_body_mps: [0.0; 3],
        euler_deg: [0.0, 0.0, 0.0],
        air: "[environment.wind]\nsteady_ned_mps = [0.0, 10.0, 0.0]\n",
        wind_ned: [0.0, 10.0, 0.0],
    });
}

/// Angle of attack, sideslip, a banked and pitched attitude and a wind with a vertical
/// part, over the rotating WGS-84 Earth (the velocity is Earth-relative there too).
#[test]
fn an_airspeed_start_with_alpha_beta_and_attitude_in_a_3d_wind_keeps_its_air_data() {
    check(&Start {
        name: "airspeed with alpha and beta, rolled, steady 3-D wind, WGS-84 Earth",
        alt_m: 1000.0,
        airspeed: Some((27.0, 5.0, -3.0)),
        velocity_body_mps: [0.0; 3],
        euler_deg: [12.0, 4.0, 135.0],
        air: "[environment.earth]\nmodel = \"wgs84\"\n\
              [environment.wind]\nsteady_ned_mps = [-4.0, 7.0, 1.5]\n",
        wind_ned: [-4.0, 7.0, 1.5],
    });
}

/// In a shear the wind added is the one at the start's height above home.
#[test]
fn an_airspeed_start_in_a_shear_adds_the_wind_at_its_height() {
    check(&Start {
        name: "airspeed with alpha and beta, in a shear",
        alt_m: 1000.0,
        airspeed: Some((22.0, 3.0, 2.0)),
        velocity_body_mps: [0.0; 3],
        euler_deg: [-8.0, 2.0, 290.0],
        air: SHEAR,
        wind_ned: SHEAR_AT_512_M,
    });
}

/// The steady wind set by `[params]` (SIM_WIND_SPD 12 m/s from SIM_WIND_DIR 240 deg: the
/// air moves towards 60 deg, -12 [cos 240, sin 240] = [6, 6 sqrt 3]) over the shear of
/// [`SHEAR`] without its steady part: the start is relative to the wind the parameters set.
#[test]
fn an_airspeed_start_is_relative_to_the_wind_of_the_sim_wind_parameters() {
    let from = 240f64.to_radians();
    check(&Start {
        name: "airspeed, wind from [params] SIM_WIND_SPD/DIR over a shear",
        alt_m: 1000.0,
        airspeed: Some((25.0, 4.0, 0.0)),
        velocity_body_mps: [0.0; 3],
        euler_deg: [0.0, 3.0, 20.0],
        air: "[environment.wind.shear]\nref_alt_agl_m = 800.0\n\
              wind_at_ref_ned_mps = [6.0, -9.0, 0.0]\n\
              wind_at_ground_ned_mps = [1.0, 1.0, 0.0]\n\
              [params]\nSIM_WIND_SPD = 12.0\nSIM_WIND_DIR = 240.0\n",
        wind_ned: [
            -12.0 * from.cos() + 1.0 + 5.0 * 0.64,
            -12.0 * from.sin() + 1.0 - 10.0 * 0.64,
            0.0,
        ],
    });
}

/// The other form: an Earth-relative velocity in body axes is the velocity over the
/// ground as written, and the air velocity is what the wind leaves of it.
#[test]
fn a_body_velocity_start_in_a_shear_is_the_ground_velocity_and_the_wind_makes_the_airspeed() {
    check(&Start {
        name: "velocity_body_mps in a shear",
        alt_m: 1000.0,
        airspeed: None,
        velocity_body_mps: [28.0, 1.0, 2.0],
        euler_deg: [5.0, 3.0, 200.0],
        air: SHEAR,
        wind_ned: SHEAR_AT_512_M,
    });
}

/// The same start through the three doors: scenario file, world file, builder.
fn worlds(s: &Start) -> Vec<(&'static str, World)> {
    let text = s.world_text();
    let scenario = format!("airframe = \"plane\"\nduration_s = 1.0\n{text}");
    let from_scenario = sixdof::sim::Scenario::from_toml("start.toml", &scenario, Path::new("."))
        .unwrap_or_else(|e| panic!("{}: {e}", s.name))
        .world();

    let dir = std::env::temp_dir().join(format!("sixdof-starts-in-wind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let slug: String = s.name.chars().filter(char::is_ascii_alphanumeric).collect();
    let path = dir.join(format!("{slug}.toml"));
    std::fs::write(&path, &text).unwrap();
    let from_world_file = link::world_for(&RunConfig {
        airframe: "plane".into(),
        world: Some(path.clone()),
        ..RunConfig::default()
    })
    .unwrap_or_else(|e| panic!("{}: {e}", s.name));
    std::fs::remove_file(&path).ok();
    assert!(from_world_file.held(), "an airborne run starts held");

    let file = WorldFile::from_toml("start.toml", &text).unwrap();
    let from_builder = WorldBuilder::new(
        "plane",
        file.initial.expect("every start here writes [initial]"),
    )
    .environment(file.environment)
    .params(file.params)
    .build()
    .unwrap_or_else(|e| panic!("{}: {e}", s.name));
    vec![
        ("scenario file", from_scenario),
        ("world file", from_world_file),
        ("builder", from_builder),
    ]
}

fn close(what: &str, got: Vec3, want: Vec3) {
    let err = (got - want).amax();
    assert!(
        err < TOL,
        "{what}: {got:?}, expected {want:?} (error {err:e})"
    );
}

/// At t = 0 the wind is the one written, the air velocity (body axes) and the air data are
/// the start's, and the velocity over the ground is the air velocity plus the wind, in
/// every door's world.
fn check(s: &Start) {
    let (air_b, ground_ned) = s.expected();
    let tas = air_b.norm();
    let alpha = air_b.z.atan2(air_b.x);
    let beta = (air_b.y / tas).asin();
    if let Some((v, a, b)) = s.airspeed {
        // the expected air data are the written ones
        assert!((tas - v).abs() < 1e-12 && (alpha - a.to_radians()).abs() < 1e-12);
        assert!((beta - b.to_radians()).abs() < 1e-12);
    }
    let mut worst = 0.0f64;
    for (door, w) in worlds(s) {
        assert_eq!(w.time_s(), 0.0);
        let what = |q: &str| format!("{}, {door}: {q}", s.name);
        let a = w.aux();
        close(&what("wind"), a.wind_ned_mps, Vec3::from(s.wind_ned));
        close(&what("air velocity, body"), a.air_velocity_b, air_b);
        close(
            &what("ground velocity, NED"),
            a.velocity_ned_mps,
            ground_ned,
        );
        close(
            &what("ground velocity - wind - air velocity"),
            a.velocity_ned_mps - a.wind_ned_mps,
            a.attitude_ned * a.air_velocity_b,
        );
        let air_data = [
            (a.aero.tas_mps, tas, "true airspeed"),
            (a.aero.alpha_rad, alpha, "alpha"),
            (a.aero.beta_rad, beta, "beta"),
        ];
        for (got, want, q) in air_data {
            let err = (got - want).abs();
            worst = worst.max(err);
            assert!(err < TOL, "{}: {got} vs {want}", what(q));
        }
    }
    eprintln!(
        "{}: TAS {tas:.3} m/s, alpha {:.3} deg, beta {:.3} deg, ground {:.3?} m/s; \
         worst air-data error over the three doors {worst:.2e}",
        s.name,
        alpha.to_degrees(),
        beta.to_degrees(),
        ground_ned.as_slice()
    );
}
