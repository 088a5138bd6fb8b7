//! Ground contact: gear and hard points as spring-dampers with static, rolling and braking
//! friction, nose-wheel steering, the pose at which a vehicle rests, and crash detection.
//!
//! # The `[ground]` table of an airframe file
//!
//! ```toml
//! [ground]
//! crash_sink_rate_mps = 3.048    # optional (default 3.048 = 10 ft/s, see below)
//! max_load_factor = 10.0         # optional (default: not checked)
//! static_compression_m = 0.02    # optional, for defaulted stiffness (default 0.02)
//! damping_ratio = 0.8            # optional, for defaulted damping (default 0.8)
//!
//! [[ground.contacts]]
//! name = "nose"
//! kind = "wheel"                 # "wheel" | "skid"
//! position_m = [0.35, 0.0, 0.16] # body FRD from the CG, gear unloaded
//! max_steer_deg = 30.0           # optional: steerable wheel
//! steering_channel = 3           # optional: autopilot output channel 0..15 (the rudder)
//!
//! [[ground.contacts]]
//! name = "left_main"
//! kind = "wheel"
//! position_m = [-0.05, -0.2, 0.17]
//! stiffness_npm = 540.0          # optional (default: from the weight share, see below)
//! damping_nspm = 35.0            # optional (default: damping ratio, apparent mass)
//! static_friction = 0.8          # optional, mu_s (wheel 0.8, skid 1.0)
//! dynamic_friction = 0.5         # optional, mu_k <= mu_s (wheel 0.5, skid 1.0)
//! rolling_friction = 0.02        # optional, wheels only (default 0.02)
//! brake_friction = 0.78          # optional, wheels only (default mu_s - mu_r)
//! brake_channel = 7              # optional: brake command 0..1 from this channel
//!
//! [[ground.contacts]]
//! name = "right_main"
//! kind = "wheel"
//! position_m = [-0.05, 0.2, 0.17]
//! stiffness_npm = 540.0
//! damping_nspm = 35.0
//! brake_channel = 7
//!
//! [[ground.contacts]]
//! name = "left_wing_tip"
//! kind = "skid"                  # hard point: wing tip, tail, a quad's landing skid
//! position_m = [-0.05, -0.9, 0.0]
//!
//! [[ground.contacts]]
//! name = "right_wing_tip"
//! kind = "skid"
//! position_m = [-0.05, 0.9, 0.0]
//!
//! [[ground.contacts]]
//! name = "tail"
//! kind = "skid"
//! position_m = [-0.8, 0.0, 0.05]
//! ```
//!
//! Further optional keys of a contact: `tangential_stiffness_npm` and
//! `tangential_damping_nspm` (the friction "bristle"; defaults below).
//!
//! # Normal force
//!
//! The ground is the plane `down = ground_down_m` of the local NED frame at home (0: the
//! plane at home altitude), its normal is NED up. Contact point `i` at body position `r_i`
//! (unloaded) is at `p_i = r_cg + C_nb r_i` and moves with `v_i = C_nb (v_b + w_b x r_i)`
//! (Earth-relative velocity and body rate). Its compression and the normal force are
//!
//! ```text
//! d_i = max(0, p_i,down - ground_down)          d_i' = v_i,down  (the contact's sink rate)
//! N_i = max(0, k_i d_i + c_i d_i')               (no sticky ground)
//! ```
//!
//! the linear spring-damper strut of JSBSim's `FGLGear::ComputeVerticalStrutForce`
//! (Berndt, AIAA 2004-4923), applied along NED up at the ground point below the contact,
//! `r_i + C_bn (0, 0, -d_i)` in body axes.
//!
//! # Friction
//!
//! Friction is an elasto-plastic "bristle": each loaded contact is tied to an anchor point on
//! the ground by a tangential spring-damper `F = -k_t delta - c_t v_h` (delta = horizontal
//! position of the contact minus its anchor, `v_h` its horizontal velocity), and the force
//! is limited to the friction limit `mu N`. Once per step (not inside the integrator's
//! stages) [`GroundState::update`] drags the anchor so that the spring never stretches
//! beyond `mu N / k_t`: the reset-integrator friction model of Haessig & Friedland, "On the
//! modeling and simulation of friction", ASME J. Dyn. Sys. Meas. Control 113(3), 1991,
//! which is the spring form of Dahl's model (Dahl 1968; Dupont et al., "Single state
//! elastoplastic friction models", IEEE TAC 47(5), 2002). It is the penalty counterpart of
//! JSBSim's friction, which solves the same limits as constraints (Lagrange multipliers in
//! `FGAccelerations`).
//!
//! Consequences, each tested in `tests/ground_*.rs`:
//! - at rest on flat ground delta = 0 and v = 0, so the horizontal force is exactly zero: no
//!   creep and no drift;
//! - a steady horizontal push F below the limit (a slope below `atan mu_s`) is held with the
//!   elastic deflection F / k_t and no creep at all (a regularised Coulomb law
//!   `mu N v / sqrt(v^2 + eps^2)` would creep at `v = eps F / (mu N)` for ever);
//! - sliding gives the Coulomb force `mu_k N` opposite to the motion.
//!
//! Static and kinetic friction: a contact sticks with the limit `mu_s N` and starts sliding
//! (its state flag) when the spring stretches beyond it; it slides with the limit `mu_k N`
//! and sticks again when its tangential speed falls below [`STICK_SPEED_MPS`].
//!
//! A skid is isotropic (the limit applies to the length of the horizontal force). A wheel
//! splits the ground plane into its rolling direction `e_r` (body x rotated by the steering
//! angle about body z, projected onto the ground) and the lateral direction `e_l` (90 deg to
//! the right of `e_r`) and limits each component on its own:
//! - rolling: `(mu_r + b mu_b) N`, capped at the lateral limit (`mu_s` or `mu_k` N), b the
//!   brake command 0..1; with the default `mu_b = mu_s - mu_r` a full brake reaches mu_s as
//!   in JSBSim's `FGLGear::ComputeBrakeForceCoefficient` (which assumes anti-skid). A free
//!   wheel therefore also resists a push below `mu_r N` (break-away rolling resistance) and
//!   rolls with exactly `mu_r N` above it;
//! - lateral: `mu_s N` stuck, `mu_k N` sliding.
//!
//! A wheel seen end-on from above (body x vertical) has no rolling direction and is treated
//! as a skid. The per-axis limits overestimate a fully skidding braked wheel by up to
//! sqrt(2) (no friction circle); tyre slip-angle curves (Pacejka) are not modelled, the
//! lateral bristle is the "ideal" non-holonomic wheel.
//!
//! Steering: command s in -1..1 turns the wheel by `s * max_steer_deg` about body z, so
//! s > 0 points the nose wheel to the right and the vehicle turns right (positive yaw) when
//! rolling forward; a negative `max_steer_deg` reverses the sense.
//!
//! # Defaults, stability and the rest pose
//!
//! [`GroundConfig::build`] knows the vehicle's mass and inertia. Defaults:
//! - stiffness: a contact carrying the weight share `W_i` at rest gets
//!   `k_i = W_i / static_compression_m` (2 cm static compression; contact frequency
//!   `sqrt(g / d_static) = 22 rad/s`, 3.5 Hz); a contact that carries nothing at rest (a
//!   wing tip, a tail skid) gets the stiffness of one carrying half the weight. The shares
//!   come from the rest pose, solved with provisional stiffness `W / (n d_static)` and
//!   iterated (the shares depend a little on the stiffness through the rest attitude) to
//!   the fixed point where every loaded defaulted contact is compressed by exactly
//!   `d_static`;
//! - damping: `c_i = 2 zeta sqrt(k_i m_i)` with `m_i` the apparent (effective) mass of the
//!   free body at the contact along the ground normal, as in impact mechanics,
//!   `1 / m_i = 1 / m + (r_i x n)^T I^-1 (r_i x n)`
//!   (not the weight share: a nose wheel far ahead of the CG carries 1/8 of the weight but
//!   damps the pitch mode through its long lever arm; with share-based damping the
//!   trainer of `tests/ground_rest.rs` pitched at zeta = 0.3, with the apparent mass the least
//!   damped mode of either test vehicle has zeta = 0.55 and heave is about critically
//!   damped);
//! - tangential (friction bristle): `k_t` = the contact's normal stiffness, `c_t` from the
//!   same rule with the smaller of the apparent masses along north and east at rest.
//!
//! With these defaults the fastest eigenvalue of either test vehicle at rest is
//! |lambda| = 74 1/s, |lambda| dt = 0.3 at dt = 4 ms, far inside RK4's stability boundary
//! (|lambda dt| < 2.78 on the real axis, < 2.83 on the imaginary axis). Explicit values
//! must keep `sqrt(k / m_i) dt` and `c / m_i dt` well below that.
//!
//! [`GroundModel::rest_pose`] solves for the CG height above the ground, pitch and roll at
//! which the springs carry the weight with zero moment: the minimum of the potential
//! energy reached from the level pose (it does not depend on the heading). Starting a
//! vehicle there with zero velocity and [`GroundState`] anchored at its contacts is an
//! exact equilibrium: nothing moves, to rounding (tested: 60 s at 250 Hz move the trainer
//! by 3e-17 m). See [`RestPose`] for how to set up the initial state.
//!
//! The defaults size every strut for its static share: under full braking the trainer's
//! nose wheel carries three times its static load and compresses 6 cm. Give
//! `stiffness_npm` explicitly where a stiffer strut matters.
//!
//! # Crash
//!
//! [`GroundModel::impact`] reports a crash when a contact hits the ground faster than
//! `crash_sink_rate_mps`, when the ground load factor exceeds `max_load_factor`, or when the
//! CG itself is below the ground. The sink rate of a contact at touchdown is the larger of
//! its downward speed at the last update before it touched and at the first one after
//! ([`ContactInfo::touchdown_sink_rate_mps`]), so a stiff, heavily damped gear that stops
//! the contact within one step is still seen at its approach speed; while it stays in the
//! ground its current sink rate counts too. The default limit, 10 ft/s = 3.048 m/s, is the
//! upper bound of the landing-gear design limit descent velocity of 14 CFR 23.473(d)
//! (before amendment 23-64) and CS-VLA 473, `V = 4.4 (W/S)^(1/4)` ft/s with
//! 7 <= V <= 10 ft/s (the matching drop height of 23.725 is at most 18 in): the gear is
//! designed to survive it, so anything faster is a crash. The world holds the state and
//! reports the crash once.
//!
//! # Use in a simulation loop
//!
//! 1. Start: `pose = model.rest_pose(mass_kg, g)` (g: gravity along the local vertical at
//!    the start point), the rigid-body state from `pose.input(north, east, ground_down,
//!    heading)` (zero velocity and rates), and `state = GroundState::anchored_at(&model,
//!    &input)`. A reset starts here again. (A vehicle placed with its CG at the ground
//!    plane instead would start with its struts compressed by their full length and be
//!    thrown up.)
//! 2. Every step: `cmd = model.commands(&channels)`; in every derivative evaluation add
//!    `ground::forces(&model, &state, &input(x), &cmd).wrench` to the applied wrench (the
//!    accelerometer's specific force includes it); `state` is not touched inside the stages.
//! 3. After the step: `state.update(&model, &input(x_new), &cmd)`, then
//!    `out = ground::forces(..)` at the new state (weight on wheels, logs) and
//!    `model.impact(&out)`: on `Some(reason)` report `model.crash_message(&reason)` once and
//!    hold the state. [`update_and_forces`] does the update and the forces in one pass
//!    over the contacts, with the same result.
//!
//! `ContactInput` from the rigid-body state: the CG in local NED at home (the flat Earth's
//! frame E, or `ned_from_home` of the WGS-84 position), the attitude body -> local NED,
//! the Earth-relative velocity in body axes as integrated, and the body rate relative to
//! the Earth (`omega_b - C_be omega_ie`).
//!
//! # Bad numbers
//!
//! Nothing here panics. A non-finite input gives a zero wrench with
//! [`GroundOutput::valid`] false, [`GroundModel::impact`] then reports
//! [`CrashReason::NonFinite`], and [`GroundState::update`] leaves the state as it was.
//! Non-finite commands are taken as 0.
//!
//! # Files
//!
//! Each file owns one job (below). May use: [`crate::config`], [`crate::dynamics`],
//! [`crate::frames`], [`crate::units`], [`crate::channels`] and each other; nothing above
//! physics.
//!
//! | file | owns |
//! |---|---|
//! | `config.rs` | the `[ground]` schema, validation and defaults: [`GroundConfig`] -> [`GroundModel`] |
//! | `kinematics.rs` | where the contacts are and how they move ([`ContactInput`]), the numeric guards |
//! | `contact.rs` | the normal and friction forces ([`forces`]), the commands ([`GroundModel::commands`]) |
//! | `friction.rs` | the bristle friction state and its once-per-step update ([`GroundState`]) |
//! | `rest.rs` | the rest pose ([`RestPose`], [`GroundModel::rest_pose`]) |
//! | `crash.rs` | crash detection and its message ([`CrashReason`], [`GroundModel::impact`]) |
//! | `report.rs` | the per-contact figures of `sixdof check` ([`GroundModel::report_into`]) |

mod config;
mod contact;
mod crash;
mod friction;
mod kinematics;
mod report;
mod rest;

pub use config::{Contact, ContactConfig, ContactKind, GroundConfig, GroundModel};
pub use contact::{ContactInfo, GroundOutput, forces, forces_into, update_and_forces, wrench};
pub use crash::CrashReason;
pub use friction::GroundState;
pub use kinematics::{ContactInput, GroundCommands};
pub use rest::RestPose;

/// Most contacts an airframe may have (fixed-size per-step arrays, no heap).
pub const MAX_CONTACTS: usize = 16;
/// Standard gravity g0, m/s^2 (CGPM 1901), used for the defaults and the load factor.
pub const G0_MPS2: f64 = crate::units::G0_MPS2;
/// Default crash sink rate: 10 ft/s (14 CFR 23.473(d), CS-VLA 473).
pub const DEFAULT_CRASH_SINK_RATE_MPS: f64 = 10.0 * crate::units::M_PER_FT;
/// Default static compression of a defaulted contact, m.
pub const DEFAULT_STATIC_COMPRESSION_M: f64 = 0.02;
/// Default damping ratio of a defaulted contact.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.8;
/// A sliding contact sticks again below this tangential speed, m/s.
pub const STICK_SPEED_MPS: f64 = 0.01;

/// A small airframe's gear for the unit tests: three wheels (a steerable nose) and a wing
/// tip skid.
#[cfg(test)]
mod testing {
    use super::*;
    use crate::dynamics::MassProperties;

    pub(super) fn three_point() -> GroundModel {
        let contact = |name: &str, kind, x: f64, y: f64, z: f64| ContactConfig {
            name: name.to_string(),
            kind,
            position_m: [x, y, z],
            stiffness_npm: None,
            damping_nspm: None,
            tangential_stiffness_npm: None,
            tangential_damping_nspm: None,
            static_friction: None,
            dynamic_friction: None,
            rolling_friction: None,
            brake_friction: None,
            max_steer_deg: None,
            steering_channel: None,
            brake_channel: None,
        };
        let cfg = GroundConfig {
            contacts: vec![
                ContactConfig {
                    max_steer_deg: Some(30.0),
                    ..contact("nose", ContactKind::Wheel, 0.35, 0.0, 0.16)
                },
                contact("left", ContactKind::Wheel, -0.05, -0.2, 0.17),
                contact("right", ContactKind::Wheel, -0.05, 0.2, 0.17),
                contact("tip", ContactKind::Skid, -0.05, 0.9, 0.0),
            ],
            crash_sink_rate_mps: DEFAULT_CRASH_SINK_RATE_MPS,
            max_load_factor: None,
            static_compression_m: DEFAULT_STATIC_COMPRESSION_M,
            damping_ratio: DEFAULT_DAMPING_RATIO,
        };
        let mass = MassProperties::new(2.5, 0.2, 0.25, 0.4, 0.0, 0.01, 0.0).unwrap();
        cfg.build(&mass).unwrap()
    }
}
