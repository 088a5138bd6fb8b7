//! What the benchmarks share: a world trimmed in steady flight (or hover) over PX4's home,
//! and the plane written as functions (tests/common/plane_functions.rs).

#[path = "../../tests/common/plane_functions.rs"]
pub mod plane_functions;

use sixdof::airframe::Vehicle;
use sixdof::sim::scenario::ScenarioConfig;
use sixdof::sim::trim::{self, TrimRequest};
use sixdof::sim::{Scenario, World};
use std::path::Path;

/// `airframe` trimmed at 1500 m (1012 m above a home at 488 m), at `airspeed` (None:
/// hover), in the `[environment.wind]`-style TOML `wind`; with its effectors settled.
/// Returns the world and the trimmed commands.
pub fn trimmed_world(airframe: &str, airspeed: Option<f64>, wind: &str) -> (World, [f64; 16]) {
    trimmed_world_with(airframe, airspeed, "", wind)
}

/// As [`trimmed_world`], with the scenario's top-level keys `top` (e.g.
/// `integrator = "ab2"`).
pub fn trimmed_world_with(
    airframe: &str,
    airspeed: Option<f64>,
    top: &str,
    wind: &str,
) -> (World, [f64; 16]) {
    let text = format!(
        "airframe = \"{airframe}\"\nduration_s = 1.0\n{top}\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1500.0\nhome_alt_m = 488.0\n[environment]\nseed = 7\n{wind}"
    );
    let s = Scenario::from_toml("<bench>", &text, Path::new(".")).expect("bench scenario");
    trimmed(s.world(), airspeed)
}

/// As [`trimmed_world`] for a vehicle given as airframe text (`airframe` names it).
pub fn trimmed_world_of(
    airframe: &str,
    vehicle_text: &str,
    airspeed: Option<f64>,
) -> (World, [f64; 16]) {
    let vehicle = Vehicle::from_toml(airframe, vehicle_text).expect("bench airframe");
    let text = format!(
        "airframe = \"{airframe}\"\nduration_s = 1.0\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1500.0\nhome_alt_m = 488.0\n"
    );
    let cfg: ScenarioConfig = toml::from_str(&text).expect("bench scenario");
    let s = Scenario::with_airframe(cfg, &vehicle, "<bench>", &|e| {
        panic!("{}: {}", e.key_path, e.message)
    })
    .expect("bench scenario");
    trimmed(s.world(), airspeed)
}

/// `world` trimmed at `airspeed` (None: hover), its effectors settled.
fn trimmed(mut world: World, airspeed: Option<f64>) -> (World, [f64; 16]) {
    let t = trim::trim(
        &world,
        &TrimRequest {
            airspeed_mps: airspeed,
            climb_rad: 0.0,
            turn_rate_rps: 0.0,
            heading_rad: 0.0,
        },
    );
    world.set_initial_state(t.state);
    world.settle_effectors(&t.channels, true);
    (world, t.channels)
}

/// NASA's F-16 as imported (airframes/f16.toml: aerodynamics and mass, no engine yet) in
/// level flight at NESC case 11's condition (10,013 ft over KFFA, 565.7 ft/s, heading 45
/// deg) over the rotating WGS-84 Earth; untrimmed (it has no controls yet).
pub fn f16_world() -> World {
    let text = "airframe = \"airframes/f16.toml\"\nduration_s = 1.0\ndt_s = 0.004\n[initial]\nlat_deg = 36.01916667\nlon_deg = -75.67444444\nalt_m = 3052.0\nairspeed_mps = 172.42\nalpha_deg = 2.65\neuler_deg = [0.0, 2.65, 45.0]\n[environment.earth]\nmodel = \"wgs84\"\n";
    let s = Scenario::from_toml("<bench>", text, Path::new(env!("CARGO_MANIFEST_DIR")))
        .expect("f16 bench scenario");
    let mut world = s.world();
    world.set_sensors_enabled(false);
    world
}
