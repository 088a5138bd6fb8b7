//! The `[ground]` table: its schema, the validation of every key, and the defaults resolved
//! from the vehicle's mass properties (stiffness from the weight shares at rest, dampers
//! from the apparent masses). Builds the [`GroundModel`] the rest of the ground module uses.
//!
//! May use: [`crate::config`] (validation errors), [`crate::dynamics`] (mass properties),
//! [`crate::frames`], [`crate::channels`] (the channel count) and the rest pose
//! ([`GroundModel::rest_pose`]) to check that the vehicle can stand; nothing above physics.

use super::{
    DEFAULT_CRASH_SINK_RATE_MPS, DEFAULT_DAMPING_RATIO, DEFAULT_STATIC_COMPRESSION_M, G0_MPS2,
    MAX_CONTACTS,
};
use crate::config::ValidationError;
use crate::dynamics::MassProperties;
use crate::frames::{Vec3, dcm};
use serde::Deserialize;

/// JSBSim's usual tyre coefficients (`static_friction` 0.8, `dynamic_friction` 0.5,
/// `rolling_friction` 0.02 of the c172x and most of its aircraft).
const WHEEL_STATIC_FRICTION: f64 = 0.8;
const WHEEL_DYNAMIC_FRICTION: f64 = 0.5;
const WHEEL_ROLLING_FRICTION: f64 = 0.02;
/// JSBSim's defaults for a STRUCTURE contact (`FGLGear` constructor): mu_s = mu_k = 1.
const SKID_STATIC_FRICTION: f64 = 1.0;
const SKID_DYNAMIC_FRICTION: f64 = 1.0;

/// Kind of contact point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// A wheel: rolls along its (steered) rolling direction, grips sideways.
    Wheel,
    /// A hard point or skid: the same friction in every direction.
    Skid,
}

/// One `[[ground.contacts]]` entry.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    pub name: String,
    pub kind: ContactKind,
    /// Contact point with the gear unloaded, body FRD from the CG, m.
    pub position_m: [f64; 3],
    /// Normal spring, N/m (default: weight share at rest / `static_compression_m`).
    pub stiffness_npm: Option<f64>,
    /// Normal damper, N s/m (default: `2 zeta sqrt(k m_apparent)`).
    pub damping_nspm: Option<f64>,
    /// Friction bristle spring, N/m (default: `stiffness_npm`).
    pub tangential_stiffness_npm: Option<f64>,
    /// Friction bristle damper, N s/m (default: as the normal damper, horizontal apparent
    /// mass).
    pub tangential_damping_nspm: Option<f64>,
    /// mu_s.
    pub static_friction: Option<f64>,
    /// mu_k: sliding, and a wheel's lateral friction when it skids.
    pub dynamic_friction: Option<f64>,
    /// mu_r, wheels only.
    pub rolling_friction: Option<f64>,
    /// Extra mu along the rolling direction at full brake, wheels only.
    pub brake_friction: Option<f64>,
    /// Steering angle at command 1, deg, wheels only.
    pub max_steer_deg: Option<f64>,
    /// Autopilot output channel of the steering command (-1..1), wheels only.
    pub steering_channel: Option<usize>,
    /// Autopilot output channel of the brake command (0..1), wheels only.
    pub brake_channel: Option<usize>,
}

/// `[ground]` of an airframe file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundConfig {
    /// 1 to [`MAX_CONTACTS`] contact points (`[[ground.contacts]]`).
    pub contacts: Vec<ContactConfig>,
    /// A contact hitting the ground faster than this is a crash, m/s.
    #[serde(default = "default_crash_sink_rate")]
    pub crash_sink_rate_mps: f64,
    /// Sum of the normal forces / (m g0) above which the vehicle is crashed (not checked
    /// if absent).
    pub max_load_factor: Option<f64>,
    /// Static compression that defaulted stiffness gives, m.
    #[serde(default = "default_static_compression")]
    pub static_compression_m: f64,
    /// Damping ratio of defaulted dampers.
    #[serde(default = "default_damping_ratio")]
    pub damping_ratio: f64,
}

fn default_crash_sink_rate() -> f64 {
    DEFAULT_CRASH_SINK_RATE_MPS
}
fn default_static_compression() -> f64 {
    DEFAULT_STATIC_COMPRESSION_M
}
fn default_damping_ratio() -> f64 {
    DEFAULT_DAMPING_RATIO
}

/// A validated contact point, every default resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub name: String,
    pub kind: ContactKind,
    pub position_b: Vec3,
    pub stiffness_npm: f64,
    pub damping_nspm: f64,
    pub tangential_stiffness_npm: f64,
    pub tangential_damping_nspm: f64,
    pub static_friction: f64,
    pub dynamic_friction: f64,
    pub rolling_friction: f64,
    pub brake_friction: f64,
    /// Steering angle at command 1, rad (0: not steerable).
    pub max_steer_rad: f64,
    pub steering_channel: Option<usize>,
    pub brake_channel: Option<usize>,
}

/// The validated ground-contact model of one airframe.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundModel {
    pub contacts: Vec<Contact>,
    pub crash_sink_rate_mps: f64,
    pub max_load_factor: Option<f64>,
    /// The mass the defaults were derived for (and the load factor refers to), kg.
    pub mass_kg: f64,
}

impl GroundConfig {
    /// Name of the table in the airframe file.
    pub const TABLE: &'static str = "ground";

    /// Validate and build for a vehicle of mass properties `mass` (already validated),
    /// reporting key paths under `ground.`. Resolves the defaults (module documentation)
    /// and checks that the vehicle can rest on its contacts.
    pub fn build(&self, mass: &MassProperties) -> Result<GroundModel, ValidationError> {
        self.build_in(Self::TABLE, mass)
    }

    /// Validate and build, reporting key paths under `table.`.
    pub fn build_in(
        &self,
        table: &str,
        mass: &MassProperties,
    ) -> Result<GroundModel, ValidationError> {
        let top = |name: &str| format!("{table}.{name}");
        let mass_kg = mass.mass_kg;
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(ValidationError::new(
                "mass.mass_kg",
                format!("the ground model needs a finite mass > 0 (got {mass_kg})"),
            ));
        }
        let n = self.contacts.len();
        if n == 0 || n > MAX_CONTACTS {
            return Err(ValidationError::new(
                top("contacts"),
                format!("expected 1 to {MAX_CONTACTS} contacts (got {n})"),
            ));
        }
        if !(self.crash_sink_rate_mps.is_finite() && self.crash_sink_rate_mps > 0.0) {
            return Err(ValidationError::new(
                top("crash_sink_rate_mps"),
                format!(
                    "must be a finite number > 0 (got {})",
                    self.crash_sink_rate_mps
                ),
            ));
        }
        if let Some(nz) = self.max_load_factor
            && !(nz.is_finite() && nz > 1.0)
        {
            return Err(ValidationError::new(
                top("max_load_factor"),
                format!("must be a finite number > 1 (got {nz})"),
            ));
        }
        let d_static = self.static_compression_m;
        if !(d_static.is_finite() && d_static > 0.0 && d_static < 1.0) {
            return Err(ValidationError::new(
                top("static_compression_m"),
                format!("must be a finite number in (0, 1) m (got {d_static})"),
            ));
        }
        let zeta = self.damping_ratio;
        if !(zeta.is_finite() && zeta > 0.0 && zeta <= 2.0) {
            return Err(ValidationError::new(
                top("damping_ratio"),
                format!("must be a finite number in (0, 2] (got {zeta})"),
            ));
        }

        let weight = mass_kg * G0_MPS2;
        let provisional_k = weight / (n as f64 * d_static);
        let mut contacts = Vec::with_capacity(n);
        for (i, c) in self.contacts.iter().enumerate() {
            let key = format!("{table}.contacts[{i}]");
            let mut contact = validate_contact(c, &key)?;
            if self.contacts[..i].iter().any(|o| o.name == c.name) {
                return Err(ValidationError::new(
                    format!("{key}.name"),
                    format!("duplicate contact name `{}`", c.name),
                ));
            }
            if c.stiffness_npm.is_none() {
                contact.stiffness_npm = provisional_k;
            }
            contacts.push(contact);
        }
        let mut model = GroundModel {
            contacts,
            crash_sink_rate_mps: self.crash_sink_rate_mps,
            max_load_factor: self.max_load_factor,
            mass_kg,
        };

        // Defaults from the weight shares and apparent masses at rest (module documentation).
        let cannot_stand = |e: ValidationError| ValidationError::new(top("contacts"), e.message);
        // The shares depend (weakly) on the stiffness through the rest attitude: iterate
        // k_i = W_i(k) / d_static to its fixed point, where every defaulted loaded contact is
        // compressed by exactly d_static (converges to 1e-12 in a few iterations).
        let mut pose = model.rest_pose(mass_kg, G0_MPS2).map_err(cannot_stand)?;
        for _ in 0..50 {
            let mut change: f64 = 0.0;
            for (i, c) in self.contacts.iter().enumerate() {
                if c.stiffness_npm.is_none() {
                    let share_n = pose.normal_forces_n[i];
                    let carried_n = if share_n > 1e-3 * weight {
                        share_n
                    } else {
                        0.5 * weight
                    };
                    let k = carried_n / d_static;
                    change = change.max((k - model.contacts[i].stiffness_npm).abs() / k);
                    model.contacts[i].stiffness_npm = k;
                }
            }
            pose = model.rest_pose(mass_kg, G0_MPS2).map_err(cannot_stand)?;
            if change < 1e-12 {
                break;
            }
        }
        let c_bn = dcm(&pose.attitude(0.0)).transpose();
        let (down_b, north_b, east_b) = (c_bn * Vec3::z(), c_bn * Vec3::x(), c_bn * Vec3::y());
        for (i, c) in self.contacts.iter().enumerate() {
            let contact = &mut model.contacts[i];
            let r = contact.position_b;
            if c.damping_nspm.is_none() {
                let m_normal = apparent_mass(mass, &r, &down_b);
                contact.damping_nspm = 2.0 * zeta * (contact.stiffness_npm * m_normal).sqrt();
            }
            contact.tangential_stiffness_npm =
                c.tangential_stiffness_npm.unwrap_or(contact.stiffness_npm);
            if c.tangential_damping_nspm.is_none() {
                let m_tangential =
                    apparent_mass(mass, &r, &north_b).min(apparent_mass(mass, &r, &east_b));
                contact.tangential_damping_nspm =
                    2.0 * zeta * (contact.tangential_stiffness_npm * m_tangential).sqrt();
            }
        }
        model.rest_pose(mass_kg, G0_MPS2).map_err(cannot_stand)?;
        Ok(model)
    }
}

/// Apparent mass of a free rigid body at body point `r` along unit direction `dir_b`: the
/// mass an impulse there feels, `1 / m_app = 1 / m + (r x n)^T I^-1 (r x n)` (the
/// effective mass of impact mechanics; Featherstone, *Rigid Body Dynamics Algorithms*,
/// 2008, ch. 11, "apparent inverse inertia"). Never above m.
fn apparent_mass(mass: &MassProperties, r: &Vec3, dir_b: &Vec3) -> f64 {
    let arm = r.cross(dir_b);
    1.0 / (1.0 / mass.mass_kg + arm.dot(&(mass.inertia_inv * arm)))
}

/// Check one contact's keys; stiffness and damping may still be defaults (0).
fn validate_contact(c: &ContactConfig, key: &str) -> Result<Contact, ValidationError> {
    let err = |field: &str, msg: String| ValidationError::new(format!("{key}.{field}"), msg);
    if c.name.trim().is_empty() {
        return Err(err("name", "must not be empty".to_string()));
    }
    if !c.position_m.iter().all(|v| v.is_finite()) {
        return Err(err(
            "position_m",
            format!("must be three finite numbers (got {:?})", c.position_m),
        ));
    }
    let positive = |field: &str, v: Option<f64>| -> Result<(), ValidationError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(err(field, format!("must be a finite number > 0 (got {x})")))
            }
            _ => Ok(()),
        }
    };
    let non_negative = |field: &str, v: Option<f64>| -> Result<(), ValidationError> {
        match v {
            Some(x) if !(x.is_finite() && x >= 0.0) => Err(err(
                field,
                format!("must be a finite number >= 0 (got {x})"),
            )),
            _ => Ok(()),
        }
    };
    positive("stiffness_npm", c.stiffness_npm)?;
    non_negative("damping_nspm", c.damping_nspm)?;
    positive("tangential_stiffness_npm", c.tangential_stiffness_npm)?;
    non_negative("tangential_damping_nspm", c.tangential_damping_nspm)?;
    non_negative("static_friction", c.static_friction)?;
    non_negative("dynamic_friction", c.dynamic_friction)?;
    non_negative("rolling_friction", c.rolling_friction)?;
    non_negative("brake_friction", c.brake_friction)?;

    let wheel = c.kind == ContactKind::Wheel;
    if !wheel {
        for (field, given) in [
            ("rolling_friction", c.rolling_friction.is_some()),
            ("brake_friction", c.brake_friction.is_some()),
            ("max_steer_deg", c.max_steer_deg.is_some()),
            ("steering_channel", c.steering_channel.is_some()),
            ("brake_channel", c.brake_channel.is_some()),
        ] {
            if given {
                return Err(err(field, "applies to kind = \"wheel\" only".to_string()));
            }
        }
    }
    let (mu_s_default, mu_k_default) = if wheel {
        (WHEEL_STATIC_FRICTION, WHEEL_DYNAMIC_FRICTION)
    } else {
        (SKID_STATIC_FRICTION, SKID_DYNAMIC_FRICTION)
    };
    let mu_s = c.static_friction.unwrap_or(mu_s_default);
    // A given mu_s below the default mu_k pulls the default mu_k down with it.
    let mu_k = c.dynamic_friction.unwrap_or(mu_k_default.min(mu_s));
    if mu_k > mu_s {
        return Err(err(
            "dynamic_friction",
            format!("must be <= static_friction = {mu_s} (got {mu_k})"),
        ));
    }
    let mu_r = if wheel {
        c.rolling_friction
            .unwrap_or(WHEEL_ROLLING_FRICTION.min(mu_s))
    } else {
        0.0
    };
    if mu_r > mu_s {
        return Err(err(
            "rolling_friction",
            format!("must be <= static_friction = {mu_s} (got {mu_r})"),
        ));
    }
    let mu_b = if wheel {
        c.brake_friction.unwrap_or(mu_s - mu_r)
    } else {
        0.0
    };
    let max_steer_rad = match c.max_steer_deg {
        Some(deg) if !(deg.is_finite() && deg != 0.0 && deg.abs() <= 90.0) => {
            return Err(err(
                "max_steer_deg",
                format!("must be a finite, non-zero angle within +-90 deg (got {deg})"),
            ));
        }
        Some(deg) => deg.to_radians(),
        None => 0.0,
    };
    for (field, channel) in [
        ("steering_channel", c.steering_channel),
        ("brake_channel", c.brake_channel),
    ] {
        if let Some(ch) = channel
            && ch >= crate::channels::CHANNELS
        {
            return Err(err(
                field,
                format!("must be 0..{} (got {ch})", crate::channels::CHANNELS - 1),
            ));
        }
    }
    if c.steering_channel.is_some() && c.max_steer_deg.is_none() {
        return Err(err(
            "steering_channel",
            "needs max_steer_deg (the steering angle at command 1)".to_string(),
        ));
    }
    if c.brake_channel.is_some() && mu_b == 0.0 {
        return Err(err(
            "brake_channel",
            "the wheel has brake_friction = 0: the brake would do nothing".to_string(),
        ));
    }
    Ok(Contact {
        name: c.name.clone(),
        kind: c.kind,
        position_b: Vec3::new(c.position_m[0], c.position_m[1], c.position_m[2]),
        stiffness_npm: c.stiffness_npm.unwrap_or(0.0),
        damping_nspm: c.damping_nspm.unwrap_or(0.0),
        tangential_stiffness_npm: c.tangential_stiffness_npm.unwrap_or(0.0),
        tangential_damping_nspm: c.tangential_damping_nspm.unwrap_or(0.0),
        static_friction: mu_s,
        dynamic_friction: mu_k,
        rolling_friction: mu_r,
        brake_friction: mu_b,
        max_steer_rad,
        steering_channel: c.steering_channel,
        brake_channel: c.brake_channel,
    })
}
