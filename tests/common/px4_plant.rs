//! The in-process plant as the PX4 link tests (tests/link_px4_*.rs) run it, and the flying
//! they do against it as PX4 would: the plant's configuration and start, the quadx hover
//! command, and a lockstep loop with an attitude hold.

use super::px4::{FakePx4, actuators, last_ground_truth};
use mavlink::dialects::common::MavMessage;
use sixdof::link::{self, PlantHandle, RunConfig, Speed};
use sixdof::propulsion::PropulsionInput;
use std::time::Duration;

pub const DT_US: u64 = 4000;

/// PX4's default SITL home.
pub const HOME: (f64, f64, f64) = (47.397742, 8.545594, 488.0);

/// The plant as these tests run it: as fast as the client answers, and a lockstep timeout of
/// 2 s of wall time instead of the default 100 ms, so that a loaded CI machine cannot fire it
/// in tests that assert it never fires (their quiet windows are 50 ms).
pub fn config(instance: u16) -> RunConfig {
    RunConfig {
        instance,
        speed: Speed::Max,
        status_line: false,
        lockstep_timeout: Duration::from_secs(2),
        ..RunConfig::default()
    }
}

pub fn start(cfg: RunConfig) -> PlantHandle {
    link::spawn(cfg).expect("the plant starts")
}

/// The quadx motor command at which the four rotors' steady thrust equals the weight at
/// home (bisection on the propulsion model the plant flies; ISA density at 488 m).
pub fn hover_command() -> f64 {
    let world = link::world_for(&config(0)).unwrap();
    let v = world.vehicle();
    let weight = v.mass.mass_kg * world.aux().gravity_mps2;
    let input = PropulsionInput {
        v_air_b: Default::default(),
        omega_b: Default::default(),
        density_kgpm3: world.aux().air.density_kgpm3,
        altitude_m: HOME.2,
    };
    let thrust = |u: f64| -> f64 {
        v.propulsors
            .iter()
            .map(|p| p.wrench(&p.steady_state(u, true), &input).thrust_n)
            .sum()
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if thrust(mid) < weight {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Lockstep for `steps` steps, armed, answering every sensor with its time as PX4 does;
/// returns every other message received. `motors` is the collective command; the four
/// quadx motors get a PD attitude loop on top (open loop, equal motors, the quad would
/// tumble in seconds: the front and rear arms differ by 1 mm, and nothing holds it level),
/// the job PX4's attitude controller does. Attitude and rates from the ground truth
/// (HIL_STATE_QUATERNION, requested as PX4 does), not the noisy gyro: command noise through
/// the rotors' asymmetric spin-up/spin-down lags (12.5 ms / 25 ms) raises the mean thrust
/// (0.1 % for +-0.003 of jitter), which PX4's altitude loop would absorb and this test has
/// not got. quadx motor layout
/// (airframes/quadx.toml): ch0 front right CCW, ch1 rear left CCW, ch2 front left CW,
/// ch3 rear right CW. Gains: dT/du ~ 9.4 N per motor at hover, arms ~ 0.21 m, I ~ 0.03 kg
/// m^2, so 1 unit of differential command gives ~ 260 rad/s^2; Kp 0.3, Kd 0.05 give
/// omega_n ~ 9 rad/s, zeta ~ 0.7.
pub fn fly(px4: &mut FakePx4, steps: usize, motors: f32) -> Vec<MavMessage> {
    let mut others = Vec::new();
    let (kp, kd) = (0.3f32, 0.05f32);
    for _ in 0..steps {
        let s = px4.sensor(&mut others);
        let (phi, theta, p, q, r) = match last_ground_truth(&others) {
            Some(g) => {
                let [w, x, y, z] = g.attitude_quaternion;
                (
                    (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
                    (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin(),
                    g.rollspeed,
                    g.pitchspeed,
                    g.yawspeed,
                )
            }
            None => (0.0, 0.0, 0.0, 0.0, 0.0),
        };
        let roll = -kp * phi - kd * p;
        let pitch = -kp * theta - kd * q;
        let yaw = -kd * r;
        let mix =
            |r: f32, p: f32, y: f32| (motors + r * roll + p * pitch + y * yaw).clamp(0.0, 1.0);
        let mut m = actuators(s.time_usec, motors, true);
        if let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &mut m {
            d.controls[0] = mix(-1.0, 1.0, 1.0);
            d.controls[1] = mix(1.0, -1.0, 1.0);
            d.controls[2] = mix(1.0, 1.0, -1.0);
            d.controls[3] = mix(-1.0, -1.0, -1.0);
        }
        px4.send(&m);
    }
    others
}
