//! The friction state: one bristle anchor and one stick/slide flag per contact, advanced
//! once per step ([`GroundState::update`]), and the friction limits of a contact.
//!
//! May use: [`crate::frames`], the validated model ([`super::GroundModel`]) and the contact
//! kinematics of [`super::kinematics`]; nothing above physics.

use super::kinematics::{Kinematics, clamp_abs, dot2, finite_or_zero, kinematics, wheel_axes};
use super::{Contact, ContactInput, GroundCommands, GroundModel, MAX_CONTACTS, STICK_SPEED_MPS};
use crate::frames::{dcm, planar_norm};
use nalgebra::Matrix3;

/// The friction state: one anchor and one stick/slide flag per contact. Advanced once per
/// step by [`GroundState::update`]; held constant inside the integrator's stages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundState {
    pub(super) anchor_ne_m: [[f64; 2]; MAX_CONTACTS],
    pub(super) anchored: [bool; MAX_CONTACTS],
    pub(super) sliding: [bool; MAX_CONTACTS],
    pub(super) touching: [bool; MAX_CONTACTS],
    pub(super) sink_rate_mps: [f64; MAX_CONTACTS],
    pub(super) touchdown_sink_rate_mps: [f64; MAX_CONTACTS],
}

impl Default for GroundState {
    /// No anchors yet: until the first [`GroundState::update`] every contact is anchored
    /// where it is (no elastic friction, only the damper).
    fn default() -> Self {
        GroundState {
            anchor_ne_m: [[0.0; 2]; MAX_CONTACTS],
            anchored: [false; MAX_CONTACTS],
            sliding: [false; MAX_CONTACTS],
            touching: [false; MAX_CONTACTS],
            sink_rate_mps: [0.0; MAX_CONTACTS],
            touchdown_sink_rate_mps: [0.0; MAX_CONTACTS],
        }
    }
}

/// The friction limits of a contact: (rolling, lateral or isotropic), as coefficients.
pub(super) fn friction_coefficients(c: &Contact, sliding: bool, brake: f64) -> (f64, f64) {
    let mu = if sliding {
        c.dynamic_friction
    } else {
        c.static_friction
    };
    let b = finite_or_zero(brake).clamp(0.0, 1.0);
    ((c.rolling_friction + b * c.brake_friction).min(mu), mu)
}

impl GroundState {
    /// Every contact anchored where it is now (start at rest: zero friction force).
    pub fn anchored_at(model: &GroundModel, input: &ContactInput) -> Self {
        let mut s = GroundState::default();
        if !input.is_finite() {
            return s;
        }
        let c_nb = dcm(&input.attitude);
        for (i, c) in model.contacts.iter().enumerate().take(MAX_CONTACTS) {
            let k = kinematics(c, input, &c_nb);
            s.anchor_ne_m[i] = [k.position_ned.x, k.position_ned.y];
            s.anchored[i] = true;
            s.touching[i] = k.compression > 0.0;
            s.sink_rate_mps[i] = k.velocity_ned.z;
        }
        s
    }

    /// Whether contact `i` slides (kinetic friction).
    pub fn is_sliding(&self, i: usize) -> bool {
        i < MAX_CONTACTS && self.sliding[i]
    }

    /// The anchor (north, east) of contact `i`, m, if it has one.
    pub fn anchor_ne_m(&self, i: usize) -> Option<[f64; 2]> {
        (i < MAX_CONTACTS && self.anchored[i]).then(|| self.anchor_ne_m[i])
    }

    /// Advance the friction state once per step, at the state reached by the step (module
    /// documentation): drag the anchors so that no bristle stretches beyond its limit,
    /// switch between sticking and sliding, and re-anchor contacts off the ground. A
    /// non-finite input leaves the state unchanged.
    pub fn update(&mut self, model: &GroundModel, input: &ContactInput, cmd: &GroundCommands) {
        if !input.is_finite() {
            return;
        }
        let c_nb = dcm(&input.attitude);
        for (i, c) in model.contacts.iter().enumerate().take(MAX_CONTACTS) {
            let k = kinematics(c, input, &c_nb);
            self.update_contact(i, c, &k, cmd, &c_nb);
        }
    }

    /// The update of contact `i` alone ([`GroundState::update`]), at its kinematics `k`
    /// under the attitude `c_nb` (body -> NED). Touches index `i` only.
    #[inline]
    pub(super) fn update_contact(
        &mut self,
        i: usize,
        c: &Contact,
        k: &Kinematics,
        cmd: &GroundCommands,
        c_nb: &Matrix3<f64>,
    ) {
        let p = [k.position_ned.x, k.position_ned.y];
        let v = [k.velocity_ned.x, k.velocity_ned.y];
        let touching = k.compression > 0.0;
        self.touchdown_sink_rate_mps[i] = if touching && !self.touching[i] {
            self.sink_rate_mps[i].max(k.velocity_ned.z)
        } else {
            0.0
        };
        self.touching[i] = touching;
        self.sink_rate_mps[i] = k.velocity_ned.z;
        if !(k.normal > 0.0) {
            self.anchor_ne_m[i] = p;
            self.anchored[i] = true;
            self.sliding[i] = false;
            return;
        }
        let mut delta = match self.anchor_ne_m(i) {
            Some(a) => [p[0] - a[0], p[1] - a[1]],
            None => [0.0, 0.0],
        };
        let kt = c.tangential_stiffness_npm;
        let n = k.normal;
        let kinetic_max = c.dynamic_friction * n / kt;
        let static_max = c.static_friction * n / kt;
        match wheel_axes(c, cmd.steer[i], c_nb) {
            None => {
                let len = planar_norm(delta[0], delta[1]);
                if !self.sliding[i] && len > static_max {
                    self.sliding[i] = true;
                }
                if self.sliding[i] {
                    if len > kinetic_max {
                        let s = kinetic_max / len;
                        delta = [delta[0] * s, delta[1] * s];
                    }
                    if planar_norm(v[0], v[1]) < STICK_SPEED_MPS {
                        self.sliding[i] = false;
                    }
                }
            }
            Some((e_r, e_l)) => {
                let mut d_l = dot2(delta, e_l);
                if !self.sliding[i] && d_l.abs() > static_max {
                    self.sliding[i] = true;
                }
                if self.sliding[i] {
                    d_l = clamp_abs(d_l, kinetic_max);
                    if dot2(v, e_l).abs() < STICK_SPEED_MPS {
                        self.sliding[i] = false;
                    }
                }
                let (mu_roll, _) = friction_coefficients(c, self.sliding[i], cmd.brake[i]);
                let d_r = clamp_abs(dot2(delta, e_r), mu_roll * n / kt);
                delta = [d_r * e_r[0] + d_l * e_l[0], d_r * e_r[1] + d_l * e_l[1]];
            }
        }
        self.anchor_ne_m[i] = [p[0] - delta[0], p[1] - delta[1]];
        self.anchored[i] = true;
    }
}
