//! A step allocates nothing once warmed up: World::step of a trimmed Cessna cruise in wind
//! and turbulence, the plane's cruise with its aerodynamics written as functions, a quadx
//! on its gear and a quadx hovering (also with its rangefinder),
//! with the sensors on (as the PX4 link runs them) and off (fly, ArduPilot), the auxiliary
//! outputs read after every step, counted by a global allocator that counts every
//! allocation of this test binary (one test, so no other thread allocates meanwhile).

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
#[path = "common/plane_functions.rs"]
mod plane_functions;

use counting_alloc::allocations as count;
use sixdof::sim::{Scenario, World};
use std::path::Path;

fn world(text: &str) -> (World, Scenario) {
    let s = Scenario::from_toml("<alloc>", text, Path::new(".")).expect("scenario");
    (s.world(), s)
}

/// Allocations in `steps` steps after `warm_up` steps, the aux read after each.
fn allocations(world: &mut World, scenario: &Scenario, warm_up: u64, steps: u64) -> u64 {
    let run = |world: &mut World, n: u64| {
        for _ in 0..n {
            let cmd = scenario.commands_at(world.time_s());
            world.step(&cmd, true);
            std::hint::black_box(world.aux().specific_force_b);
            std::hint::black_box(world.sensors().imu.value);
        }
    };
    run(world, warm_up);
    let before = count();
    run(world, steps);
    count() - before
}

#[test]
fn world_step_allocates_nothing_after_warm_up() {
    counting_alloc::assert_counting();
    let cruise = std::fs::read_to_string("tests/scenarios/airframe_cessna172_cruise.toml")
        .expect("scenario")
        + "\n[environment.wind]\nsteady_ned_mps = [3.0, -2.0, 0.0]\n[environment.wind.turbulence]\nseverity = \"moderate\"\n";
    let ground = std::fs::read_to_string("tests/scenarios/airframe_quadx_ground.toml").unwrap();
    let hover = std::fs::read_to_string("tests/scenarios/airframe_quadx_hover.toml").unwrap();
    let hover_rangefinder =
        hover.replace("airframe = \"quadx\"", "airframe = \"quadx_rangefinder\"");
    assert_ne!(hover_rangefinder, hover, "the scenario names quadx");
    let airframe = std::env::temp_dir().join(format!(
        "sixdof-alloc-plane-functions-{}.toml",
        std::process::id()
    ));
    std::fs::write(&airframe, plane_functions::plane_functions_text()).expect("temp file");
    let plane = std::fs::read_to_string("tests/scenarios/airframe_plane_cruise.toml")
        .unwrap()
        .replace(
            "airframe = \"plane\"",
            &format!("airframe = {:?}", airframe.display().to_string()),
        );
    assert!(
        plane.contains("sixdof-alloc-plane-functions"),
        "the scenario names plane"
    );
    let rk4_ab2 = |t: &str| {
        [
            t.to_string(),
            t.replace("dt_s = 0.004", "dt_s = 0.004\nintegrator = \"ab2\""),
        ]
    };
    for (name, text) in [
        ("cessna172 cruise", &cruise),
        ("plane cruise, function form", &plane),
        ("quadx ground", &ground),
        ("quadx hover", &hover),
        ("quadx_rangefinder hover", &hover_rangefinder),
    ] {
        for (integrator, text) in ["rk4", "ab2"].iter().zip(rk4_ab2(text)) {
            for sensors in [true, false] {
                let (mut w, s) = world(&text);
                w.set_sensors_enabled(sensors);
                // a GPS report queue and the like reach their size within a second or two
                let n = allocations(&mut w, &s, 1000, 2000);
                assert!(w.stop().is_none(), "{name} flew");
                assert_eq!(
                    n, 0,
                    "{name}, {integrator}, sensors {sensors}: {n} allocations in 2000 steps"
                );
            }
        }
    }
    let _ = std::fs::remove_file(&airframe);
}
