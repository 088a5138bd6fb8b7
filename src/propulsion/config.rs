//! The `[[propulsors]]` entries of an airframe file as written: one table per propulsor,
//! tagged by `kind`.
//!
//! ```toml
//! [[propulsors]]              # multirotor rotor (PX4 Gazebo "Iris" motor 0, front right)
//! kind = "rotor"
//! name = "front_right"
//! channel = 0                 # autopilot output channel, 0..15, command 0..1
//! position_m = [0.13, 0.22, -0.023]   # body FRD, from the CG
//! axis = [0.0, 0.0, -1.0]     # thrust direction, body (normalised at build)
//! spin = "ccw"                # seen from the tip of the thrust axis (here: from above)
//! thrust_coefficient_n_per_rad2ps2 = 5.84e-6   # kF: T = kF w^2 at rho0 (Gazebo motorConstant)
//! moment_coefficient_m = 0.06                  # kM: Q = kM T (Gazebo momentConstant)
//! max_speed_radps = 1100.0
//! idle_speed_radps = 100.0    # armed, command 0 (Gazebo zeroPositionArmed); default 0
//! time_constant_up_s = 0.0125
//! time_constant_down_s = 0.025
//! rotor_drag_coefficient = 1.75e-4             # optional, N s^2/(rad m); default 0
//! rolling_moment_coefficient = 1e-6            # optional, N s^2/rad; default 0
//! rotor_inertia_kgm2 = 0.0                     # optional, about the spin axis; default 0
//!
//! [[propulsors]]              # fixed-pitch propeller from coefficient tables
//! kind = "propeller"
//! name = "prop"
//! channel = 4
//! position_m = [0.3, 0.0, 0.0]
//! axis = [1.0, 0.0, 0.0]
//! spin = "ccw"                # seen from ahead: clockwise as the pilot sees it
//! diameter_m = 0.254
//! ct = { j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.110, 0.102, 0.088, 0.064, 0.030] }
//! cp = { j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.052, 0.051, 0.047, 0.039, 0.024] }
//! max_speed_radps = 1047.0
//! idle_speed_radps = 0.0      # optional; default 0
//! time_constant_s = 0.05
//! rotor_inertia_kgm2 = 0.0    # optional; default 0
//!
//! [[propulsors]]              # the same propeller driven by shaft power (power mode)
//! kind = "propeller"
//! name = "prop"
//! channel = 4
//! position_m = [0.3, 0.0, 0.0]
//! axis = [1.0, 0.0, 0.0]
//! spin = "ccw"
//! diameter_m = 0.254
//! ct = { j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.110, 0.102, 0.088, 0.064, 0.030] }
//! cp = { j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.052, 0.051, 0.047, 0.039, 0.024] }
//! max_power_w = 250.0         # full-command shaft power at any speed; or instead:
//! # power_curve = { speed_radps = [0.0, 1000.0], value_w = [0.0, 250.0] }  # over speed
//! rotor_inertia_kgm2 = 1.3e-4 # required in power mode (propeller + motor rotor)
//! idle_power_fraction = 0.0   # optional; default 0
//! throttle_curve = { command = [0.0, 0.5, 1.0], value = [0.0, 0.3, 1.0] }  # optional
//! max_torque_nm = 0.5         # optional; default no limit but the 1 rad/s floor
//!
//! [[propulsors]]              # Beard & McLain's motor + propeller (Aerosonde numbers)
//! kind = "electric_prop"
//! name = "prop"
//! channel = 4
//! position_m = [0.0, 0.0, 0.0]
//! axis = [1.0, 0.0, 0.0]
//! spin = "ccw"
//! diameter_m = 0.508
//! kv_rpm_per_volt = 145.0
//! kq_nm_per_a = 0.06585       # optional; default 60/(2 pi KV), the SI-consistent value
//! resistance_ohm = 0.042
//! no_load_current_a = 1.5
//! max_voltage_v = 44.4
//! ct_polynomial = [0.09357, -0.06044, -0.1079]  # C_T0, C_T1, C_T2 (in J)
//! cq_polynomial = [0.005230, 0.004970, -0.01664] # C_Q0, C_Q1, C_Q2 (in J)
//! time_constant_s = 0.0       # lag of the throttle (voltage); 0 = none, as the book
//!
//! [[propulsors]]              # jet (Stengel's business jet, both engines as one)
//! kind = "jet"
//! name = "engines"
//! channel = 4
//! position_m = [0.0, 0.0, 0.0]
//! axis = [1.0, 0.0, 0.0]
//! static_thrust_n = 26243.2
//! lapse_exponent = 0.7        # optional; default 0.7
//! density_ref_kgpm3 = 1.225   # optional; default rho0 (US-1976 sea level, 1.2250)
//! time_constant_s = 0.0       # spool lag; 0 = none, as FLIGHT
//! ceiling_altitude_m = 17000.0  # optional; no ceiling factor when absent
//! ceiling_decay_m = 2000.0      # optional; default 2000
//! ```
//!
//! Every entry has `kind`, `name`, `channel`, `position_m` and `axis`, and may have `tilt`
//! (a servo turning its axis, [`super::tilt`]) ([`CommonConfig`]);
//! the other keys belong to the kinds shown above ([`RotorConfig`], [`PropellerConfig`],
//! [`ElectricPropConfig`], [`JetConfig`]; required unless marked optional there), and a key
//! of another kind is an error that names it and the kind's keys.
//!
//! # Reading an entry
//!
//! An entry is read in two steps, so that every error names its key and its place in the
//! file:
//!
//! 1. Reading the file ([`PropulsorConfig`]'s `Deserialize`) takes `kind` and keeps every
//!    other key with its value as written, each of which must be a key of some kind: a
//!    misspelt key is reported there, at its line, with the keys of the entry's kind (of
//!    every kind if it is read before `kind`).
//! 2. Building ([`PropulsorConfig::typed`]) types the keys by the structs of the kind,
//!    [`CommonConfig`] for the common keys and the kind's own struct for the rest, each
//!    with `deny_unknown_fields`, and names the key of any error: a key of another kind
//!    (with the kind's keys), a missing key, a wrong type or length.
//!    [`crate::config::locate`] then finds its place in the file.
//!
//! The kind picks its struct here rather than through a serde internally tagged enum
//! (`#[serde(tag = "kind")]`): serde buffers such a table before it knows the variant and
//! reports an error inside it with neither its key nor its place. The common keys have a
//! struct of their own since serde's `flatten` does not work with `deny_unknown_fields`.
//! The lists of keys in the messages come from the structs themselves.
//!
//! Owns the entry's schema ([`PropulsorConfig`], [`PropulsorKind`], [`Spin`], the common
//! keys) and the two steps; the kinds' own structs live with their models. May use:
//! `serde`, the keys machinery of `keys`, the kinds' own structs and [`crate::config`] for
//! the TOML wording of errors; nothing above physics.

use super::electric_prop::ElectricPropConfig;
use super::jet::JetConfig;
use super::keys::{KeyError, What, keys_of, typed};
use super::propeller::PropellerConfig;
use super::rotor::RotorConfig;
use super::tilt::TiltConfig;
use crate::config::{ValidationError, explain, join_key};
use serde::Deserialize;
use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, Visitor};
use std::fmt;

pub use super::spin::Spin;

/// Which model a `[[propulsors]]` entry is (its `kind` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PropulsorKind {
    /// Multirotor rotor, thrust `kF w^2` (Gazebo motor model).
    Rotor,
    /// Fixed-pitch propeller from CT(J), CP(J) tables.
    Propeller,
    /// Beard & McLain's DC motor + propeller model (2019 supplement).
    ElectricProp,
    /// Thrust with a density lapse (Stengel's FLIGHT business jet).
    Jet,
}

impl PropulsorKind {
    /// Every kind.
    pub const ALL: [PropulsorKind; 4] = [
        PropulsorKind::Rotor,
        PropulsorKind::Propeller,
        PropulsorKind::ElectricProp,
        PropulsorKind::Jet,
    ];

    /// The `kind` string as written.
    pub fn as_str(self) -> &'static str {
        match self {
            PropulsorKind::Rotor => "rotor",
            PropulsorKind::Propeller => "propeller",
            PropulsorKind::ElectricProp => "electric_prop",
            PropulsorKind::Jet => "jet",
        }
    }

    /// Every key an entry of this kind may have: `kind`, the common keys, then its own,
    /// in the order of their structs.
    pub fn keys(self) -> impl Iterator<Item = &'static str> {
        let own = match self {
            PropulsorKind::Rotor => keys_of::<RotorConfig>(),
            PropulsorKind::Propeller => keys_of::<PropellerConfig>(),
            PropulsorKind::ElectricProp => keys_of::<ElectricPropConfig>(),
            PropulsorKind::Jet => keys_of::<JetConfig>(),
        };
        std::iter::once("kind")
            .chain(keys_of::<CommonConfig>().iter().copied())
            .chain(own.iter().copied())
    }
}

/// The keys of every kind.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommonConfig {
    /// Unique among the propulsors (it labels logs).
    pub name: String,
    /// Autopilot output channel, 0..15 (command 0..1).
    pub channel: usize,
    /// Position from the CG, body FRD, m.
    pub position_m: [f64; 3],
    /// Thrust direction, body (normalised at build).
    pub axis: [f64; 3],
    /// A servo that turns the thrust axis ([`super::tilt`]); none: fixed.
    #[serde(default)]
    pub tilt: Option<TiltConfig>,
}

/// The keys of an entry's kind besides the common ones, typed by the kind's struct.
#[derive(Clone, Debug, PartialEq)]
pub enum KindConfig {
    /// `kind = "rotor"`.
    Rotor(RotorConfig),
    /// `kind = "propeller"`.
    Propeller(PropellerConfig),
    /// `kind = "electric_prop"`.
    ElectricProp(ElectricPropConfig),
    /// `kind = "jet"`.
    Jet(JetConfig),
}

/// One `[[propulsors]]` entry as written: its kind and its other keys, each a key of some
/// kind, with their values (module documentation, "Reading an entry").
#[derive(Clone, Debug, PartialEq)]
pub struct PropulsorConfig {
    /// Which model the entry is.
    pub kind: PropulsorKind,
    /// Every key but `kind`, in the order read.
    keys: Vec<(String, toml::Value)>,
}

impl PropulsorConfig {
    /// Name of the array of tables in the airframe file.
    pub const ARRAY: &'static str = "propulsors";

    /// The entry typed by its kind (module documentation, step 2); errors name
    /// `prefix.key`, `prefix` being the entry (`propulsors[2]`).
    pub fn typed(&self, prefix: &str) -> Result<(CommonConfig, KindConfig), ValidationError> {
        let common_keys = keys_of::<CommonConfig>();
        let (common, own): (Vec<_>, Vec<_>) = self
            .keys
            .iter()
            .map(|(key, value)| (key.as_str(), value))
            .partition(|(key, _)| common_keys.contains(key));
        let common =
            typed(common.into_iter()).map_err(|e| self.located(e, prefix, "every propulsor"))?;
        let own = own.into_iter();
        let kind = match self.kind {
            PropulsorKind::Rotor => typed(own).map(KindConfig::Rotor),
            PropulsorKind::Propeller => typed(own).map(KindConfig::Propeller),
            PropulsorKind::ElectricProp => typed(own).map(KindConfig::ElectricProp),
            PropulsorKind::Jet => typed(own).map(KindConfig::Jet),
        }
        .map_err(|e| self.located(e, prefix, &format!("kind = \"{}\"", self.kind.as_str())))?;
        Ok((common, kind))
    }

    /// A typing error of step 2 as a validation error at its key; `required_for` says
    /// whose key a missing one is.
    fn located(&self, e: KeyError, prefix: &str, required_for: &str) -> ValidationError {
        let path = e.path(prefix);
        match &e.what {
            // Step 1 let only keys of some kind through: this one is another kind's.
            What::Unknown { key, .. } if e.at_top() => ValidationError::new(
                join_key(&path, key),
                format!(
                    "`{key}` does not apply to kind = \"{}\", whose keys are {}",
                    self.kind.as_str(),
                    quoted(self.kind.keys())
                ),
            ),
            What::Unknown { key, .. } => {
                ValidationError::new(join_key(&path, key), explain(&e.to_string()))
            }
            What::Missing(key) if e.at_top() => ValidationError::new(
                join_key(&path, key),
                format!("missing key `{key}`, required for {required_for}"),
            ),
            What::Missing(key) => ValidationError::new(
                join_key(&path, key),
                format!("missing required key `{key}` in table `{path}`"),
            ),
            What::Invalid(message) => ValidationError::new(path, explain(message)),
        }
    }
}

/// `` `a`, `b`, `c` ``.
fn quoted(keys: impl Iterator<Item = &'static str>) -> String {
    keys.map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Step 1 (module documentation): `kind`, and every other key kept as written.
impl<'de> Deserialize<'de> for PropulsorConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(EntryVisitor)
    }
}

struct EntryVisitor;

impl<'de> Visitor<'de> for EntryVisitor {
    type Value = PropulsorConfig;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PropulsorConfig, A::Error> {
        let mut kind = None;
        let mut keys = Vec::new();
        while let Some(key) = map.next_key_seed(KnownKey(kind))? {
            if key == "kind" {
                if kind.is_some() {
                    return Err(de::Error::duplicate_field("kind"));
                }
                kind = Some(map.next_value()?);
            } else {
                keys.push((key, map.next_value()?));
            }
        }
        let kind = kind.ok_or_else(|| de::Error::missing_field("kind"))?;
        Ok(PropulsorConfig { kind, keys })
    }
}

/// A key of some kind; an error otherwise (raised while the key is read, so that the
/// file's parser puts it at the key), listing the keys of the entry's kind if it is known
/// by then, else those of every kind.
struct KnownKey(Option<PropulsorKind>);

impl<'de> DeserializeSeed<'de> for KnownKey {
    type Value = String;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<String, D::Error> {
        let key = String::deserialize(deserializer)?;
        let mut every_kind = PropulsorKind::ALL.iter().flat_map(|kind| kind.keys());
        if every_kind.any(|k| k == key) {
            return Ok(key);
        }
        let expected = match self.0 {
            Some(kind) => quoted(kind.keys()),
            None => {
                let mut keys: Vec<&'static str> = Vec::new();
                for k in PropulsorKind::ALL.iter().flat_map(|kind| kind.keys()) {
                    if !keys.contains(&k) {
                        keys.push(k);
                    }
                }
                quoted(keys.into_iter())
            }
        };
        Err(de::Error::custom(format!(
            "unknown field `{key}`, expected one of {expected}"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An entry of `text` (the keys of one `[[propulsors]]` table) read as the airframe
    /// file reads it, then typed as entry 0.
    fn typed_entry(text: &str) -> Result<(CommonConfig, KindConfig), String> {
        #[derive(Deserialize)]
        struct File {
            propulsors: Vec<PropulsorConfig>,
        }
        let text = format!("[[propulsors]]\n{text}");
        let file: File =
            crate::config::from_str("t.toml", &text).map_err(|e| format!("read: {e}"))?;
        file.propulsors[0]
            .typed("propulsors[0]")
            .map_err(|e| format!("typed: {}: {}", e.key_path, e.message))
    }

    const JET: &str = "kind = \"jet\"\nname = \"j\"\nchannel = 2\nposition_m = [0.0, 0.0, 0.0]\n\
                       axis = [1.0, 0.0, 0.0]\nstatic_thrust_n = 1000.0\ntime_constant_s = 1.0\n";

    #[test]
    fn every_kind_has_kind_and_the_common_keys_first_and_no_key_twice() {
        for kind in PropulsorKind::ALL {
            let keys: Vec<_> = kind.keys().collect();
            assert_eq!(keys[..5], ["kind", "name", "channel", "position_m", "axis"]);
            for (i, k) in keys.iter().enumerate() {
                assert!(!keys[..i].contains(k), "{k} twice in {}", kind.as_str());
            }
        }
        assert!(PropulsorKind::Jet.keys().all(|k| k != "spin"));
        assert!(PropulsorKind::Rotor.keys().any(|k| k == "spin"));
    }

    #[test]
    fn an_entry_is_typed_by_its_kind_with_the_defaults_of_its_struct() {
        let (common, kind) = typed_entry(JET).unwrap();
        assert_eq!((common.name.as_str(), common.channel), ("j", 2));
        let KindConfig::Jet(jet) = kind else {
            panic!("{kind:?}")
        };
        assert_eq!(jet.lapse_exponent, 0.7);
        assert_eq!(jet.ceiling_altitude_m, None);
    }

    #[test]
    fn a_key_of_no_kind_is_rejected_while_reading_at_its_line() {
        let err = typed_entry(&format!("{JET}thrust_lbf = 2.0\n")).unwrap_err();
        assert!(
            err.starts_with("read: t.toml:9:1: propulsors[0].thrust_lbf: unknown field"),
            "{err}"
        );
        assert!(err.contains("`static_thrust_n`, `lapse_exponent`"), "{err}");
    }

    #[test]
    fn a_key_of_another_kind_is_rejected_when_typed_naming_the_kinds_keys() {
        let err = typed_entry(&format!("{JET}diameter_m = 0.3\n")).unwrap_err();
        assert!(
            err.starts_with("typed: propulsors[0].diameter_m: `diameter_m` does not apply"),
            "{err}"
        );
        assert!(
            err.ends_with("`ceiling_altitude_m`, `ceiling_decay_m`"),
            "{err}"
        );
    }

    #[test]
    fn missing_and_mistyped_keys_are_named_when_typed() {
        let err = typed_entry(&JET.replace("name = \"j\"\n", "")).unwrap_err();
        assert_eq!(
            err,
            "typed: propulsors[0].name: missing key `name`, required for every propulsor"
        );
        let err = typed_entry(&JET.replace("channel = 2", "channel = 2.5")).unwrap_err();
        assert_eq!(
            err,
            "typed: propulsors[0].channel: invalid type: floating point `2.5`, expected usize"
        );
    }
}
