//! Cost of each model of a step, one at a time, at the trimmed cruise of the shipped Cessna
//! 172 (1500 m, 55 m/s, steady wind and moderate Dryden turbulence) and the quadx hover:
//! the atmosphere, the wind and turbulence, the aerodynamics, the propulsion (the forces of
//! one derivative evaluation, and the once-per-step shaft update of the power-driven
//! propeller), the ground contact (the Cessna at rest on its gear), the equations of motion,
//! each sensor (amortised per physics step: a sensor sampled at 10 Hz costs its sample
//! once every 25 steps) and the auxiliary outputs. A derivative evaluation is atmosphere +
//! wind lookup + aero + propulsion forces + ground (when near it) + EOM; RK4 does four per
//! step, AB2 one.
//!
//! Run: `cargo bench --bench models`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use sixdof::aero::{self, AeroInput};
use sixdof::atmosphere::{self, WindInput};
use sixdof::dynamics::eom::{self, Wrench};
use sixdof::ground::{self, GroundCommands, GroundState};
use sixdof::propulsion::PropulsionInput;
use sixdof::sensors::{Airspeed, Baro, Gps, Imu, Mag, TrueState};
use sixdof::sim::World;
use std::hint::black_box;

const DT_S: f64 = 1.0 / 250.0;

/// The trimmed world of the shared helper, one step on (so every model has a previous
/// step's state to start from).
fn trimmed_world(airframe: &str, airspeed: Option<f64>, wind: &str) -> World {
    let (mut world, channels) = common::trimmed_world(airframe, airspeed, wind);
    world.step(&channels, true);
    world
}

fn true_state(world: &World) -> TrueState {
    let a = world.evaluate_auxiliary();
    TrueState {
        time_s: world.time_s(),
        position: a.geodetic,
        velocity_ned: a.velocity_ned_mps,
        attitude: a.attitude_ned,
        omega_b: world.state().omega_b,
        omega_dot_b: a.omega_dot_b,
        specific_force_b: a.specific_force_b,
        air_velocity_b: a.air_velocity_b,
        air: a.air,
        height_agl_m: -a.ned_from_home_m.z,
    }
}

fn bench_models(c: &mut Criterion) {
    let wind = "[environment.wind]\nsteady_ned_mps = [3.0, -2.0, 0.0]\n[environment.wind.turbulence]\nseverity = \"moderate\"\n";
    let world = trimmed_world("cessna172", Some(55.0), wind);
    let vehicle = world.vehicle();
    let aux = world.evaluate_auxiliary();
    let alt = world
        .environment()
        .earth
        .altitude(&world.state().position_e);

    c.bench_function("model: atmosphere (US-1976)", |b| {
        b.iter(|| atmosphere::us1976(black_box(alt), 0.0))
    });

    let mut wind = world.environment().wind.clone();
    let mut t = world.time_s();
    c.bench_function(
        "model: wind + Dryden turbulence update (once per step)",
        |b| {
            b.iter(|| {
                t += DT_S;
                wind.update(&WindInput {
                    t_s: t,
                    dt_s: DT_S,
                    alt_agl_m: black_box(1012.0),
                    airspeed_mps: 55.0,
                    heading_rad: 0.0,
                });
            })
        },
    );
    c.bench_function("model: wind lookup (per evaluation)", |b| {
        b.iter(|| wind.wind_ned(black_box(1012.0)))
    });

    let model = vehicle.aero.as_ref().expect("cessna172 has aero");
    let aero_input = aero_input_of(&world);
    c.bench_function("model: aero (cessna172)", |b| {
        b.iter(|| aero::forces(model, black_box(&aero_input)))
    });
    bench_plane_aero(c);

    let prop = &vehicle.propulsors[0];
    let prop_input = PropulsionInput {
        v_air_b: aux.air_velocity_b,
        omega_b: aux.omega_earth_b,
        density_kgpm3: aux.air.density_kgpm3,
        altitude_m: alt,
    };
    let prop_state = world.propulsor_states()[0];
    c.bench_function("model: propulsion forces (cessna172 propeller)", |b| {
        b.iter(|| prop.wrench(black_box(&prop_state), &prop_input))
    });
    let command = world.actuators().motor_command(prop.channel);
    let mut s = prop_state;
    c.bench_function(
        "model: propulsion shaft update (cessna172, once per step)",
        |b| {
            b.iter(|| {
                prop.advance_at(&mut s, black_box(command), true, DT_S, &prop_input);
            })
        },
    );

    let g = vehicle.ground.as_ref().expect("cessna172 has gear");
    let pose = g
        .rest_pose(vehicle.mass.mass_kg, 9.80665)
        .expect("rests on its gear");
    let contact = pose.input(0.0, 0.0, 0.0, 0.0);
    let ground_state = GroundState::anchored_at(g, &contact);
    let cmd = GroundCommands::default();
    c.bench_function("model: ground contact (cessna172 at rest)", |b| {
        b.iter(|| ground::forces(g, &ground_state, black_box(&contact), &cmd))
    });

    let earth = &world.environment().earth;
    let x = *world.state();
    let gravity = earth.gravity_e(&x.position_e);
    let omega_ie = earth.omega_ie_e();
    let wrench = Wrench {
        force_b: aux.specific_force_b * vehicle.mass.mass_kg,
        moment_b: aux.omega_dot_b,
    };
    c.bench_function("model: EOM derivative", |b| {
        b.iter(|| eom::derivative(black_box(&x), &wrench, &vehicle.mass, &gravity, &omega_ie))
    });

    let cfg = &vehicle.sensors;
    let truth = true_state(&world);
    let mut imu = Imu::new(&cfg.imu, 7, DT_S);
    let mut baro = Baro::new(&cfg.baro, 7, DT_S);
    let mut mag = Mag::new(&cfg.mag, 7, DT_S);
    let mut gps = Gps::new(&cfg.gps, 7, DT_S);
    let airspeed_cfg = cfg.airspeed.clone().unwrap_or_default();
    let mut airspeed = Airspeed::new(&airspeed_cfg, 7);
    let mut at = truth;
    c.bench_function("sensor: imu (every step)", |b| {
        b.iter(|| {
            at.time_s += DT_S;
            imu.sample(black_box(&at))
        })
    });
    let mut at = truth;
    c.bench_function("sensor: baro (per step)", |b| {
        b.iter(|| {
            at.time_s += DT_S;
            baro.sample(black_box(&at), DT_S)
        })
    });
    let mut at = truth;
    c.bench_function("sensor: mag (per step)", |b| {
        b.iter(|| {
            at.time_s += DT_S;
            mag.sample(black_box(&at), DT_S)
        })
    });
    let mut at = truth;
    c.bench_function("sensor: airspeed (per step)", |b| {
        b.iter(|| {
            at.time_s += DT_S;
            airspeed.sample(black_box(&at), DT_S)
        })
    });
    let mut at = truth;
    c.bench_function("sensor: gps (per step)", |b| {
        b.iter(|| {
            at.time_s += DT_S;
            gps.step(black_box(&at), DT_S)
        })
    });

    c.bench_function("auxiliary outputs (cessna172, evaluated afresh)", |b| {
        b.iter(|| black_box(&world).evaluate_auxiliary())
    });

    let quad = trimmed_world("quadx", None, "");
    let qaux = quad.evaluate_auxiliary();
    let rotors = &quad.vehicle().propulsors;
    let rotor_states = quad.propulsor_states();
    let rotor_input = PropulsionInput {
        v_air_b: qaux.air_velocity_b,
        omega_b: qaux.omega_earth_b,
        density_kgpm3: qaux.air.density_kgpm3,
        altitude_m: quad.environment().earth.altitude(&quad.state().position_e),
    };
    c.bench_function("model: propulsion forces (quadx, 4 rotors)", |b| {
        b.iter(|| {
            let mut w = Wrench::default();
            for (p, s) in rotors.iter().zip(rotor_states) {
                w += p.wrench(s, black_box(&rotor_input)).wrench;
            }
            w
        })
    });
}

/// The aerodynamic model's input at `world`'s current state.
fn aero_input_of(world: &World) -> AeroInput<'_> {
    let aux = world.evaluate_auxiliary();
    AeroInput {
        v_air_b: aux.air_velocity_b,
        omega_b: aux.omega_earth_b,
        alpha_dot_rps: 0.0,
        density_kgpm3: aux.air.density_kgpm3,
        speed_of_sound_mps: aux.air.speed_of_sound_mps,
        deflections: world.actuators().deflections(),
        altitude_m: aux.geodetic.alt_m,
        channels: &[],
        surface_rad: world.actuators().surface_deflections_rad(),
    }
}

/// The plane's aerodynamics at its trimmed cruise, in the derivative form and written as
/// functions (tests/data/airframes/plane_functions_aero.toml), the business jet's
/// AeroModelMach functions at its cruise and the imported F-16's (airframes/f16.toml) at
/// the air data of its start (untrimmed: it has no controls yet), each with its
/// registers as the world keeps them.
fn bench_plane_aero(c: &mut Criterion) {
    let text = common::plane_functions::plane_functions_text();
    for (name, world) in [
        (
            "plane, derivatives",
            common::trimmed_world("plane", Some(17.0), "").0,
        ),
        (
            "plane, functions",
            common::trimmed_world_of("plane_functions", &text, Some(17.0)).0,
        ),
        (
            "bizjet, AeroModelMach functions",
            common::trimmed_world("bizjet", Some(98.5), "").0,
        ),
        ("f16, imported DAVE-ML functions", common::f16_world()),
    ] {
        let model = world.vehicle().aero.as_ref().expect("aero");
        let input = aero_input_of(&world);
        let mut registers = model.registers();
        c.bench_function(&format!("model: aero ({name})"), |b| {
            b.iter(|| {
                let air = aero::air_data(&input.v_air_b);
                aero::forces_in(model, black_box(&input), air, &mut registers)
            })
        });
    }
}

criterion_group!(benches, bench_models);
criterion_main!(benches);
