//! A front end's probe allocates nothing per step: the tiltrotor's transition with sensor
//! faults (rotors, tilt servos, surfaces, GPS and baro), stepped with a probe at 50 samples
//! per second whose sink keeps the last sample (as the view's bounded queue copies it),
//! counted by a global allocator that counts every allocation of this test binary (one
//! test, so no other thread allocates meanwhile). Also the samples' count and content: one
//! per 5 steps, the parameter changes as events at their times.

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::allocations as count;
use sixdof::sim::{Event, Probe, Sample, Scenario, Sink};
use std::sync::{Arc, Mutex};

#[derive(Default)]
struct Seen {
    samples: u64,
    last: Option<Sample>,
    params: Vec<(f64, String)>,
}

/// A sink that copies each sample into a slot and counts (no heap on a sample).
struct Keep(Arc<Mutex<Seen>>);

impl Sink for Keep {
    fn sample(&mut self, s: &Sample) {
        let mut seen = self.0.lock().unwrap();
        seen.samples += 1;
        seen.last = Some(*s);
    }
    fn event(&mut self, t_s: f64, e: &Event) {
        if let Event::Param(c) = e {
            self.0
                .lock()
                .unwrap()
                .params
                .push((t_s, c.param.name().to_string()));
        }
    }
}

#[test]
fn a_probe_allocates_nothing_per_step() {
    counting_alloc::assert_counting();
    let path = std::path::Path::new("tests/scenarios/view_tiltrotor_faults.toml");
    let scenario = Scenario::load(path).expect("scenario");
    let mut world = scenario.world();
    world.set_sensors_enabled(true);
    let seen = Arc::new(Mutex::new(Seen::default()));
    let mut probe = Probe::new(Box::new(Keep(seen.clone())), 50.0, &world);
    assert_eq!(probe.every(), 5);
    let step = |world: &mut sixdof::sim::World, probe: &mut Probe, n: u64| {
        for _ in 0..n {
            let cmd = scenario.commands_at(world.time_s());
            world.step(&cmd, true);
            probe.after_step(world, true);
        }
    };
    // the first changes' events (name strings) are the test sink's, before the count
    step(&mut world, &mut probe, 2600);
    let before = count();
    step(&mut world, &mut probe, 1000); // 10.4 s to 14.4 s: no change falls in it
    let allocated = count() - before;
    assert_eq!(allocated, 0, "{allocated} allocations in 1000 probed steps");
    let seen = seen.lock().unwrap();
    assert_eq!(
        seen.samples,
        1 + 3600 / 5,
        "the start, then one per 5 steps"
    );
    let last = seen.last.expect("samples");
    assert!((last.t_s - 14.4).abs() < 1e-9);
    assert_eq!(last.effectors.propulsors, 4);
    assert!(last.effectors.thrust_n[..4].iter().all(|t| t.is_finite()));
    assert!(last.gps_alt_m.is_nan(), "the GPS is lost from 10 s to 16 s");
    assert!(last.baro_alt_m.is_finite());
    let names: Vec<&str> = seen.params.iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(
        names,
        ["SIM_GPS_NOISE", "SIM_BARO_DRIFT", "SIM_GPS_DISABLE"]
    );
}
