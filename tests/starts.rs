//! How every built-in airframe starts for an autopilot: on its gear (bizjet), thrown by its
//! catapult (aerosonde), or held in the air until the autopilot arms (`run --world`).

mod common;

use sixdof::launcher::LaunchState;
use sixdof::link::{self, RunConfig};
use sixdof::sim::{CHANNELS, World};

/// Fly a scenario's world with its schedule; `each` sees the world after every step.
fn fly(name: &str, each: impl FnMut(&World)) -> World {
    fly_with(name, |_, _| {}, each)
}

/// As [`fly`], with `control` adjusting the schedule's commands from the world each step.
fn fly_with(
    name: &str,
    mut control: impl FnMut(&World, &mut [f64; CHANNELS]),
    mut each: impl FnMut(&World),
) -> World {
    let s = common::scenario(name);
    let mut world = s.world();
    for _ in 0..s.steps() {
        let t = world.time_s();
        let mut ch = s.commands_at(t);
        control(&world, &mut ch);
        world.step(&ch, s.config.armed);
        each(&world);
    }
    world
}

/// A wings leveller on the aerosonde's ailerons (channel 0, + rolls right): the job of the
/// autopilot's roll loop, since the Aerosonde is spirally unstable (airframes/aerosonde.toml)
/// and its propeller torque rolls it left. Gains: Cl_da = 0.17 at 20-25 m/s gives about
/// 100 rad/s^2 per unit command; 0.5 and 0.1 s give a well-damped roll loop.
fn level_wings(w: &World, ch: &mut [f64; CHANNELS]) {
    let a = w.aux();
    ch[0] = (-0.5 * a.euler.phi_rad - 0.05 * a.omega_earth_b.x).clamp(-1.0, 1.0);
}

/// The bizjet dropped 0.2 m onto its tricycle gear (airframes/bizjet.toml: Learjet track
/// 2.51 m and wheelbase 4.45 m, struts sized for 0.10 m of static compression, zeta 0.7)
/// comes to rest on it: after 20 s the CG moves by less than 1 mm/s and turns by less than
/// 1e-4 rad/s (the struts' slowest mode, 5.5 rad/s at zeta 0.7, decays by e^-77 in 20 s;
/// what is left is the friction bristles' creep-free hold), the three wheel loads add up to
/// the weight to 0.1 % (the residual accelerations times the mass are far below that), and
/// the nose wheel carries the 10 % of the weight the geometry was laid out for (to 1 %:
/// the rest attitude moves the share a little).
#[test]
fn bizjet_dropped_on_its_gear_settles_with_the_wheel_loads_carrying_its_weight() {
    let mut crashed = false;
    let world = fly("airframe_bizjet_gear_drop.toml", |w| {
        crashed |= w.stop().is_some();
    });
    assert!(!crashed, "a 2 m/s drop is no crash: {:?}", world.stop());
    let a = world.aux();
    let speed = a.velocity_ned_mps.norm();
    let rate = a.omega_earth_b.norm();
    assert!(speed < 1e-3, "residual speed {speed:e} m/s");
    assert!(rate < 1e-4, "residual rate {rate:e} rad/s");
    let weight = world.vehicle().mass.mass_kg * a.gravity_mps2;
    let load = world.ground_contact().total_normal_force_n;
    assert!(
        (load / weight - 1.0).abs() < 1e-3,
        "wheel loads {load:.1} N against a weight of {weight:.1} N"
    );
    let g = world.vehicle().ground.as_ref().unwrap();
    let nose = g.contacts.iter().position(|c| c.name == "nose").unwrap();
    let share = world.ground_contact().contacts[nose].normal_force_n / load;
    assert!((share - 0.10).abs() < 0.01, "nose share {share:.4}");
    eprintln!(
        "bizjet at rest: loads {load:.1} N / weight {weight:.1} N = {:.6}, nose {:.2} %, CG {:.4} m up, speed {speed:.2e} m/s",
        load / weight,
        100.0 * share,
        -a.ned_from_home_m.z
    );
}

/// The aerosonde in its cradle, armed at full throttle, is thrown by its catapult
/// (airframes/aerosonde.toml: 450 N for 0.5 s, 15 deg above body x, after PX4's Gazebo catapult
/// plugin) to flying speed, and climbs away with the elevator near its trim and the wings
/// held level ([`level_wings`]):
/// - the launcher fires on the first armed step above the trigger and is done at 0.5 s;
/// - at the end of the stroke the airspeed is above 1.3 x the model's stall speed at home
///   (11.8 m/s, CL_max 2.42 of the stall blend at 1.17 kg/m^3), the margin of FAR 23's
///   take-off safety speed (1.3 V_S);
/// - from then on it never touches the ground again, does not crash, and 20 s after the
///   launch it is more than 30 m up (full throttle climbs at about 2-4 m/s; 30 m is a
///   clear climb, not a bounce).
#[test]
fn aerosonde_catapult_launch_reaches_flying_speed_and_climbs_away() {
    let mut exit_speed = None;
    let mut fired = None;
    let mut touched_after_exit = false;
    let mut lowest_after_exit = f64::INFINITY;
    let world = fly_with("airframe_aerosonde_catapult.toml", level_wings, |w| {
        if fired.is_none() && matches!(w.launch_state(), LaunchState::InLaunch { .. }) {
            fired = Some(w.time_s());
        }
        if exit_speed.is_none() && w.launch_state() == LaunchState::Launched {
            exit_speed = Some((w.time_s(), w.aux().aero.tas_mps));
        }
        if exit_speed.is_some_and(|(t, _)| w.time_s() > t + 2.0) {
            touched_after_exit |= w.ground_contact().weight_on_wheels;
            lowest_after_exit = lowest_after_exit.min(-w.aux().ned_from_home_m.z);
        }
    });
    let fired = fired.expect("the catapult fired");
    assert!(
        fired < 0.01,
        "fired at {fired} s, not on the first armed step"
    );
    let (t_exit, v_exit) = exit_speed.expect("the launch ended");
    assert!(
        (t_exit - fired - 0.5).abs() < 0.01,
        "stroke of {} s",
        t_exit - fired
    );
    let stall = 11.8;
    assert!(
        v_exit > 1.3 * stall,
        "rail exit speed {v_exit:.2} m/s, stall {stall} m/s"
    );
    assert!(world.stop().is_none(), "crashed: {:?}", world.stop());
    assert!(!touched_after_exit, "touched the ground after the launch");
    let height = -world.aux().ned_from_home_m.z;
    assert!(height > 30.0, "{height:.1} m up after 20 s");
    eprintln!(
        "aerosonde: fired at {fired:.3} s, rail exit {v_exit:.2} m/s at {t_exit:.3} s, lowest after exit {lowest_after_exit:.2} m, {height:.1} m up and {:.2} m/s at 20 s",
        world.aux().aero.tas_mps
    );
}

/// Write a world file into a directory of this test process.
fn world_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-starts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// An airborne start of `run --world` is held until the autopilot arms, as JSBSim's
/// `forces/hold-down` holds it: disarmed, the aerosonde at 30 m/s and 1000 m keeps its
/// height and speed exactly (unaccelerated flight: 10 s of held steps move it 300 m
/// north and not at all down, to rounding), the accelerometer reads the force that holds it
/// (1 g up: -g along body z, level), and the first armed step releases it to the full
/// dynamics (throttle off, it decelerates).
#[test]
fn an_airborne_world_file_start_is_held_until_the_autopilot_arms() {
    let path = world_file(
        "held.toml",
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\nhome_alt_m = 488.0\nairspeed_mps = 30.0\n",
    );
    let mut world = link::world_for(&RunConfig {
        airframe: "aerosonde".into(),
        world: Some(path),
        ..RunConfig::default()
    })
    .expect("an airborne aerosonde");
    assert!(world.held());
    let off = [0.0; CHANNELS];
    for _ in 0..2500 {
        world.step(&off, false);
    }
    let a = world.aux();
    assert!(
        (-a.ned_from_home_m.z - 512.0).abs() < 1e-6,
        "{:?}",
        a.ned_from_home_m
    );
    assert!(
        (a.ned_from_home_m.x - 300.0).abs() < 1e-6,
        "{:?}",
        a.ned_from_home_m
    );
    assert!((a.aero.tas_mps - 30.0).abs() < 1e-9);
    let g = a.gravity_mps2;
    assert!(
        (a.specific_force_b.z + g).abs() < 1e-9,
        "{:?}",
        a.specific_force_b
    );
    assert!(a.specific_force_b.xy().norm() < 1e-9);
    assert!(world.held());
    for _ in 0..250 {
        world.step(&off, true);
    }
    assert!(!world.held());
    assert!(world.aux().aero.tas_mps < 29.9, "released: drag slows it");
}
