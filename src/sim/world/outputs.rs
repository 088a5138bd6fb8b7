//! What the world derives from the state a step reached: the flight condition the next
//! step starts from, and the auxiliary outputs, evaluated when first read (module
//! documentation of [`super`]).
//!
//! May use: [`crate::aero`], [`crate::channels`], [`crate::dynamics`], [`crate::frames`], [`crate::ground`],
//! [`crate::propulsion`], [`crate::sensors`] and the rest of the world ([`super`]); nothing
//! above the simulation.

use super::{AirAt, Auxiliary, Effectors, World, air_data_only};
use crate::aero::Deflections;
use crate::dynamics::eom::{self, Wrench};
use crate::frames::{Vec3, euler_from_quat};
use crate::ground::GroundCommands;
use crate::propulsion::PropulsorState;
use crate::sensors::TrueState;
use std::cell::OnceCell;

/// What the next step needs of the state the last one reached: the flight condition
/// (evaluated as a derivative evaluation does; the ground contact is `World::ground_out`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Flow {
    pub(super) at: AirAt,
    /// Angle of attack, rad (as [`crate::aero::air_data`]); 0 without an aerodynamic
    /// model, the only reader of its rate.
    pub(super) alpha_rad: f64,
    pub(super) tas_mps: f64,
}

/// The effectors as the auxiliary outputs of the current state see them (as they were when
/// the state was reached), kept so that outputs evaluated later agree with the ones a step
/// would have evaluated at once. The friction state is not among them: it changes only
/// where a step reaches a new state.
#[derive(Clone, Debug)]
pub(super) struct AuxEffectors {
    pub(super) deflections: Deflections,
    pub(super) channels: [f64; crate::channels::CHANNELS],
    pub(super) surface_rad: Vec<f64>,
    pub(super) propulsors: Vec<PropulsorState>,
    pub(super) ground_cmd: GroundCommands,
    pub(super) alpha_dot_rps: f64,
    pub(super) launch_force_b: Vec3,
    pub(super) held: bool,
}

impl World {
    /// After the state or the effectors changed: the flight condition at the current
    /// state, the ground contact there, the effectors its auxiliary outputs will see, and
    /// those outputs forgotten.
    pub(super) fn refresh(&mut self) {
        self.update_ground_out();
        self.refresh_with_ground();
    }

    /// [`World::refresh`] when `ground_out` already holds the ground contact at the current
    /// state (a step that advanced the friction state found it in the same pass).
    pub(super) fn refresh_with_ground(&mut self) {
        let x = &self.state;
        let mut at = self.air_at(x);
        // The air data: for an aerodynamic model, which reads alpha's rate, in full (its
        // first evaluation of the next step, at this air velocity in still air, takes them);
        // without one the airspeed alone.
        let (alpha_rad, tas_mps) = if self.vehicle.aero.is_some() {
            let (alpha, beta, v) = crate::aero::air_data(&at.v_air_b);
            at.air_data = Some((alpha, beta, v));
            (alpha, v)
        } else {
            (0.0, at.v_air_b.norm())
        };
        self.flow = Flow {
            at,
            alpha_rad,
            tas_mps,
        };
        let launch_force_b = self.launch_force_b();
        let fx = &mut self.aux_fx;
        fx.deflections = self.actuators.deflections();
        fx.channels = self.actuators.sanitised();
        fx.surface_rad
            .copy_from_slice(self.actuators.surface_deflections_rad());
        fx.propulsors.clone_from(&self.propulsors);
        fx.ground_cmd = self.ground_cmd;
        fx.alpha_dot_rps = self.alpha_dot_rps;
        fx.launch_force_b = launch_force_b;
        fx.held = self.held;
        self.aux = OnceCell::new();
    }

    /// The heading (yaw psi of the attitude to local NED) at the current state, rad, as
    /// [`euler_from_quat`] gives it.
    pub(super) fn heading_rad(&self) -> f64 {
        let x = &self.state;
        let q = self.env.earth.ned_from_e(&x.position_e) * x.attitude;
        let (w, i, j, k) = (q.w, q.i, q.j, q.k);
        (2.0 * (w * k + i * j)).atan2(1.0 - 2.0 * (j * j + k * k))
    }

    /// The derived quantities at the current state evaluated afresh: what [`World::aux`]
    /// returns after a step (for benchmarks and checks; a step does this itself).
    pub fn evaluate_auxiliary(&self) -> Auxiliary {
        self.auxiliary()
    }

    /// The auxiliary outputs at the current state with the effectors it was reached with.
    pub(super) fn auxiliary(&self) -> Auxiliary {
        let x = &self.state;
        let fx = &self.aux_fx;
        let effectors = Effectors {
            deflections: fx.deflections,
            surface_rad: &fx.surface_rad,
            channels: &fx.channels,
            propulsors: &fx.propulsors,
            ground_state: &self.ground_state,
            ground_cmd: &fx.ground_cmd,
            alpha_dot_rps: fx.alpha_dot_rps,
            launch_force_b: fx.launch_force_b,
            // what update_ground_out found at this state, friction state and commands
            ground_wrench: Some(self.ground_out.wrench),
        };
        let ev = self.evaluate_in(x, self.flow.at, &effectors);
        let earth = &self.env.earth;
        let ned_from_e = earth.ned_from_e(&x.position_e);
        let attitude_ned = ned_from_e * x.attitude;
        let omega_ie_b = x.attitude.inverse_transform_vector(&earth.omega_ie_e());
        // Held: no body accelerations; the accelerometer reads the holding force, the
        // specific force that cancels gravity and the transport terms of the free motion.
        let (omega_dot_b, specific_force_b) = if fx.held {
            let free = eom::derivative(
                x,
                &Wrench::default(),
                &self.vehicle.mass,
                &ev.gravity_e,
                &earth.omega_ie_e(),
            );
            (Vec3::zeros(), -eom::velocity_dot(&free))
        } else {
            (
                eom::omega_dot(&ev.derivative),
                ev.wrench.force_b / self.vehicle.mass.mass_kg,
            )
        };
        Auxiliary {
            geodetic: earth.geodetic(&x.position_e),
            ned_from_home_m: earth.ned_from_home(&x.position_e),
            velocity_ned_mps: attitude_ned * x.velocity_b,
            attitude_ned,
            euler: euler_from_quat(&attitude_ned),
            omega_earth_b: x.omega_b - omega_ie_b,
            omega_dot_b,
            specific_force_b,
            air_velocity_b: ev.air_velocity_b,
            air: ev.air,
            wind_ned_mps: ev.wind_ned,
            aero: match &self.vehicle.aero {
                Some(_) => ev.aero,
                None => air_data_only(&ev.air_velocity_b, &ev.air),
            },
            gravity_mps2: ev.gravity_e.norm(),
        }
    }

    /// Each propulsor's pose and thrust at the current state, in the airframe's order:
    /// `each(i, position_b, axis_b, thrust_n)` with the position and thrust axis (body FRD)
    /// a tilt servo gives them and the thrust (N) the propulsion model gives at the flight
    /// condition and motor speeds the state was reached with, times the engine faults'
    /// factor. Evaluated afresh at each call (for a front end at its own rate; a step
    /// sums the wrenches itself).
    pub fn propulsor_poses(&self, mut each: impl FnMut(usize, Vec3, Vec3, f64)) {
        let at = &self.flow.at;
        let input = crate::propulsion::PropulsionInput {
            v_air_b: at.v_air_b,
            omega_b: at.omega_earth_b,
            density_kgpm3: at.air.density_kgpm3,
            altitude_m: at.alt_m,
        };
        let fx = &self.aux_fx;
        for (i, (p, s)) in self
            .vehicle
            .propulsors
            .iter()
            .zip(&fx.propulsors)
            .enumerate()
        {
            let (position_b, axis_b) = p.pose(&fx.surface_rad);
            let thrust_n = p.wrench_tilted(s, &input, &fx.surface_rad).thrust_n;
            each(
                i,
                position_b,
                axis_b,
                thrust_n * self.faults.propulsor_factor(i),
            );
        }
    }

    /// What the sensors see: the true state at the CG (the frozen state after a stop), with
    /// its height above the ground plane of the ground contact.
    pub fn true_state(&self) -> TrueState {
        let a = self.aux();
        TrueState {
            time_s: self.time_s(),
            position: a.geodetic,
            velocity_ned: a.velocity_ned_mps,
            attitude: a.attitude_ned,
            omega_b: self.state.omega_b,
            omega_dot_b: a.omega_dot_b,
            specific_force_b: a.specific_force_b,
            air_velocity_b: a.air_velocity_b,
            air: a.air,
            height_agl_m: self.height_agl_m(&self.state),
        }
    }
}
