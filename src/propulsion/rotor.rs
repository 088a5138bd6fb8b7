//! `kind = "rotor"`: Gazebo's multicopter motor model (PX4-SITL_gazebo-classic
//! `gazebo_motor_model.cpp`, after Furrer et al., *RotorS*, 2016) with its forces scaled by
//! the density ratio `sigma = rho / rho0` (rho0 = [`RHO0_KGPM3`], US-1976 sea level):
//! `T = sigma kF w^2` along `a`, `Q = kM T`, rotor drag `F_d = -sigma w c_d v_p_perp`
//! (Martin & Salaün, "The true role of accelerometer feedback in quadrotor control",
//! ICRA 2010), where `v_p_perp` is the part of `v_p` perpendicular to `a`, and rolling
//! moment `M_r = -sigma s w c_r v_p_perp`. The rolling moment carries the spin sign `s`,
//! which Gazebo omits: the advancing blade, which lifts more, is on the side set by the
//! spin, so mirrored rotors cancel, as they physically do. Gazebo has no density (its
//! constants hold at one air); the density ratio is blade-element theory's: every
//! aerodynamic force of a rotor at a given speed is proportional to rho
//! (`T = C_T rho A (w R)^2` with `C_T` fixed by the blade geometry, Leishman,
//! *Principles of Helicopter Aerodynamics*, 2nd ed., sec. 2.5 and 3.3), so the constants
//! are those at rho0 and the hover speed rises as `1 / sqrt(sigma)` with altitude.
//! Gazebo's linear fade of thrust with the axial air speed is optional
//! (`axial_fade_speed_mps`, Gazebo `maxRelativeAirspeed`, default none): the thrust along
//! the axis is multiplied by `clamp(1 - |v_axial| / V_fade, 0, 1)`, with `v_axial` the air
//! velocity along the axis either way, and the reaction torque is left at `kM` times the
//! unfaded thrust, as `gazebo_motor_model.cpp` does (its own comment: "this has to be
//! modelled better"; it is what PX4's Gazebo VTOLs fly with, their pushers fading to nothing
//! at 30 m/s). The speed follows its command with the lag of [`super::lag`].
//!
//! Owns [`RotorConfig`], the rotor's keys, and [`Rotor`]. May use: the US-1976 sea-level
//! density of [`crate::atmosphere`], [`crate::config`], [`super::lag`], the checks of
//! [`super::validate`] and the shared [`super::Load`] / [`super::Flow`] of the dispatch;
//! nothing above physics.

use super::lag::{SpeedLag, speed_lag};
use super::spin::Spin;
use super::validate::{non_negative, positive};
use super::{Flow, Load, PropulsorState, Shaft};
use crate::atmosphere::us1976::RHO0_KGPM3;
use crate::config::ValidationError;
use serde::Deserialize;

/// The keys of `kind = "rotor"` besides the common ones (module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorConfig {
    pub spin: Spin,
    /// kF, N/(rad/s)^2: `T = kF w^2` at rho0 (Gazebo `motorConstant`).
    pub thrust_coefficient_n_per_rad2ps2: f64,
    /// kM, m: reaction torque `Q = kM T` (Gazebo `momentConstant`).
    pub moment_coefficient_m: f64,
    /// Speed at command 1, rad/s.
    pub max_speed_radps: f64,
    /// Speed when armed at command 0 (Gazebo `zeroPositionArmed`), rad/s; default 0.
    #[serde(default)]
    pub idle_speed_radps: f64,
    /// Speed per unit command, rad/s (Gazebo's channel `input_scaling`); the commanded
    /// speed is capped at `max_speed_radps`. Default `max_speed_radps - idle_speed_radps`.
    #[serde(default)]
    pub speed_per_command_radps: Option<f64>,
    /// Lag when speeding up, s (Gazebo `timeConstantUp`).
    pub time_constant_up_s: f64,
    /// Lag when slowing down, s (Gazebo `timeConstantDown`).
    pub time_constant_down_s: f64,
    /// c_d, N s^2/(rad m): drag `-w c_d v_perp` (Gazebo `rotorDragCoefficient`); default 0.
    #[serde(default)]
    pub rotor_drag_coefficient: f64,
    /// c_r, N s^2/rad: rolling moment `-s w c_r v_perp` (Gazebo
    /// `rollingMomentCoefficient`, here with the spin sign); default 0.
    #[serde(default)]
    pub rolling_moment_coefficient: f64,
    /// Rotor inertia about its spin axis, kg m^2; default 0.
    #[serde(default)]
    pub rotor_inertia_kgm2: f64,
    /// Axial air speed at which the thrust has faded to 0, m/s (Gazebo
    /// `maxRelativeAirspeed`); default none (no fade).
    #[serde(default)]
    pub axial_fade_speed_mps: Option<f64>,
}

/// A validated rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rotor {
    /// Spin sign `s`: +1 ccw, -1 cw.
    pub(super) spin: f64,
    /// kF, N/(rad/s)^2 at rho0 (Gazebo `motorConstant`).
    pub(super) kf: f64,
    /// kM, m: `Q = kM T` (Gazebo `momentConstant`).
    pub(super) km: f64,
    pub(super) lag: SpeedLag,
    /// c_d, N s^2/(rad m) at rho0 (Gazebo `rotorDragCoefficient`).
    pub(super) drag: f64,
    /// c_r, N s^2/rad at rho0 (Gazebo `rollingMomentCoefficient`).
    pub(super) rolling: f64,
    /// Rotor inertia about its spin axis, kg m^2.
    pub(super) inertia: f64,
    /// `1 / V_fade`, s/m: the thrust fades as `1 - |v_axial| / V_fade`; 0 without a fade.
    pub(super) fade_per_mps: f64,
}

impl Rotor {
    /// Validate the keys of entry `prefix`: kF > 0; kM, the drag and rolling coefficients
    /// and the inertia >= 0; the fade speed, if given, > 0; the lag as [`speed_lag`] checks
    /// it.
    pub(super) fn build(cfg: &RotorConfig, prefix: &str) -> Result<Rotor, ValidationError> {
        let k = |key: &str| format!("{prefix}.{key}");
        Ok(Rotor {
            spin: cfg.spin.sign(),
            kf: positive(
                k("thrust_coefficient_n_per_rad2ps2"),
                cfg.thrust_coefficient_n_per_rad2ps2,
            )?,
            km: non_negative(k("moment_coefficient_m"), cfg.moment_coefficient_m)?,
            lag: speed_lag(
                prefix,
                cfg.max_speed_radps,
                cfg.idle_speed_radps,
                cfg.speed_per_command_radps,
                ("time_constant_up_s", cfg.time_constant_up_s),
                ("time_constant_down_s", cfg.time_constant_down_s),
            )?,
            drag: non_negative(k("rotor_drag_coefficient"), cfg.rotor_drag_coefficient)?,
            rolling: non_negative(
                k("rolling_moment_coefficient"),
                cfg.rolling_moment_coefficient,
            )?,
            inertia: non_negative(k("rotor_inertia_kgm2"), cfg.rotor_inertia_kgm2)?,
            fade_per_mps: match cfg.axial_fade_speed_mps {
                Some(v) => 1.0 / positive(k("axial_fade_speed_mps"), v)?,
                None => 0.0,
            },
        })
    }

    /// Thrust, rotor drag and rolling moment at `state` in `flow` (module documentation).
    #[inline]
    pub(super) fn load(&self, state: &PropulsorState, flow: &Flow) -> Load {
        let a = flow.axis;
        let w = state.value.max(0.0);
        // Density ratio; a NaN density stays NaN (a broken state shows).
        let sigma = if flow.rho < 0.0 {
            0.0
        } else {
            flow.rho / RHO0_KGPM3
        };
        let thrust = sigma * self.kf * w * w;
        let pushed = if self.fade_per_mps > 0.0 {
            thrust * (1.0 - flow.v_axial.abs() * self.fade_per_mps).clamp(0.0, 1.0)
        } else {
            thrust
        };
        let v_perp = flow.v_p - a * flow.v_axial;
        Load {
            force_b: a * pushed - v_perp * (sigma * w * self.drag),
            moment_b: -(v_perp * (sigma * self.spin * w * self.rolling)),
            thrust_n: pushed,
            torque_nm: self.km * thrust,
            speed_radps: w,
            current_a: 0.0,
            shaft: Some(Shaft {
                spin: self.spin,
                inertia: self.inertia,
                acceleration: self.lag.acceleration(state),
            }),
        }
    }
}
