//! The world: the one place that owns time and the step.
//!
//! May use: [`crate::actuators`], [`crate::aero`], [`crate::airframe`],
//! [`crate::atmosphere`], [`crate::channels`], [`crate::dynamics`], [`crate::earth`],
//! [`crate::frames`], [`crate::ground`], [`crate::launcher`], [`crate::propulsion`],
//! [`crate::sensors`] and [`crate::sim::output`] (times in messages); nothing above the
//! simulation.
//!
//! One step, in the order the physics needs (JSBSim's FGFDMExec::Run runs its models in the
//! same spirit):
//! 1. the caller hands normalised channel commands (a link, or a scenario's schedule) and
//!    the arming state; the actuators sanitise them, move the servos, and the propulsors'
//!    motor speeds follow their commands (first-order lags, once per step);
//! 2. the wind model advances once (turbulence and gusts are held over the step);
//! 3. the integrator advances the rigid body; at every derivative evaluation the
//!    environment at the vehicle (US-1976 air at its altitude, wind, gravity) and the forces
//!    and moments (aerodynamics, propulsion, ground contact) are recomputed from the stage
//!    state, with the surfaces, motor speeds and ground friction state held over the step;
//! 4. the ground friction state advances (with the ground contact at the new state, in the
//!    same pass over the contacts), crashes are detected;
//! 5. the flight condition at the new state (air, wind, air velocity, airspeed, the angle
//!    of attack where an aerodynamic model reads its rate, ground contact) is evaluated for
//!    the next step (the heading when the turbulence reads it, as the next step starts;
//!    the state has not moved since); the auxiliary
//!    outputs (air data, forces, specific force, Euler angles, geodetic position: what
//!    sensors, links and logs read) are evaluated from the same state and effectors when
//!    first read ([`World::aux`]), so a run that reads them at 10 Hz does not pay for them
//!    at every step; the sensors, when on ([`World::set_sensors_enabled`]), sample them.
//!
//! The sensors are stateful (noise generators, bias walks, GPS latency), so they either
//! run at every step or not at all: a run without a consumer of their readings (`fly`, the
//! ArduPilot link, which sends the true state) switches them off; the PX4 link keeps them.
//! With the same seed and inputs a run's readings are bit-identical, whatever else reads
//! the world.
//!
//! An airborne start can be held ([`World::hold_until_armed`]): until the autopilot arms,
//! the vehicle flies on at its initial body velocity and rates with zero linear and angular
//! acceleration in body axes, as JSBSim's `forces/hold-down` holds its equations of motion
//! (`FGAccelerations`: the body accelerations are zeroed). The sensors see that motion and
//! the force that holds it (the accelerometer reads the specific force of unaccelerated
//! flight, about 1 g up in level flight; the gyros the initial rates), so an autopilot's
//! estimator aligns on a consistent state while it boots; the first step with the outputs
//! armed releases it to the full dynamics.
//!
//! A crash (an impact beyond the airframe's limits) or a divergence (a state that stops
//! being finite) freezes the vehicle where it was, says so once, loudly, and lets time go on:
//! a link keeps its lockstep and never sees NaN.

use super::output::time_text;
use crate::actuators::Actuators;
use crate::aero::{self, AeroInput, AeroOutput, Deflections};
use crate::airframe::Vehicle;
use crate::atmosphere::{self, AirState, AtmosphereConfig, Wind, WindInput};
use crate::dynamics::eom::{self, Wrench};
use crate::dynamics::{Integrator, Method, RigidBodyState, StateVector};
use crate::earth::{Earth, Geodetic};
use crate::frames::{Euler321, Quat, Vec3};
use crate::ground::{CrashReason, GroundCommands, GroundOutput, GroundState};
use crate::launcher::LaunchState;
use crate::propulsion::{PropulsionInput, PropulsorState};
use crate::sensors::{SensorReadings, Sensors};
use std::cell::{OnceCell, RefCell};

pub use crate::channels::{CHANNELS, ChannelCommands};

mod contact;
mod evaluate;

use evaluate::{air_data_only, same_bits};
mod faults;
mod outputs;

use outputs::{AuxEffectors, Flow};

/// Everything the world needs besides the vehicle.
#[derive(Clone, Debug)]
pub struct Environment {
    pub earth: Earth,
    pub atmosphere: AtmosphereConfig,
    pub wind: Wind,
}

/// Quantities derived from the state at one instant: what sensors, links and logs read.
#[derive(Clone, Copy, Debug)]
pub struct Auxiliary {
    pub geodetic: Geodetic,
    /// Position relative to home, local NED at home, m.
    pub ned_from_home_m: Vec3,
    pub velocity_ned_mps: Vec3,
    /// Attitude body -> local NED.
    pub attitude_ned: Quat,
    pub euler: Euler321,
    /// Body rates relative to the Earth, rad/s (the oracles' p, q, r).
    pub omega_earth_b: Vec3,
    pub omega_dot_b: Vec3,
    /// Non-gravitational acceleration of the CG, body axes, m/s^2 (accelerometer reading).
    pub specific_force_b: Vec3,
    /// Velocity of the CG relative to the air, body axes, m/s.
    pub air_velocity_b: Vec3,
    pub air: AirState,
    pub wind_ned_mps: Vec3,
    pub aero: AeroOutput,
    pub gravity_mps2: f64,
}

/// Why the vehicle stopped flying.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// An impact beyond the airframe's limits.
    Crashed { t_s: f64, reason: CrashReason },
    /// The state stopped being finite (a model or an input far outside its range).
    Diverged { t_s: f64 },
}

/// The air at a state: [`World::air_at`].
#[derive(Clone, Copy, Debug)]
struct AirAt {
    alt_m: f64,
    air: AirState,
    wind_ned: Vec3,
    omega_ie_e: Vec3,
    omega_earth_b: Vec3,
    v_air_b: Vec3,
    /// The air data `(alpha, beta, V)` of `v_air_b` ([`aero::air_data`]) where already
    /// found.
    air_data: Option<(f64, f64, f64)>,
}

/// What one derivative evaluation found besides the derivative.
#[derive(Clone, Copy, Debug)]
struct Evaluation {
    derivative: StateVector,
    wrench: Wrench,
    air: AirState,
    air_velocity_b: Vec3,
    wind_ned: Vec3,
    /// The aerodynamic model's output; the default without a model.
    aero: AeroOutput,
    gravity_e: Vec3,
}

/// The effectors as one step holds them: surfaces, motor speeds, ground commands.
struct Effectors<'a> {
    deflections: Deflections,
    /// Every surface's deflection, rad (a tilting propulsor's servo among them).
    surface_rad: &'a [f64],
    /// The sanitised channel commands (a function-form aerodynamic model may read them).
    channels: &'a [f64; CHANNELS],
    propulsors: &'a [PropulsorState],
    ground_state: &'a GroundState,
    ground_cmd: &'a GroundCommands,
    alpha_dot_rps: f64,
    /// Launcher force, body axes, N.
    launch_force_b: Vec3,
    /// The ground's wrench when already known at the evaluated state.
    ground_wrench: Option<Wrench>,
}

/// The simulated world: one vehicle over one Earth.
#[derive(Clone, Debug)]
pub struct World {
    vehicle: Vehicle,
    env: Environment,
    integrator: Integrator,
    dt_s: f64,
    steps: u64,
    state: RigidBodyState,
    initial_state: RigidBodyState,
    alpha_dot_rps: f64,
    actuators: Actuators,
    propulsors: Vec<PropulsorState>,
    ground_state: GroundState,
    /// Set while every contact is out of reach: the state of the last friction-state update
    /// not yet applied to `ground_state` (out of reach the update is a function of its
    /// input alone, so only the last one matters; applied when the ground is in reach).
    ground_pending: Option<RigidBodyState>,
    ground_cmd: GroundCommands,
    /// The ground contact at the current state for the friction state, the pending update
    /// and the ground commands of the last refresh (`aux_fx.ground_cmd`): what
    /// [`crate::ground::forces`] gives there.
    ground_out: GroundOutput,
    /// Whether `ground_out`'s per-contact report is all defaults (out of reach it stays so).
    ground_out_clear: bool,
    sensors: Sensors,
    initial_sensors: Sensors,
    readings: SensorReadings,
    /// Whether the sensors run (see the module documentation).
    sensors_on: bool,
    stop: Option<Stop>,
    /// The flight condition at the current state.
    flow: Flow,
    /// The effectors of the current state's auxiliary outputs.
    aux_fx: AuxEffectors,
    /// The auxiliary outputs of the current state, once read.
    aux: OnceCell<Auxiliary>,
    /// Height of the CG above ground beyond which no contact can touch, m.
    ground_reach_m: f64,
    launch: LaunchState,
    /// Whether a reset starts held (see [`World::hold_until_armed`]).
    hold_at_start: bool,
    /// Held now: unaccelerated motion until the outputs arm.
    held: bool,
    /// Simulation parameters and the faults they put in force.
    faults: faults::Faults,
    /// The registers of a function-form aerodynamic model (empty for the derivative form),
    /// borrowed by each evaluation: no allocation per step.
    aero_registers: RefCell<Vec<f64>>,
}

impl World {
    /// A world with the vehicle at `initial` (frame E of `env.earth`) and its sensors.
    pub fn new(
        vehicle: Vehicle,
        env: Environment,
        initial: RigidBodyState,
        method: Method,
        dt_s: f64,
        sensors: Sensors,
    ) -> Self {
        let propulsors: Vec<PropulsorState> = vehicle
            .propulsors
            .iter()
            .map(|p| p.steady_state(0.0, false))
            .collect();
        let actuators = vehicle.actuators.clone();
        let aero_registers = RefCell::new(
            vehicle
                .aero
                .as_ref()
                .map_or_else(Vec::new, |a| a.registers()),
        );
        let aux_fx = AuxEffectors {
            deflections: Deflections::default(),
            channels: [0.0; CHANNELS],
            surface_rad: actuators.surface_deflections_rad().to_vec(),
            propulsors: propulsors.clone(),
            ground_cmd: GroundCommands::default(),
            alpha_dot_rps: 0.0,
            launch_force_b: Vec3::zeros(),
            held: false,
        };
        let mut w = World {
            vehicle,
            env,
            integrator: Integrator::new(method),
            dt_s,
            steps: 0,
            state: initial,
            initial_state: initial,
            alpha_dot_rps: 0.0,
            actuators,
            propulsors,
            ground_state: GroundState::default(),
            ground_pending: None,
            ground_cmd: GroundCommands::default(),
            ground_out: GroundOutput::default(),
            ground_out_clear: true,
            initial_sensors: sensors.clone(),
            sensors,
            readings: SensorReadings::default(),
            sensors_on: true,
            stop: None,
            flow: Flow {
                at: AirAt {
                    alt_m: 0.0,
                    air: atmosphere::us1976(0.0, 0.0),
                    wind_ned: Vec3::zeros(),
                    omega_ie_e: Vec3::zeros(),
                    omega_earth_b: Vec3::zeros(),
                    v_air_b: Vec3::zeros(),
                    air_data: None,
                },
                alpha_rad: 0.0,
                tas_mps: 0.0,
            },
            aux_fx,
            aux: OnceCell::new(),
            ground_reach_m: 0.0,
            launch: LaunchState::Standby,
            hold_at_start: false,
            held: false,
            faults: faults::Faults::default(),
            aero_registers,
        };
        w.ground_reach_m = w.vehicle.ground.as_ref().map_or(0.0, |g| {
            g.contacts
                .iter()
                .map(|c| c.position_b.norm())
                .fold(0.0, f64::max)
                + 0.5
        });
        w.reset();
        w
    }

    /// Simulation time, s: `steps * dt`, never an accumulated sum.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    pub fn state(&self) -> &RigidBodyState {
        &self.state
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    pub fn environment(&self) -> &Environment {
        &self.env
    }

    pub fn actuators(&self) -> &Actuators {
        &self.actuators
    }

    /// Motor/spool states of the propulsors, in airframe order.
    pub fn propulsor_states(&self) -> &[PropulsorState] {
        &self.propulsors
    }

    /// Derived quantities at the current state (evaluated when first read after a step).
    pub fn aux(&self) -> &Auxiliary {
        self.aux.get_or_init(|| self.auxiliary())
    }

    /// The ground contact at the current state: every contact's compression, loads and
    /// friction and the ground's wrench ([`crate::ground::forces`] there; out of the gear's
    /// reach only the height above the ground, the rest zero).
    pub fn ground_contact(&self) -> &GroundOutput {
        &self.ground_out
    }

    /// The sensors' readings at the current step (with the sensors off, those of the last
    /// step they ran, or the defaults).
    pub fn sensors(&self) -> &SensorReadings {
        &self.readings
    }

    /// Run the sensors at every step (the default) or not at all; off for a run nothing
    /// reads them in (see the module documentation). Meant for before the first step: the
    /// sensors restart with the world ([`World::reset`]), and switched on in mid-run they
    /// go on from where they stopped, so their readings are not those of a run that had
    /// them on throughout.
    pub fn set_sensors_enabled(&mut self, on: bool) {
        self.sensors_on = on;
    }

    /// Whether the sensors run ([`World::set_sensors_enabled`]).
    pub fn sensors_enabled(&self) -> bool {
        self.sensors_on
    }

    /// Step the sensors at the current state, when they are on.
    fn sample_sensors(&mut self) {
        if self.sensors_on {
            let truth = self.true_state();
            self.readings = self.sensors.step(&truth);
        }
    }

    /// Set when the vehicle crashed or the simulation diverged; the state is then frozen.
    /// The world does not log it: the front end says it (`run` logs it, `fly` reports it,
    /// a campaign makes it a row).
    pub fn stop(&self) -> Option<Stop> {
        self.stop
    }

    /// What stopped the world, in one line with its time at the step's precision
    /// (`CRASHED at t = 6.528 s: ...`); None while it runs.
    pub fn stop_message(&self) -> Option<String> {
        match self.stop? {
            Stop::Crashed { t_s, reason } => Some(format!(
                "CRASHED at t = {} s: {}",
                time_text(t_s, self.dt_s),
                match &self.vehicle.ground {
                    Some(g) => g.crash_message(&reason),
                    None => format!("{reason:?}"),
                }
            )),
            Stop::Diverged { t_s } => Some(format!(
                "the simulation DIVERGED at t = {} s (state no longer finite): the vehicle is \
                 frozen at its last finite state",
                time_text(t_s, self.dt_s)
            )),
        }
    }

    /// Hold the vehicle in unaccelerated flight at its initial condition until the first
    /// step with the outputs armed (see the module documentation), now and after every
    /// reset: the world restarts from its initial condition, held. For an airborne start
    /// that an autopilot takes over: the vehicle does not fall while the autopilot boots.
    pub fn hold_until_armed(&mut self) {
        self.hold_at_start = true;
        self.reset();
    }

    /// Whether the vehicle is held (see [`World::hold_until_armed`]).
    pub fn held(&self) -> bool {
        self.held
    }

    /// Where the launcher is (standby when the airframe has none).
    pub fn launch_state(&self) -> LaunchState {
        self.launch
    }

    /// Back to the initial condition at time zero (e.g. when an autopilot reconnects).
    pub fn reset(&mut self) {
        self.held = self.hold_at_start;
        self.launch = LaunchState::Standby;
        self.state = self.initial_state;
        self.steps = 0;
        self.alpha_dot_rps = 0.0;
        self.integrator.reset();
        self.actuators.reset();
        for (s, p) in self.propulsors.iter_mut().zip(&self.vehicle.propulsors) {
            *s = p.steady_state(0.0, false);
        }
        self.ground_cmd = GroundCommands::default();
        self.stop = None;
        self.sensors = self.initial_sensors.clone();
        self.ground_pending = None;
        self.ground_state = match &self.vehicle.ground {
            Some(g) => GroundState::anchored_at(g, &self.contact_input(&self.state)),
            None => GroundState::default(),
        };
        self.readings = SensorReadings::default();
        self.reapply_faults();
        self.refresh();
        self.sample_sensors();
    }

    /// Advance one step with the given channel commands.
    pub fn step(&mut self, channels: &ChannelCommands, armed: bool) {
        let t = self.time_s();
        let dt = self.dt_s;
        self.apply_param_schedule(t);
        if self.stop.is_some() {
            // frozen: time goes on, the vehicle stays where it stopped
            self.steps += 1;
            self.sample_sensors();
            return;
        }

        if self.held {
            if !armed {
                self.step_held();
                return;
            }
            self.held = false;
            tracing::info!(
                "outputs armed at t = {} s: the held start is released",
                time_text(t, dt)
            );
        }

        let mut scratch = [0.0; CHANNELS];
        let channels = self.faults.stick(channels, &mut scratch);
        self.actuators.command(channels, armed, t);
        self.actuators.advance(dt);
        if let Some(l) = &self.vehicle.launcher {
            let on_ground = self.ground_out.weight_on_wheels;
            l.update(&mut self.launch, t, armed, channels, on_ground);
        }
        // The flight condition at the start of the step, held over it (a power-driven
        // propeller integrates its shaft speed in it).
        let prop_input = self.propulsion_input();
        for (s, p) in self.propulsors.iter_mut().zip(&self.vehicle.propulsors) {
            p.advance_at(
                s,
                self.actuators.motor_command(p.channel),
                armed,
                dt,
                &prop_input,
            );
        }
        if let Some(g) = &self.vehicle.ground {
            // through the sanitiser, as every channel: NaN held, clamped, 0 disarmed
            self.ground_cmd = g.commands(&self.actuators.sanitised());
        }
        self.update_wind(t);
        let alpha_before = self.flow.alpha_rad;

        let sanitised = self.actuators.sanitised();
        let mut effectors = Effectors {
            deflections: self.actuators.deflections(),
            surface_rad: self.actuators.surface_deflections_rad(),
            channels: &sanitised,
            propulsors: &self.propulsors,
            ground_state: &self.ground_state,
            ground_cmd: &self.ground_cmd,
            alpha_dot_rps: self.alpha_dot_rps,
            launch_force_b: self.launch_force_b(),
            ground_wrench: None,
        };
        let x0 = self.state.to_vector();
        let mut integrator = self.integrator.clone();
        // Every method evaluates at x0 first, whose position the last refresh had: its
        // altitude and air are known (the attitude, normalised again by from_vector, and
        // the wind, advanced since, are not). So is the ground's wrench there, found for
        // the same friction state, if the ground commands are those it was found with and
        // the state comes back from the vector bit for bit.
        let mut at_x0 = Some(&self.flow.at);
        // (Out of reach there is nothing to reuse: the wrench is zero at once.)
        let reuse = !self.ground_out_clear
            && same_bits(&self.ground_cmd.steer, &self.aux_fx.ground_cmd.steer)
            && same_bits(&self.ground_cmd.brake, &self.aux_fx.ground_cmd.brake)
            && same_bits(
                RigidBodyState::from_vector(&x0).to_vector().as_slice(),
                x0.as_slice(),
            );
        let mut ground_at_x0 = reuse.then_some(self.ground_out.wrench);
        let x1 = integrator.step(t, &x0, dt, |_, x| {
            let x = RigidBodyState::from_vector(x);
            let at = self.air_at_with(&x, at_x0.take());
            effectors.ground_wrench = ground_at_x0.take();
            self.evaluate_in(&x, at, &effectors).derivative
        });
        let next = RigidBodyState::from_vector(&x1);
        self.steps += 1;
        if !next.is_finite() {
            self.stop = Some(Stop::Diverged { t_s: self.time_s() });
            self.sample_sensors();
            return;
        }
        self.integrator = integrator;
        self.state = next;

        if self.vehicle.ground.is_some() && self.height_agl_m(&self.state) <= self.ground_reach_m {
            self.update_ground_in_reach();
            self.refresh_with_ground();
        } else {
            if self.vehicle.ground.is_some() {
                self.ground_pending = Some(self.state);
            }
            self.refresh();
        }
        self.alpha_dot_rps = alpha_rate(alpha_before, self.flow.alpha_rad, self.flow.tas_mps, dt);
        if let Some(g) = &self.vehicle.ground
            && let Some(reason) = g.impact(&self.ground_out)
        {
            self.stop = Some(Stop::Crashed {
                t_s: self.time_s(),
                reason,
            });
        }
        self.sample_sensors();
    }

    /// The state derivative with the effectors at steady state for `channels` (servos at
    /// their targets, motors at their steady speeds): what trim drives to zero.
    pub fn steady_derivative(
        &self,
        x: &RigidBodyState,
        channels: &ChannelCommands,
        armed: bool,
    ) -> StateVector {
        self.steady_derivative_with_alpha_dot(x, channels, armed, 0.0)
    }

    /// As [`World::steady_derivative`], with a given rate of change of the angle of attack
    /// (for linearisations, where the alpha-dot derivatives matter).
    pub fn steady_derivative_with_alpha_dot(
        &self,
        x: &RigidBodyState,
        channels: &ChannelCommands,
        armed: bool,
        alpha_dot_rps: f64,
    ) -> StateVector {
        let mut actuators = self.vehicle.actuators.clone();
        actuators.command(channels, armed, 0.0);
        actuators.settle();
        let propulsors: Vec<PropulsorState> = self
            .vehicle
            .propulsors
            .iter()
            .map(|p| p.steady_state(actuators.motor_command(p.channel), armed))
            .collect();
        let ground_cmd = match &self.vehicle.ground {
            Some(g) => g.commands(&actuators.sanitised()),
            None => GroundCommands::default(),
        };
        let sanitised = actuators.sanitised();
        let effectors = Effectors {
            deflections: actuators.deflections(),
            surface_rad: actuators.surface_deflections_rad(),
            channels: &sanitised,
            propulsors: &propulsors,
            ground_state: &self.ground_state,
            ground_cmd: &ground_cmd,
            alpha_dot_rps,
            launch_force_b: Vec3::zeros(),
            ground_wrench: None,
        };
        self.evaluate(x, &effectors).derivative
    }

    /// The launcher's force over the coming step (zero without a launcher).
    fn launch_force_b(&self) -> Vec3 {
        match &self.vehicle.launcher {
            Some(l) => l.force_b(&self.launch),
            None => Vec3::zeros(),
        }
    }

    /// One held step: the kinematics of unaccelerated motion (body velocity and rates
    /// constant), the applied forces replaced by the one that holds it.
    fn step_held(&mut self) {
        let t = self.time_s();
        // the air goes on moving past the held vehicle
        self.update_wind(t);
        let x0 = self.state.to_vector();
        let mut integrator = self.integrator.clone();
        let x1 = integrator.step(t, &x0, self.dt_s, |_, x| {
            self.held_derivative(&RigidBodyState::from_vector(x))
        });
        self.steps += 1;
        let next = RigidBodyState::from_vector(&x1);
        if next.is_finite() {
            self.state = next;
        }
        self.refresh();
        self.sample_sensors();
    }

    /// Advance the wind model over the step starting at `t` (turbulence and gusts are then
    /// held over it).
    fn update_wind(&mut self, t: f64) {
        self.env.wind.update(&WindInput {
            t_s: t,
            dt_s: self.dt_s,
            alt_agl_m: self.env.earth.altitude(&self.state.position_e)
                - self.env.earth.home().alt_m,
            airspeed_mps: self.flow.tas_mps,
            // read by the turbulence alone
            heading_rad: if self.env.wind.uses_heading() {
                self.heading_rad()
            } else {
                0.0
            },
        });
    }

    /// The state derivative of held motion: the free kinematics with zero body
    /// accelerations.
    fn held_derivative(&self, x: &RigidBodyState) -> StateVector {
        let earth = &self.env.earth;
        let mut d = eom::derivative(
            x,
            &Wrench::default(),
            &self.vehicle.mass,
            &earth.gravity_e(&x.position_e),
            &earth.omega_ie_e(),
        );
        d.fixed_rows_mut::<3>(3).fill(0.0);
        d.fixed_rows_mut::<3>(10).fill(0.0);
        d
    }

    /// Put the vehicle at a new state and make it the initial condition (trim, tests).
    pub fn set_initial_state(&mut self, x: RigidBodyState) {
        self.initial_state = x;
        self.reset();
    }

    /// Put the effectors at steady state for `channels` (servos at target, motors at speed),
    /// so a trimmed start has no transient.
    pub fn settle_effectors(&mut self, channels: &ChannelCommands, armed: bool) {
        self.actuators.command(channels, armed, self.time_s());
        self.actuators.settle();
        let prop_input = self.propulsion_input();
        for (s, p) in self.propulsors.iter_mut().zip(&self.vehicle.propulsors) {
            *s = p.steady_state_at(self.actuators.motor_command(p.channel), armed, &prop_input);
        }
        self.refresh();
    }

    /// The propulsors' flight condition at the current state (from the flight condition
    /// of the last step or reset).
    fn propulsion_input(&self) -> PropulsionInput {
        PropulsionInput {
            v_air_b: self.flow.at.v_air_b,
            omega_b: self.flow.at.omega_earth_b,
            density_kgpm3: self.flow.at.air.density_kgpm3,
            altitude_m: self.env.earth.altitude(&self.state.position_e),
        }
    }
}

/// Rate of change of the angle of attack from two successive steps, faded out below about
/// 1 m/s where alpha is not defined (the alpha-dot derivative then has nothing to act on).
fn alpha_rate(alpha_before: f64, alpha_after: f64, tas_mps: f64, dt: f64) -> f64 {
    let mut d = alpha_after - alpha_before;
    if d > std::f64::consts::PI {
        d -= 2.0 * std::f64::consts::PI;
    } else if d < -std::f64::consts::PI {
        d += 2.0 * std::f64::consts::PI;
    }
    let fade = tas_mps * tas_mps / (tas_mps * tas_mps + 1.0);
    let rate = d / dt * fade;
    if rate.is_finite() { rate } else { 0.0 }
}
