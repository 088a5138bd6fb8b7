//! The forces and moments at one state: the air the vehicle moves through (atmosphere,
//! wind, air data), then the aerodynamic, propulsive, ground and launcher wrenches and the
//! state derivative of the equations of motion (Stevens & Lewis eqs. 1.7-18 to 1.7-21, in
//! [`crate::dynamics::eom`]). Part of [`super::World`], split out as one job.
//!
//! May use: [`crate::aero`], [`crate::atmosphere`], [`crate::dynamics`], [`crate::frames`]
//! and the rest of [`crate::sim`] (the world); nothing above the simulation.

use super::*;

impl World {
    /// The air at one state and how the vehicle moves through it.
    pub(super) fn air_at(&self, x: &RigidBodyState) -> AirAt {
        self.air_at_with(x, None)
    }

    /// As [`World::air_at`], given the air `known` at `x`'s position (its altitude and
    /// still air are taken, and its air data where the air velocity comes out the same bit
    /// for bit).
    pub(super) fn air_at_with(&self, x: &RigidBodyState, known: Option<&AirAt>) -> AirAt {
        let earth = &self.env.earth;
        let (alt, air) = match known {
            Some(k) => (k.alt_m, k.air),
            None => {
                let alt = earth.altitude(&x.position_e);
                (alt, atmosphere::us1976(alt, self.env.atmosphere.delta_t_k))
            }
        };
        let wind_ned = self.env.wind.wind_ned(alt - earth.home().alt_m);
        let omega_ie_e = earth.omega_ie_e();
        let omega_ie_b = x.attitude.inverse_transform_vector(&omega_ie_e);
        let omega_earth_b = x.omega_b - omega_ie_b;

        let wind_b = if wind_ned == Vec3::zeros() {
            Vec3::zeros()
        } else {
            let wind_e = earth
                .ned_from_e(&x.position_e)
                .inverse_transform_vector(&wind_ned);
            x.attitude.inverse_transform_vector(&wind_e)
        };
        let v_air_b = x.velocity_b - wind_b;
        let air_data = known.and_then(|k| {
            k.air_data
                .filter(|_| same_bits(k.v_air_b.as_slice(), v_air_b.as_slice()))
        });
        AirAt {
            alt_m: alt,
            air,
            wind_ned,
            omega_ie_e,
            omega_earth_b,
            v_air_b,
            air_data,
        }
    }

    /// Forces, moments and the state derivative at one state.
    pub(super) fn evaluate(&self, x: &RigidBodyState, fx: &Effectors) -> Evaluation {
        self.evaluate_in(x, self.air_at(x), fx)
    }

    /// As [`World::evaluate`], with the air at `x` already known.
    pub(super) fn evaluate_in(&self, x: &RigidBodyState, at: AirAt, fx: &Effectors) -> Evaluation {
        let earth = &self.env.earth;
        let AirAt {
            alt_m: alt,
            air,
            wind_ned,
            omega_ie_e,
            omega_earth_b,
            v_air_b,
            air_data,
        } = at;

        let mut wrench = Wrench::default();
        let aero_out = match &self.vehicle.aero {
            Some(model) => {
                let out = aero::forces_in(
                    model,
                    &AeroInput {
                        v_air_b,
                        omega_b: omega_earth_b,
                        alpha_dot_rps: fx.alpha_dot_rps,
                        density_kgpm3: air.density_kgpm3,
                        speed_of_sound_mps: air.speed_of_sound_mps,
                        deflections: fx.deflections,
                        altitude_m: alt,
                        channels: fx.channels,
                        surface_rad: fx.surface_rad,
                    },
                    air_data.unwrap_or_else(|| aero::air_data(&v_air_b)),
                    &mut self.aero_registers.borrow_mut(),
                );
                wrench += Wrench {
                    force_b: out.force_b,
                    moment_b: out.moment_b,
                };
                out
            }
            // the air data of a vehicle without a model are for the auxiliary outputs alone
            None => AeroOutput::default(),
        };

        let prop_input = PropulsionInput {
            v_air_b,
            omega_b: omega_earth_b,
            density_kgpm3: air.density_kgpm3,
            altitude_m: alt,
        };
        for (i, (p, s)) in self
            .vehicle
            .propulsors
            .iter()
            .zip(fx.propulsors)
            .enumerate()
        {
            let w = p.wrench_tilted(s, &prop_input, fx.surface_rad).wrench;
            let k = self.faults.propulsor_factor(i);
            wrench += Wrench {
                force_b: w.force_b * k,
                moment_b: w.moment_b * k,
            };
        }

        wrench += match fx.ground_wrench {
            Some(w) => w,
            None => self.ground_wrench(x, fx.ground_state, fx.ground_cmd),
        };
        wrench.force_b += fx.launch_force_b;

        let gravity_e = earth.gravity_e(&x.position_e);
        let derivative = eom::derivative(x, &wrench, &self.vehicle.mass, &gravity_e, &omega_ie_e);
        Evaluation {
            derivative,
            wrench,
            air,
            air_velocity_b: v_air_b,
            wind_ned,
            aero: aero_out,
            gravity_e,
        }
    }
}

/// Whether two slices hold the same numbers bit for bit (unlike `==`, which takes -0 for
/// +0).
pub(super) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Air data for a vehicle without an aerodynamic model.
pub(super) fn air_data_only(v_air_b: &Vec3, air: &AirState) -> AeroOutput {
    let (alpha, beta, v) = aero::air_data(v_air_b);
    AeroOutput {
        alpha_rad: alpha,
        beta_rad: beta,
        tas_mps: v,
        qbar_pa: 0.5 * air.density_kgpm3 * v * v,
        mach: if air.speed_of_sound_mps > 0.0 {
            v / air.speed_of_sound_mps
        } else {
            0.0
        },
        ..AeroOutput::default()
    }
}
