//! Cost of one physics step: RK4 on a trimmed fixed-wing derivative model (the shipped
//! Cessna 172) with the US-1976 atmosphere, steady wind and Dryden turbulence, sensors
//! included; and a hovering quadrotor (four rotors): RK4 with sensors, as the PX4 link runs
//! it, and AB2 without them, as `sixdof fly` of an `integrator = "ab2"` scenario runs it;
//! and the plane (UMN Ultra Stick) in cruise with its aerodynamics in the derivative form
//! and written as functions (tests/data/airframes/plane_functions_aero.toml), sensors off,
//! as `sixdof fly` runs it: the cost of the function form; the business jet (Stengel's
//! AeroModelMach as functions) in cruise, and NASA's F-16 as imported from DAVE-ML
//! (airframes/f16.toml: aerodynamics and mass, no engine yet), from level flight at
//! 10,013 ft and 565.7 ft/s, put back there every 10,000 steps (40 s).
//!
//! Run: `cargo bench --bench step`. JSBSim's c172p costs about 7 us per step on this
//! machine (tests/data/oracles/README.md, speed anchor).

mod common;

use common::{
    plane_functions::plane_functions_text, trimmed_world, trimmed_world_of, trimmed_world_with,
};
use criterion::{Criterion, criterion_group, criterion_main};
use sixdof::channels::ChannelCommands;
use sixdof::sim::World;
use std::hint::black_box;

fn bench_step(c: &mut Criterion) {
    let wind = "[environment.wind]\nsteady_ned_mps = [3.0, -2.0, 0.0]\n[environment.wind.turbulence]\nseverity = \"moderate\"\n";
    let (mut world, channels) = trimmed_world("cessna172", Some(55.0), wind);
    c.bench_function(
        "rk4 step, cessna172 derivative model + US-1976 + wind/Dryden + sensors",
        |b| {
            b.iter(|| {
                world.step(black_box(&channels), true);
            })
        },
    );
    let (world, channels) = trimmed_world("quadx", None, "");
    bench_hover(c, "rk4 step, quadx 4 rotors + sensors", world, &channels);
    let (mut world, channels) = trimmed_world_with("quadx", None, "integrator = \"ab2\"", "");
    world.set_sensors_enabled(false);
    bench_hover(c, "ab2 step, quadx 4 rotors, sensors off", world, &channels);
    for (name, text) in [
        ("derivative", None),
        ("function", Some(plane_functions_text())),
    ] {
        let (world, channels) = match &text {
            None => trimmed_world("plane", Some(17.0), ""),
            Some(t) => trimmed_world_of("plane_functions", t, Some(17.0)),
        };
        let name = format!("rk4 step, plane {name} model + US-1976, sensors off");
        bench_flight(c, &name, world, &channels);
    }
    let (world, channels) = trimmed_world("bizjet", Some(98.5), "");
    bench_flight(
        c,
        "rk4 step, bizjet AeroModelMach functions + jet + US-1976, sensors off",
        world,
        &channels,
    );
    bench_flight(
        c,
        "rk4 step, f16 imported DAVE-ML aero (18 tables) + WGS-84 rotating, sensors off",
        common::f16_world(),
        &[0.0; 16],
    );
}

/// A fixed wing's step from its start, sensors off (as `sixdof fly`): open loop it drifts
/// from its trim (the bizjet's spiral diverges, the F-16 is untrimmed), so it is put back at
/// its start every 10,000 steps (40 s) or when it stops, so that every measured step is one
/// of flight.
fn bench_flight(c: &mut Criterion, name: &str, mut world: World, channels: &ChannelCommands) {
    world.set_sensors_enabled(false);
    c.bench_function(name, |b| {
        b.iter(|| {
            world.step(black_box(channels), true);
            if world.steps() >= 10_000 || world.stop().is_some() {
                world.reset();
                world.settle_effectors(channels, true);
            }
        })
    });
}

/// A hovering quad's step. Open loop the hover is only neutrally stable: after ~50 s the
/// quad has drifted into the ground, so it is put back at the trim whenever it stops (once
/// per ~13,000 steps).
fn bench_hover(c: &mut Criterion, name: &str, mut world: World, channels: &ChannelCommands) {
    c.bench_function(name, |b| {
        b.iter(|| {
            world.step(black_box(channels), true);
            if world.stop().is_some() {
                world.reset();
                world.settle_effectors(channels, true);
            }
        })
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
