//! What a front end (a 3-D viewer, a recorder) sees of a flight: [`Sample`]s of the world
//! taken at a fixed rate of simulated time, [`Event`]s at their times (each parameter
//! change, the autopilot connecting and going away, a reset to the start, a crash or a
//! divergence), and the [`Sink`] they go to. The [`Probe`] takes them: the loop that steps
//! the world (`fly`, a link's plant) calls [`Probe::after_step`] after every step.
//!
//! The cost stays with the front end. A step that is no sample time costs the probe three
//! integer comparisons; a sample is a fixed-size `Copy` value (no heap), built from what
//! the world already derives ([`World::aux`], the sensors' readings, the propulsors' poses
//! and thrust, [`World::propulsor_poses`]) and handed to the sink, which must not block:
//! the sinks of the viewer queue it in a bounded channel and drop it, counted, when the
//! queue is full. Reading the world changes nothing in it (its module documentation): a
//! flight with a probe is bit-identical to one without.
//!
//! A quantity a sample cannot know is NaN (a vehicle with its sensors off has no GPS fix
//! or barometric height; a sample rebuilt from a CSV log has no thrust): the front end
//! leaves out what is NaN.
//!
//! May use: [`crate::frames`], [`crate::earth`] and the rest of [`crate::sim`] (the
//! world, its parameters); nothing above the simulation.

use super::params::ParamChange;
use super::world::{Stop, World};
use crate::earth::Geodetic;
use crate::frames::{Vec3, quat_wxyz};

/// Effectors a sample holds at most (surfaces, and propulsors, each): a vehicle's
/// effectors beyond these are left out of its samples.
pub const MAX_EFFECTORS: usize = 16;

/// One instant of a flight, as a front end draws it (module documentation). Frames and
/// units are the crate's: local NED at home, body FRD, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    /// Steps since the start (or the last reset).
    pub steps: u64,
    /// Position from home, local NED, m.
    pub ned_m: [f64; 3],
    /// Attitude body -> local NED, Hamilton, scalar first.
    pub q_wxyz: [f64; 4],
    pub velocity_ned_mps: [f64; 3],
    /// Body rates relative to the Earth, rad/s.
    pub omega_b_rps: [f64; 3],
    /// phi, theta, psi (3-2-1), rad.
    pub euler_rad: [f64; 3],
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub tas_mps: f64,
    pub qbar_pa: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub alt_m: f64,
    /// The wind at the vehicle, NED, m/s: all of it (mean, shear, turbulence, gusts).
    pub wind_ned_mps: [f64; 3],
    /// Its mean part (the steady wind with shear at the vehicle's height).
    pub wind_mean_ned_mps: [f64; 3],
    pub specific_force_b_mps2: [f64; 3],
    /// The GPS fix the autopilot is told, local NED, m (NaN without a 3-D fix).
    pub gps_ned_m: [f64; 3],
    /// Its height above the ellipsoid, m.
    pub gps_alt_m: f64,
    /// The barometer's pressure altitude, m (US-1976 standard day).
    pub baro_alt_m: f64,
    pub armed: bool,
    /// Held in the air until the autopilot arms ([`World::held`]).
    pub held: bool,
    pub effectors: Effectors,
}

/// The effectors of a [`Sample`], in the airframe's order (`[[surfaces]]`, then
/// `[[propulsors]]`), the first [`MAX_EFFECTORS`] of each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effectors {
    pub surfaces: usize,
    /// Each surface's deflection, rad.
    pub surface_rad: [f64; MAX_EFFECTORS],
    pub propulsors: usize,
    /// Each propulsor's sanitised command, 0..1.
    pub command: [f64; MAX_EFFECTORS],
    /// Thrust along its axis, N (with the engine faults' factor).
    pub thrust_n: [f64; MAX_EFFECTORS],
    /// Where it is, body FRD from the CG, m (turned by its tilt servo).
    pub position_b_m: [[f64; 3]; MAX_EFFECTORS],
    /// Its thrust axis, body (turned by its tilt servo).
    pub axis_b: [[f64; 3]; MAX_EFFECTORS],
}

impl Default for Effectors {
    fn default() -> Self {
        Effectors {
            surfaces: 0,
            surface_rad: [f64::NAN; MAX_EFFECTORS],
            propulsors: 0,
            command: [f64::NAN; MAX_EFFECTORS],
            thrust_n: [f64::NAN; MAX_EFFECTORS],
            position_b_m: [[f64::NAN; 3]; MAX_EFFECTORS],
            axis_b: [[f64::NAN; 3]; MAX_EFFECTORS],
        }
    }
}

const NAN3: [f64; 3] = [f64::NAN; 3];

impl Default for Sample {
    /// Everything unknown (NaN), at time 0.
    fn default() -> Self {
        Sample {
            t_s: 0.0,
            steps: 0,
            ned_m: NAN3,
            q_wxyz: [f64::NAN; 4],
            velocity_ned_mps: NAN3,
            omega_b_rps: NAN3,
            euler_rad: NAN3,
            alpha_rad: f64::NAN,
            beta_rad: f64::NAN,
            tas_mps: f64::NAN,
            qbar_pa: f64::NAN,
            alt_m: f64::NAN,
            wind_ned_mps: NAN3,
            wind_mean_ned_mps: NAN3,
            specific_force_b_mps2: NAN3,
            gps_ned_m: NAN3,
            gps_alt_m: f64::NAN,
            baro_alt_m: f64::NAN,
            armed: false,
            held: false,
            effectors: Effectors::default(),
        }
    }
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Sample {
    /// The world's current state; `armed` as the caller last stepped it.
    pub fn of(world: &World, armed: bool) -> Sample {
        let a = world.aux();
        let env = world.environment();
        let home_alt = env.earth.home().alt_m;
        let mut s = Sample {
            t_s: world.time_s(),
            steps: world.steps(),
            ned_m: arr(&a.ned_from_home_m),
            q_wxyz: quat_wxyz(&a.attitude_ned),
            velocity_ned_mps: arr(&a.velocity_ned_mps),
            omega_b_rps: arr(&a.omega_earth_b),
            euler_rad: [a.euler.phi_rad, a.euler.theta_rad, a.euler.psi_rad],
            alpha_rad: a.aero.alpha_rad,
            beta_rad: a.aero.beta_rad,
            tas_mps: a.aero.tas_mps,
            qbar_pa: a.aero.qbar_pa,
            alt_m: a.geodetic.alt_m,
            wind_ned_mps: arr(&a.wind_ned_mps),
            wind_mean_ned_mps: arr(&env.wind.mean_wind_ned(a.geodetic.alt_m - home_alt)),
            specific_force_b_mps2: arr(&a.specific_force_b),
            armed,
            held: world.held(),
            ..Sample::default()
        };
        if world.sensors_enabled() {
            // the readings held; [`Probe`] leaves out the stale ones
            let r = world.sensors();
            s.baro_alt_m = r.baro.value.pressure_alt_m;
            let g = &r.gps.value;
            // GPS_FIX_TYPE_3D_FIX and better
            if g.fix_type >= 3 {
                let fix = Geodetic::from_degrees(g.lat_deg, g.lon_deg, g.alt_msl_m);
                s.gps_ned_m = arr(&env.earth.ned_from_home(&env.earth.position_e(&fix)));
                s.gps_alt_m = g.alt_msl_m;
            }
        }
        let e = &mut s.effectors;
        let deflections = world.actuators().surface_deflections_rad();
        e.surfaces = deflections.len().min(MAX_EFFECTORS);
        e.surface_rad[..e.surfaces].copy_from_slice(&deflections[..e.surfaces]);
        let propulsors = &world.vehicle().propulsors;
        e.propulsors = propulsors.len().min(MAX_EFFECTORS);
        for (i, p) in propulsors.iter().take(MAX_EFFECTORS).enumerate() {
            e.command[i] = world.actuators().motor_command(p.channel);
        }
        world.propulsor_poses(|i, position_b, axis_b, thrust_n| {
            if i < MAX_EFFECTORS {
                e.position_b_m[i] = arr(&position_b);
                e.axis_b[i] = arr(&axis_b);
                e.thrust_n[i] = thrust_n;
            }
        });
        s
    }
}

/// Who drives the world, as a front end is told it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// A simulation parameter changed (a file's `[params]`, a schedule, a ground station).
    Param(ParamChange),
    /// An autopilot session began (its number, from 1).
    Connected { session: u64 },
    /// An autopilot session ended.
    Disconnected { session: u64 },
    /// The world went back to its initial condition at time 0 (a new autopilot session).
    Reset,
    /// The vehicle crashed or the simulation diverged; the world is frozen from here.
    Stopped(Stop),
}

/// Where samples and events go (module documentation). Neither call may block or wait:
/// the loop that steps the world calls them.
pub trait Sink: Send {
    fn sample(&mut self, sample: &Sample);
    /// An event at simulation time `t_s`.
    fn event(&mut self, t_s: f64, event: &Event);
    /// The flight is over: hand over what is queued (this one may wait).
    fn finish(&mut self) {}
}

/// Makes the sink of a front end for the world about to fly (its vehicle, its home).
pub type SinkFactory = Box<dyn FnOnce(&World) -> Box<dyn Sink> + Send>;

/// A front end to attach to a flight: its sink, and the samples per simulated second it
/// takes.
pub struct Observer {
    pub make: SinkFactory,
    pub rate_hz: f64,
}

impl Observer {
    /// The probe of `world` for this front end.
    pub fn probe(self, world: &World) -> Probe {
        let sink = (self.make)(world);
        Probe::new(sink, self.rate_hz, world)
    }
}

/// Takes samples and events from the world for a [`Sink`] (module documentation).
pub struct Probe {
    sink: Box<dyn Sink>,
    rate_hz: f64,
    /// Steps per sample.
    every: u64,
    /// Parameter changes of the world already told.
    params_told: usize,
    stopped: bool,
    armed: bool,
    sessions: u64,
    /// Simulated times of the last GPS report and barometer reading released, s.
    gps_at_s: f64,
    baro_at_s: f64,
}

/// A GPS fix or barometric height older than this is not shown (the sensor is lost or
/// silent: its reading is held, not reported), s: five periods of a 10 Hz GPS.
pub const STALE_S: f64 = 0.5;

/// Steps per sample for `rate_hz` samples per simulated second at step `dt_s` (at least 1).
pub fn stride(rate_hz: f64, dt_s: f64) -> u64 {
    let steps = 1.0 / (rate_hz * dt_s);
    if steps.is_finite() {
        steps.round().max(1.0) as u64
    } else {
        1
    }
}

impl Probe {
    /// A probe of `world` at `rate_hz` samples per simulated second (one every
    /// [`stride`] steps): tells the sink the parameters set so far and the first sample.
    pub fn new(sink: Box<dyn Sink>, rate_hz: f64, world: &World) -> Probe {
        let mut p = Probe {
            sink,
            rate_hz,
            every: stride(rate_hz, world.dt_s()),
            params_told: 0,
            stopped: false,
            armed: false,
            sessions: 0,
            gps_at_s: f64::NEG_INFINITY,
            baro_at_s: f64::NEG_INFINITY,
        };
        p.tell_params(world);
        p.send(world);
        p
    }

    /// Sample the world for the sink, the stale sensors left out ([`STALE_S`]).
    fn send(&mut self, world: &World) {
        let mut s = Sample::of(world, self.armed);
        if s.t_s - self.gps_at_s > STALE_S {
            s.gps_ned_m = NAN3;
            s.gps_alt_m = f64::NAN;
        }
        if s.t_s - self.baro_at_s > STALE_S {
            s.baro_alt_m = f64::NAN;
        }
        self.sink.sample(&s);
    }

    /// Steps per sample.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// After a step of `world` with the outputs `armed`: new parameter changes, a stop, and
    /// a sample when one is due.
    #[inline]
    pub fn after_step(&mut self, world: &World, armed: bool) {
        self.armed = armed;
        if world.sensors_enabled() {
            let r = world.sensors();
            if r.gps.updated {
                self.gps_at_s = r.time_s;
            }
            if r.baro.updated {
                self.baro_at_s = r.time_s;
            }
        }
        if world.param_changes().len() != self.params_told {
            self.tell_params(world);
        }
        if !self.stopped
            && let Some(stop) = world.stop()
        {
            self.stopped = true;
            let t_s = match stop {
                Stop::Crashed { t_s, .. } | Stop::Diverged { t_s } => t_s,
            };
            self.sink.event(t_s, &Event::Stopped(stop));
            // the state at the stop, whatever the stride
            self.send(world);
            return;
        }
        if world.steps().is_multiple_of(self.every) {
            self.send(world);
        }
    }

    fn tell_params(&mut self, world: &World) {
        let changes = world.param_changes();
        for c in changes.iter().skip(self.params_told) {
            self.sink.event(c.t_s, &Event::Param(*c));
        }
        self.params_told = changes.len();
    }

    /// The world went back to its start: told, with its first sample.
    pub fn reset(&mut self, world: &World) {
        self.stopped = false;
        self.armed = false;
        self.gps_at_s = f64::NEG_INFINITY;
        self.baro_at_s = f64::NEG_INFINITY;
        self.sink.event(world.time_s(), &Event::Reset);
        self.params_told = self.params_told.min(world.param_changes().len());
        self.tell_params(world);
        self.send(world);
    }

    /// Another world took the place of the last (the same vehicle at another step, its
    /// parameters carried over): the stride follows the new step; its parameters are not
    /// told again.
    pub fn rebuilt(&mut self, world: &World) {
        self.every = stride(self.rate_hz, world.dt_s());
        self.params_told = world.param_changes().len();
    }

    /// An autopilot session began at `t_s`.
    pub fn connected(&mut self, t_s: f64) {
        self.sessions += 1;
        let session = self.sessions;
        self.sink.event(t_s, &Event::Connected { session });
    }

    /// The autopilot session went away at `t_s`.
    pub fn disconnected(&mut self, t_s: f64) {
        let session = self.sessions;
        self.sink.event(t_s, &Event::Disconnected { session });
    }

    /// The flight is over (the last state is sampled if it was not).
    pub fn finish(&mut self, world: &World) {
        if !self.stopped && !world.steps().is_multiple_of(self.every) {
            self.send(world);
        }
        self.sink.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stride_rounds_to_whole_steps_and_is_never_zero() {
        assert_eq!(stride(50.0, 0.004), 5);
        assert_eq!(stride(50.0, 1.0 / 1200.0), 24);
        assert_eq!(stride(1000.0, 0.004), 1);
        assert_eq!(stride(0.0, 0.004), 1);
    }
}
