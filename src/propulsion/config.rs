//! The `[[propulsors]]` entries of an airframe file as written.
//!
//! An airframe file lists its propulsors as an array of tables, one per propulsor, tagged by
//! `kind`:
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
//! Every entry has `kind`, `name`, `channel`, `position_m` and `axis`; the other keys
//! belong to the kinds shown above (required unless marked optional there), and a key of
//! another kind is an error that names it.
//!
//! Owns the entry's schema ([`PropulsorConfig`], its `kind` and `spin`, the tables' shapes)
//! and which keys belong to which kind; uses `serde` and the US-1976 sea-level density
//! (the jet's default reference).

use crate::atmosphere::us1976::RHO0_KGPM3;
use serde::Deserialize;

/// Sense of rotation seen from the tip of the thrust axis (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    /// Clockwise seen from the tip of the thrust axis: angular velocity `-w a`.
    Cw,
    /// Counter-clockwise seen from the tip of the thrust axis: angular velocity `+w a`.
    Ccw,
}

impl Spin {
    /// `s`: +1 for ccw (right-handed about the thrust axis), -1 for cw.
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }
}

/// A coefficient over the advance ratio, `{ j = [...], value = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdvanceRatioTableConfig {
    /// Advance ratios J = V / (n D), strictly increasing.
    pub j: Vec<f64>,
    pub value: Vec<f64>,
}

/// A propeller's full-command shaft power over its speed,
/// `{ speed_radps = [...], value_w = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerCurveConfig {
    /// Shaft speeds, rad/s, strictly increasing, >= 0.
    pub speed_radps: Vec<f64>,
    /// Shaft power at command 1, W, >= 0.
    pub value_w: Vec<f64>,
}

/// The fraction of the full-command power over the command,
/// `{ command = [...], value = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrottleCurveConfig {
    /// Normalised commands, strictly increasing (0..1 is what the actuators send).
    pub command: Vec<f64>,
    /// Fraction of the full-command power, >= 0.
    pub value: Vec<f64>,
}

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
    /// The `kind` string as written.
    pub fn as_str(self) -> &'static str {
        match self {
            PropulsorKind::Rotor => "rotor",
            PropulsorKind::Propeller => "propeller",
            PropulsorKind::ElectricProp => "electric_prop",
            PropulsorKind::Jet => "jet",
        }
    }

    pub(super) fn bit(self) -> u8 {
        match self {
            PropulsorKind::Rotor => ROTOR,
            PropulsorKind::Propeller => PROPELLER,
            PropulsorKind::ElectricProp => ELECTRIC,
            PropulsorKind::Jet => JET,
        }
    }
}

pub(super) const ROTOR: u8 = 1;
pub(super) const PROPELLER: u8 = 2;
pub(super) const ELECTRIC: u8 = 4;
pub(super) const JET: u8 = 8;

/// One `[[propulsors]]` entry as written. One flat table for every kind, so that a parse
/// error keeps its place in the file (serde's internally tagged enums lose the position);
/// [`Propulsor::from_config`] then requires the keys the `kind` needs and rejects the keys
/// it does not use, naming them. See the module documentation for which keys belong to
/// which kind and their defaults.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropulsorConfig {
    pub kind: PropulsorKind,
    pub name: String,
    /// Autopilot output channel, 0..15 (command 0..1).
    pub channel: usize,
    /// Position from the CG, body FRD, m.
    pub position_m: [f64; 3],
    /// Thrust direction, body (normalised at build).
    pub axis: [f64; 3],
    /// rotor, propeller, electric_prop (required).
    #[serde(default)]
    pub spin: Option<Spin>,
    /// rotor (required): kF, N/(rad/s)^2 (Gazebo `motorConstant`).
    #[serde(default)]
    pub thrust_coefficient_n_per_rad2ps2: Option<f64>,
    /// rotor (required): kM, m; reaction torque = kM * thrust (Gazebo `momentConstant`).
    #[serde(default)]
    pub moment_coefficient_m: Option<f64>,
    /// rotor (required): lag when speeding up, s (Gazebo `timeConstantUp`).
    #[serde(default)]
    pub time_constant_up_s: Option<f64>,
    /// rotor (required): lag when slowing down, s (Gazebo `timeConstantDown`).
    #[serde(default)]
    pub time_constant_down_s: Option<f64>,
    /// rotor (default 0): N s^2/(rad m); drag = -w c v_perp (Gazebo `rotorDragCoefficient`).
    #[serde(default)]
    pub rotor_drag_coefficient: Option<f64>,
    /// rotor (default 0): N s^2/rad; rolling moment = -s w c v_perp (Gazebo
    /// `rollingMomentCoefficient`, here with the spin sign).
    #[serde(default)]
    pub rolling_moment_coefficient: Option<f64>,
    /// rotor, propeller (required): speed at command 1, rad/s.
    #[serde(default)]
    pub max_speed_radps: Option<f64>,
    /// rotor, propeller (default 0): speed when armed at command 0 (Gazebo
    /// `zeroPositionArmed`), rad/s.
    #[serde(default)]
    pub idle_speed_radps: Option<f64>,
    /// rotor, propeller, electric_prop (default 0): rotor inertia about its spin axis.
    #[serde(default)]
    pub rotor_inertia_kgm2: Option<f64>,
    /// propeller, electric_prop (required).
    #[serde(default)]
    pub diameter_m: Option<f64>,
    /// propeller (required): thrust coefficient over the advance ratio.
    #[serde(default)]
    pub ct: Option<AdvanceRatioTableConfig>,
    /// propeller (required): power coefficient over the advance ratio.
    #[serde(default)]
    pub cp: Option<AdvanceRatioTableConfig>,
    /// propeller (speed), electric_prop (throttle), jet (spool) (required): lag, s; 0 = none.
    #[serde(default)]
    pub time_constant_s: Option<f64>,
    /// propeller, power mode: shaft power at command 1, W, the same at every speed (this
    /// or `power_curve` selects the power mode).
    #[serde(default)]
    pub max_power_w: Option<f64>,
    /// propeller, power mode: shaft power at command 1 over the shaft speed (this or
    /// `max_power_w` selects the power mode).
    #[serde(default)]
    pub power_curve: Option<PowerCurveConfig>,
    /// propeller, power mode (default 0): fraction of the full-command power at command 0
    /// when armed, 0..1.
    #[serde(default)]
    pub idle_power_fraction: Option<f64>,
    /// propeller, power mode (default: the command itself): fraction of the full-command
    /// power over the command.
    #[serde(default)]
    pub throttle_curve: Option<ThrottleCurveConfig>,
    /// propeller, power mode (default: none besides the 1 rad/s floor): engine torque
    /// limit, N m (an electric motor's current-limited stall torque).
    #[serde(default)]
    pub max_torque_nm: Option<f64>,
    /// electric_prop (required): motor speed constant from the datasheet, rpm/V.
    #[serde(default)]
    pub kv_rpm_per_volt: Option<f64>,
    /// electric_prop (default 60 / (2 pi KV), the SI back-emf constant): torque constant.
    #[serde(default)]
    pub kq_nm_per_a: Option<f64>,
    /// electric_prop (required): motor winding resistance.
    #[serde(default)]
    pub resistance_ohm: Option<f64>,
    /// electric_prop (required): no-load current i0.
    #[serde(default)]
    pub no_load_current_a: Option<f64>,
    /// electric_prop (required): voltage at throttle 1.
    #[serde(default)]
    pub max_voltage_v: Option<f64>,
    /// electric_prop (required): [C_T0, C_T1, C_T2], C_T = C_T0 + C_T1 J + C_T2 J^2.
    #[serde(default)]
    pub ct_polynomial: Option<[f64; 3]>,
    /// electric_prop (required): [C_Q0, C_Q1, C_Q2], C_Q = C_Q0 + C_Q1 J + C_Q2 J^2.
    #[serde(default)]
    pub cq_polynomial: Option<[f64; 3]>,
    /// jet (required): full-throttle thrust at the reference density.
    #[serde(default)]
    pub static_thrust_n: Option<f64>,
    /// jet (default 0.7): exponent n of (rho / rho0)^n.
    #[serde(default)]
    pub lapse_exponent: Option<f64>,
    /// jet (default [`RHO0_KGPM3`], 1.2250): reference density rho0.
    #[serde(default)]
    pub density_ref_kgpm3: Option<f64>,
    /// jet (optional; no ceiling factor when absent): altitude h_c where the factor
    /// `1 - exp((h - h_c) / d)` reaches 0.
    #[serde(default)]
    pub ceiling_altitude_m: Option<f64>,
    /// jet (default 2000): the decay length d of the ceiling factor.
    #[serde(default)]
    pub ceiling_decay_m: Option<f64>,
}

/// Jet defaults (Stengel's FLIGHT business jet).
pub(super) const DEFAULT_LAPSE_EXPONENT: f64 = 0.7;
pub(super) const DEFAULT_DENSITY_REF_KGPM3: f64 = RHO0_KGPM3;
pub(super) const DEFAULT_CEILING_DECAY_M: f64 = 2000.0;

impl PropulsorConfig {
    /// Name of the array of tables in the airframe file.
    pub const ARRAY: &'static str = "propulsors";

    /// Every kind-specific key: (name, given?, kinds that use it).
    pub(super) fn kind_keys(&self) -> [(&'static str, bool, u8); 31] {
        [
            ("spin", self.spin.is_some(), ROTOR | PROPELLER | ELECTRIC),
            (
                "thrust_coefficient_n_per_rad2ps2",
                self.thrust_coefficient_n_per_rad2ps2.is_some(),
                ROTOR,
            ),
            (
                "moment_coefficient_m",
                self.moment_coefficient_m.is_some(),
                ROTOR,
            ),
            (
                "time_constant_up_s",
                self.time_constant_up_s.is_some(),
                ROTOR,
            ),
            (
                "time_constant_down_s",
                self.time_constant_down_s.is_some(),
                ROTOR,
            ),
            (
                "rotor_drag_coefficient",
                self.rotor_drag_coefficient.is_some(),
                ROTOR,
            ),
            (
                "rolling_moment_coefficient",
                self.rolling_moment_coefficient.is_some(),
                ROTOR,
            ),
            (
                "max_speed_radps",
                self.max_speed_radps.is_some(),
                ROTOR | PROPELLER,
            ),
            (
                "idle_speed_radps",
                self.idle_speed_radps.is_some(),
                ROTOR | PROPELLER,
            ),
            (
                "rotor_inertia_kgm2",
                self.rotor_inertia_kgm2.is_some(),
                ROTOR | PROPELLER | ELECTRIC,
            ),
            (
                "diameter_m",
                self.diameter_m.is_some(),
                PROPELLER | ELECTRIC,
            ),
            ("ct", self.ct.is_some(), PROPELLER),
            ("cp", self.cp.is_some(), PROPELLER),
            (
                "time_constant_s",
                self.time_constant_s.is_some(),
                PROPELLER | ELECTRIC | JET,
            ),
            ("max_power_w", self.max_power_w.is_some(), PROPELLER),
            ("power_curve", self.power_curve.is_some(), PROPELLER),
            (
                "idle_power_fraction",
                self.idle_power_fraction.is_some(),
                PROPELLER,
            ),
            ("throttle_curve", self.throttle_curve.is_some(), PROPELLER),
            ("max_torque_nm", self.max_torque_nm.is_some(), PROPELLER),
            ("kv_rpm_per_volt", self.kv_rpm_per_volt.is_some(), ELECTRIC),
            ("kq_nm_per_a", self.kq_nm_per_a.is_some(), ELECTRIC),
            ("resistance_ohm", self.resistance_ohm.is_some(), ELECTRIC),
            (
                "no_load_current_a",
                self.no_load_current_a.is_some(),
                ELECTRIC,
            ),
            ("max_voltage_v", self.max_voltage_v.is_some(), ELECTRIC),
            ("ct_polynomial", self.ct_polynomial.is_some(), ELECTRIC),
            ("cq_polynomial", self.cq_polynomial.is_some(), ELECTRIC),
            ("static_thrust_n", self.static_thrust_n.is_some(), JET),
            ("lapse_exponent", self.lapse_exponent.is_some(), JET),
            ("density_ref_kgpm3", self.density_ref_kgpm3.is_some(), JET),
            ("ceiling_altitude_m", self.ceiling_altitude_m.is_some(), JET),
            ("ceiling_decay_m", self.ceiling_decay_m.is_some(), JET),
        ]
    }
}
