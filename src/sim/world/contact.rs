//! The ground as the world sees it: the contact input of a state, whether the ground is
//! in reach, and its forces.
//!
//! May use: [`crate::dynamics`], [`crate::ground`] and the rest of the world ([`super`]);
//! nothing above the simulation.

use super::World;
use crate::dynamics::RigidBodyState;
use crate::dynamics::eom::Wrench;
use crate::ground::{self, ContactInput, GroundCommands, GroundOutput, GroundState};

impl World {
    /// The ground model's view of a state: NED position relative to home (the ground is the
    /// plane through home), Earth-relative velocity and rates.
    pub(super) fn contact_input(&self, x: &RigidBodyState) -> ContactInput {
        let earth = &self.env.earth;
        let ned_from_e = earth.ned_from_e(&x.position_e);
        let omega_ie_b = x.attitude.inverse_transform_vector(&earth.omega_ie_e());
        ContactInput {
            position_ned_m: earth.ned_from_home(&x.position_e),
            ground_down_m: 0.0,
            attitude: ned_from_e * x.attitude,
            velocity_b: x.velocity_b,
            omega_b: x.omega_b - omega_ie_b,
        }
    }

    /// The ground contact at the current state into `ground_out`, in place, as
    /// [`ground::forces`] gives it; skipped (airborne, zero force: the report cleared, the
    /// height set) when the CG is higher above the ground than any contact reaches, which
    /// is most of every flight.
    pub(super) fn update_ground_out(&mut self) {
        let Some(g) = &self.vehicle.ground else {
            return; // the default, all the world's life
        };
        let height = self.height_agl_m(&self.state);
        if height > self.ground_reach_m {
            if !self.ground_out_clear {
                self.ground_out = GroundOutput::default();
                self.ground_out_clear = true;
            }
            self.ground_out.valid = true;
            self.ground_out.height_agl_m = height;
            return;
        }
        let input = self.contact_input(&self.state);
        let cmd = &self.ground_cmd;
        match &self.ground_pending {
            Some(p) => {
                let mut applied = self.ground_state;
                applied.update(g, &self.contact_input(p), cmd);
                ground::forces_into(g, &applied, &input, cmd, &mut self.ground_out);
            }
            None => ground::forces_into(g, &self.ground_state, &input, cmd, &mut self.ground_out),
        }
        self.ground_out_clear = false;
    }

    /// After a step reached `state` with the ground in reach: the friction state advanced
    /// there (the pending update of the flight out of reach first) and the ground contact
    /// there into `ground_out`, what [`GroundState::update`] followed by
    /// [`World::update_ground_out`] give, in one pass over the contacts
    /// ([`ground::update_and_forces`]).
    pub(super) fn update_ground_in_reach(&mut self) {
        let Some(g) = &self.vehicle.ground else {
            return;
        };
        if let Some(p) = self.ground_pending.take() {
            let earlier = self.contact_input(&p);
            self.ground_state.update(g, &earlier, &self.ground_cmd);
        }
        let input = self.contact_input(&self.state);
        ground::update_and_forces(
            g,
            &mut self.ground_state,
            &input,
            &self.ground_cmd,
            &mut self.ground_out,
        );
        self.ground_out_clear = false;
    }

    /// Height of the CG above the ground plane through home, m: the contact input's
    /// [`ContactInput::height_agl_m`], from the position alone.
    pub(super) fn height_agl_m(&self, x: &RigidBodyState) -> f64 {
        0.0 - self.env.earth.ned_from_home(&x.position_e).z
    }

    /// The ground's force and moment alone (as [`World::ground_output`], without building
    /// its per-contact report).
    pub(super) fn ground_wrench(
        &self,
        x: &RigidBodyState,
        state: &GroundState,
        cmd: &GroundCommands,
    ) -> Wrench {
        let Some(g) = &self.vehicle.ground else {
            return Wrench::default();
        };
        if self.height_agl_m(x) > self.ground_reach_m {
            return Wrench::default();
        }
        let input = self.contact_input(x);
        match &self.ground_pending {
            Some(p) => {
                let mut applied = *state;
                applied.update(g, &self.contact_input(p), cmd);
                ground::wrench(g, &applied, &input, cmd)
            }
            None => ground::wrench(g, state, &input, cmd),
        }
    }
}
