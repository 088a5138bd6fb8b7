//! The JSON reply to one frame: the values it carries, taken from the world, and their
//! framing and number format (module documentation of [`super`], "Reply").
//!
//! May use: [`crate::sim::World`] (the state it reports), [`crate::sensors`] (the
//! rangefinder's geometry) and [`crate::frames`].

use crate::frames::{Vec3, quat_wxyz};
use crate::sensors::{Rangefinder, RangefinderReading};
use crate::sim::World;
use std::fmt::Write;

/// The values of one reply, SI, frames as named.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplyValues {
    pub timestamp_s: f64,
    /// Body rates, rad/s.
    pub gyro_b_radps: [f64; 3],
    /// Specific force, body, m/s^2.
    pub accel_b_mps2: [f64; 3],
    /// NED from home, m.
    pub position_ned_m: [f64; 3],
    pub velocity_ned_mps: [f64; 3],
    /// Body -> NED, `[w, x, y, z]`.
    pub quaternion_wxyz: [f64; 4],
    /// Pitot airspeed, m/s; None: the field is left out.
    pub airspeed_mps: Option<f64>,
    /// Downward rangefinder (`rng_1`), m; None: the field is left out.
    pub rangefinder_m: Option<f64>,
}

/// What the airframe adds to the required fields.
#[derive(Clone, Debug)]
pub struct ReplyFields {
    /// The pitot's axis (body, unit), when the airframe has one.
    pub pitot_axis_b: Option<Vec3>,
    /// The rangefinder (its geometry and range; its noise is not used), when the airframe
    /// has one.
    pub rangefinder: Option<Rangefinder>,
    /// Its `max_range_m`, m.
    pub rangefinder_max_m: f64,
}

impl ReplyFields {
    pub fn for_world(world: &World) -> ReplyFields {
        let pitot_axis_b = world.vehicle().sensors.airspeed.as_ref().map(|a| {
            let v = Vec3::from(a.axis_b);
            let n = v.norm();
            if n > 0.0 && n.is_finite() {
                v / n
            } else {
                Vec3::x()
            }
        });
        let rf = world.vehicle().sensors.rangefinder.as_ref();
        ReplyFields {
            pitot_axis_b,
            rangefinder: rf.map(|r| Rangefinder::new(r, 0)),
            rangefinder_max_m: rf.map_or(0.0, |r| r.max_range_m),
        }
    }

    /// `rng_1` of a reading, m: the distance of a return; without one, what ArduPilot's
    /// rangefinder drivers report (`AP_RangeFinder_LightWareSerial.cpp` and the others,
    /// `OUT_OF_RANGE_ADD_CM` 100): 0 when too close, `max_range_m` + 1 m otherwise, which
    /// `AP_RangeFinder_SITL` classifies as out of range low or high against `RNGFND1_MIN`
    /// and `RNGFND1_MAX` (JSON has no NaN or infinity for "no data").
    pub fn rng_m(&self, reading: RangefinderReading) -> f64 {
        match reading {
            RangefinderReading::Distance(d) => d,
            RangefinderReading::TooClose => 0.0,
            RangefinderReading::NoReturn => self.rangefinder_max_m + 1.0,
        }
    }
}

impl ReplyValues {
    /// The truth of `world` now.
    pub fn from_world(world: &World, fields: &ReplyFields) -> ReplyValues {
        let a = world.aux();
        let w = world.state().omega_b;
        let f = a.specific_force_b;
        let p = a.ned_from_home_m;
        let v = a.velocity_ned_mps;
        ReplyValues {
            timestamp_s: world.time_s(),
            gyro_b_radps: [w.x, w.y, w.z],
            accel_b_mps2: [f.x, f.y, f.z],
            position_ned_m: [p.x, p.y, p.z],
            velocity_ned_mps: [v.x, v.y, v.z],
            quaternion_wxyz: quat_wxyz(&a.attitude_ned),
            airspeed_mps: fields
                .pitot_axis_b
                .map(|axis| a.air_velocity_b.dot(&axis).max(0.0)),
            rangefinder_m: fields
                .rangefinder
                .as_ref()
                .map(|r| fields.rng_m(r.true_reading(&world.true_state()))),
        }
    }
}

/// A finite number in JSON: shortest round-trip decimal, exponent form outside 1e-5..1e16.
/// A non-finite value becomes 0 and is counted.
pub(super) fn push_number(out: &mut Vec<u8>, v: f64, replaced: &mut u32) {
    let v = if v.is_finite() {
        v
    } else {
        *replaced += 1;
        0.0
    };
    let m = v.abs();
    let mut w = Bytes(out);
    // writing into a Vec cannot fail
    let _ = if v == 0.0 || (1e-5..1e16).contains(&m) {
        write!(w, "{v}")
    } else {
        write!(w, "{v:e}")
    };
}

/// A byte buffer as a [`std::fmt::Write`] sink: the formatter's text appended as it is
/// (the same text `std::io::Write` would write, without its adapter and error plumbing).
struct Bytes<'a>(&'a mut Vec<u8>);

impl Write for Bytes<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.extend_from_slice(s.as_bytes());
        Ok(())
    }
}

fn push_array(out: &mut Vec<u8>, values: &[f64], replaced: &mut u32) {
    out.push(b'[');
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        push_number(out, *v, replaced);
    }
    out.push(b']');
}

/// Write one reply (module documentation, "Reply") into `out` (cleared first); returns the
/// number of non-finite values replaced. Allocates nothing once `out` has grown to a reply.
pub fn write_reply(values: &ReplyValues, out: &mut Vec<u8>) -> u32 {
    let mut replaced = 0;
    out.clear();
    out.extend_from_slice(b"\n{\"timestamp\":");
    push_number(out, values.timestamp_s, &mut replaced);
    out.extend_from_slice(b",\"imu\":{\"gyro\":");
    push_array(out, &values.gyro_b_radps, &mut replaced);
    out.extend_from_slice(b",\"accel_body\":");
    push_array(out, &values.accel_b_mps2, &mut replaced);
    out.extend_from_slice(b"},\"position\":");
    push_array(out, &values.position_ned_m, &mut replaced);
    out.extend_from_slice(b",\"velocity\":");
    push_array(out, &values.velocity_ned_mps, &mut replaced);
    out.extend_from_slice(b",\"quaternion\":");
    let q = values.quaternion_wxyz;
    let bad = q.iter().filter(|v| !v.is_finite()).count() as u32;
    if bad > 0 {
        replaced += bad;
        push_array(out, &[1.0, 0.0, 0.0, 0.0], &mut replaced);
    } else {
        push_array(out, &q, &mut replaced);
    }
    if let Some(v) = values.airspeed_mps {
        out.extend_from_slice(b",\"airspeed\":");
        push_number(out, v, &mut replaced);
    }
    if let Some(v) = values.rangefinder_m {
        out.extend_from_slice(b",\"rng_1\":");
        push_number(out, v, &mut replaced);
    }
    out.extend_from_slice(b"}\n");
    replaced
}
