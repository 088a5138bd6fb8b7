//! The contact model: each contact's spring-damper normal force, its friction force for
//! the held friction state, the ground wrench about the CG ([`forces`]), and the steering
//! and brake commands read from the channels (where the points are and how they move is
//! [`super::kinematics`]).
//!
//! May use: [`crate::dynamics`] (the wrench), [`crate::frames`], the validated model
//! ([`super::GroundModel`]), the contact kinematics ([`super::kinematics`]) and the
//! friction state and limits ([`super::GroundState`]); nothing above physics.

use super::friction::friction_coefficients;
use super::kinematics::{Kinematics, clamp_abs, dot2, finite_or_zero, kinematics, wheel_axes};
use super::{Contact, ContactInput, GroundCommands, GroundModel, GroundState, MAX_CONTACTS};
use crate::dynamics::Wrench;
use crate::frames::{Vec3, dcm, planar_norm};
use nalgebra::Matrix3;

/// What one contact does at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactInfo {
    /// Contact point (unloaded), local NED, m.
    pub position_ned_m: Vec3,
    /// Compression d >= 0, m.
    pub compression_m: f64,
    /// Downward velocity of the contact point (positive into the ground), m/s.
    pub sink_rate_mps: f64,
    /// Normal force N >= 0, N.
    pub normal_force_n: f64,
    /// Friction force, local NED (down component 0), N.
    pub friction_ned_n: Vec3,
    /// Horizontal deflection of the friction bristle (contact minus anchor), NED, m.
    pub deflection_ned_m: Vec3,
    /// Sink rate at which the contact touched down in the latest step (0 if it did not).
    pub touchdown_sink_rate_mps: f64,
    /// The contact point is below the ground (d > 0).
    pub touching: bool,
    /// The contact slides (kinetic friction), from the state.
    pub sliding: bool,
}

/// The ground's force and moment and what each contact does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundOutput {
    /// Force and moment about the CG, body axes.
    pub wrench: Wrench,
    /// The first [`GroundOutput::count`] entries are the model's contacts, in order.
    pub contacts: [ContactInfo; MAX_CONTACTS],
    pub count: usize,
    /// Some contact carries load.
    pub weight_on_wheels: bool,
    /// Sum of the normal forces, N.
    pub total_normal_force_n: f64,
    /// Height of the CG above the ground plane, m.
    pub height_agl_m: f64,
    /// False when the input was not finite (the output is then all zero).
    pub valid: bool,
}

impl Default for GroundOutput {
    fn default() -> Self {
        GroundOutput {
            wrench: Wrench::default(),
            contacts: [ContactInfo::default(); MAX_CONTACTS],
            count: 0,
            weight_on_wheels: false,
            total_normal_force_n: 0.0,
            height_agl_m: 0.0,
            valid: false,
        }
    }
}

/// Ground force and moment about the CG in body axes, and what every contact does, for the
/// friction state `state` (held over a step). Pure; no allocation.
pub fn forces(
    model: &GroundModel,
    state: &GroundState,
    input: &ContactInput,
    cmd: &GroundCommands,
) -> GroundOutput {
    let mut out = GroundOutput::default();
    forces_into(model, state, input, cmd, &mut out);
    out
}

/// [`forces`] written into `out` in place: afterwards `*out == forces(..)`, for an `out`
/// whose contacts from its `count` on are defaults (as in every output of this module).
/// No allocation, and no copy of the whole output.
pub fn forces_into(
    model: &GroundModel,
    state: &GroundState,
    input: &ContactInput,
    cmd: &GroundCommands,
    out: &mut GroundOutput,
) {
    contact_pass(model, input, Some(out), |i, c, k, c_nb| {
        contact_force(i, c, state, k, cmd, c_nb)
    });
}

/// The wrench of [`forces`] alone, without its per-contact report (what a derivative
/// evaluation needs). Pure; no allocation.
pub fn wrench(
    model: &GroundModel,
    state: &GroundState,
    input: &ContactInput,
    cmd: &GroundCommands,
) -> Wrench {
    contact_pass(model, input, None, |i, c, k, c_nb| {
        contact_force(i, c, state, k, cmd, c_nb)
    })
}

/// The friction state advanced at `input` ([`GroundState::update`]) and the forces at the
/// same input for the advanced state into `out` ([`forces_into`], same precondition on
/// `out`), in one pass over the contacts: each contact's kinematics serve both. The result
/// is that of the update followed by [`forces`]: a contact's update reads and writes its own
/// entries of the state only, and its force reads them after its update.
pub fn update_and_forces(
    model: &GroundModel,
    state: &mut GroundState,
    input: &ContactInput,
    cmd: &GroundCommands,
    out: &mut GroundOutput,
) {
    contact_pass(model, input, Some(out), |i, c, k, c_nb| {
        state.update_contact(i, c, k, cmd, c_nb);
        contact_force(i, c, state, k, cmd, c_nb)
    });
}

/// The force of one contact: its report (normal force, friction and deflection zero), and
/// what a loaded contact adds.
struct ContactForce {
    info: ContactInfo,
    loaded: Option<Loaded>,
}

/// What a loaded contact adds to the wrench and to its report.
struct Loaded {
    /// Normal and friction force, body axes, N.
    force_b: Vec3,
    /// Where it acts: the ground point below the contact, body axes from the CG, m.
    at_ground_b: Vec3,
    /// Normal force N, N.
    normal_n: f64,
    /// Friction force (north, east), N.
    friction: [f64; 2],
    /// Bristle deflection (north, east), m.
    delta: [f64; 2],
}

/// Contact `i`'s force at its kinematics `k` for the friction state `state`.
#[inline]
fn contact_force(
    i: usize,
    c: &Contact,
    state: &GroundState,
    k: &Kinematics,
    cmd: &GroundCommands,
    c_nb: &Matrix3<f64>,
) -> ContactForce {
    let sliding = state.sliding[i];
    let info = ContactInfo {
        position_ned_m: k.position_ned,
        compression_m: k.compression,
        sink_rate_mps: k.velocity_ned.z,
        normal_force_n: 0.0,
        friction_ned_n: Vec3::zeros(),
        deflection_ned_m: Vec3::zeros(),
        touchdown_sink_rate_mps: state.touchdown_sink_rate_mps[i],
        touching: k.compression > 0.0,
        sliding,
    };
    if !(k.normal > 0.0) {
        return ContactForce { info, loaded: None };
    }
    let n = k.normal;
    let p = [k.position_ned.x, k.position_ned.y];
    let v = [k.velocity_ned.x, k.velocity_ned.y];
    let delta = match state.anchor_ne_m(i) {
        Some(a) => [p[0] - a[0], p[1] - a[1]],
        None => [0.0, 0.0],
    };
    let kt = c.tangential_stiffness_npm;
    let ct = c.tangential_damping_nspm;
    let trial = [-kt * delta[0] - ct * v[0], -kt * delta[1] - ct * v[1]];
    let (mu_roll, mu) = friction_coefficients(c, sliding, cmd.brake[i]);
    let friction = match wheel_axes(c, cmd.steer[i], c_nb) {
        None => {
            let limit = mu * n;
            let len = planar_norm(trial[0], trial[1]);
            if len > limit {
                let s = limit / len;
                [trial[0] * s, trial[1] * s]
            } else {
                trial
            }
        }
        Some((e_r, e_l)) => {
            let f_r = clamp_abs(dot2(trial, e_r), mu_roll * n);
            let f_l = clamp_abs(dot2(trial, e_l), mu * n);
            [f_r * e_r[0] + f_l * e_l[0], f_r * e_r[1] + f_l * e_l[1]]
        }
    };
    let c_bn = c_nb.transpose();
    let force_ned = Vec3::new(friction[0], friction[1], -n);
    ContactForce {
        info,
        loaded: Some(Loaded {
            force_b: c_bn * force_ned,
            at_ground_b: c.position_b + c_bn * Vec3::new(0.0, 0.0, -k.compression),
            normal_n: n,
            friction,
            delta,
        }),
    }
}

/// One pass over the contacts at `input`: `force` gives each contact's force from its
/// kinematics; their wrench about the CG, and the report into `out` when given (a default
/// output for a non-finite input or result, whose wrench is then zero).
fn contact_pass(
    model: &GroundModel,
    input: &ContactInput,
    mut out: Option<&mut GroundOutput>,
    mut force: impl FnMut(usize, &Contact, &Kinematics, &Matrix3<f64>) -> ContactForce,
) -> Wrench {
    if !input.is_finite() {
        if let Some(o) = out {
            *o = GroundOutput::default();
        }
        return Wrench::default();
    }
    let c_nb = dcm(&input.attitude);
    let count = model.contacts.len().min(MAX_CONTACTS);
    if let Some(o) = out.as_deref_mut() {
        o.height_agl_m = input.height_agl_m();
        // the entries past the new count back to their defaults
        for info in o.contacts.iter_mut().take(o.count).skip(count) {
            *info = ContactInfo::default();
        }
        o.count = count;
    }
    let mut total_normal_force_n = 0.0;
    let mut wrench = Wrench::default();
    for (i, c) in model.contacts.iter().enumerate().take(MAX_CONTACTS) {
        let k = kinematics(c, input, &c_nb);
        let f = force(i, c, &k, &c_nb);
        let mut info = f.info;
        if let Some(l) = f.loaded {
            wrench.force_b += l.force_b;
            wrench.moment_b += l.at_ground_b.cross(&l.force_b);
            info.normal_force_n = l.normal_n;
            info.friction_ned_n = Vec3::new(l.friction[0], l.friction[1], 0.0);
            info.deflection_ned_m = Vec3::new(l.delta[0], l.delta[1], 0.0);
            total_normal_force_n += l.normal_n;
        }
        if let Some(o) = out.as_deref_mut() {
            o.contacts[i] = info;
        }
    }
    let finite = wrench.force_b.iter().all(|v| v.is_finite())
        && wrench.moment_b.iter().all(|v| v.is_finite())
        && total_normal_force_n.is_finite();
    if !finite {
        if let Some(o) = out {
            *o = GroundOutput::default();
        }
        return Wrench::default();
    }
    if let Some(o) = out {
        o.total_normal_force_n = total_normal_force_n;
        o.wrench = wrench;
        o.weight_on_wheels = total_normal_force_n > 0.0;
        o.valid = true;
    }
    wrench
}

impl GroundModel {
    /// Steering and brake commands of every contact from the autopilot output channels as
    /// the channel sanitiser leaves them (the world passes `Actuators::sanitised`: NaN held,
    /// 0 disarmed; normalised: steering -1..1, brake 0..1). A missing channel, or a contact without a
    /// channel, gets 0.
    pub fn commands(&self, channels: &[f64]) -> GroundCommands {
        let mut cmd = GroundCommands::default();
        let read = |ch: Option<usize>| {
            ch.and_then(|ch| channels.get(ch).copied())
                .map(finite_or_zero)
                .unwrap_or(0.0)
        };
        for (i, c) in self.contacts.iter().enumerate().take(MAX_CONTACTS) {
            cmd.steer[i] = read(c.steering_channel).clamp(-1.0, 1.0);
            cmd.brake[i] = read(c.brake_channel).clamp(0.0, 1.0);
        }
        cmd
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::three_point;
    use super::*;
    use crate::frames::quat_from_euler;

    /// The rolling direction of a level wheel at heading psi steered by delta points at
    /// psi + delta, the lateral one 90 deg to its right; a skid has none (to 1e-14: a few
    /// roundings of the rotation).
    #[test]
    fn wheel_axes_follow_heading_and_steering() {
        let model = three_point();
        let psi = 0.4f64;
        let c_nb = dcm(&quat_from_euler(0.0, 0.0, psi));
        let (e_r, e_l) = wheel_axes(&model.contacts[0], 0.5, &c_nb).unwrap();
        let a = psi + 0.5 * 30f64.to_radians();
        assert!((e_r[0] - a.cos()).abs() < 1e-14 && (e_r[1] - a.sin()).abs() < 1e-14);
        assert!((e_l[0] + a.sin()).abs() < 1e-14 && (e_l[1] - a.cos()).abs() < 1e-14);
        assert!(wheel_axes(&model.contacts[3], 0.5, &c_nb).is_none());
        // not steerable: the command does nothing
        let (e_r, _) = wheel_axes(&model.contacts[1], 1.0, &c_nb).unwrap();
        assert!((e_r[0] - psi.cos()).abs() < 1e-14);
    }

    #[test]
    fn clamp_abs_never_panics() {
        assert_eq!(clamp_abs(3.0, 1.0), 1.0);
        assert_eq!(clamp_abs(-3.0, 1.0), -1.0);
        assert_eq!(clamp_abs(0.5, 1.0), 0.5);
        assert_eq!(clamp_abs(0.5, 0.0), 0.0);
        assert!(clamp_abs(f64::NAN, 1.0).is_nan());
        assert_eq!(clamp_abs(2.0, f64::NAN), 2.0);
    }
}
