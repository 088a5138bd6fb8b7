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
//! Gazebo's ad-hoc linear fade of thrust to zero at 25 m/s of axial speed is not
//! modelled. The speed follows its command with the lag of [`super::lag`].
//!
//! Owns [`Rotor`]; uses the US-1976 sea-level density, [`super::lag`] and the shared
//! [`super::Load`] / [`super::Flow`] of the dispatch.

use super::lag::SpeedLag;
use super::{Flow, Load, PropulsorState, Shaft};
use crate::atmosphere::us1976::RHO0_KGPM3;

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
}

impl Rotor {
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
        let v_perp = flow.v_p - a * flow.v_axial;
        Load {
            force_b: a * thrust - v_perp * (sigma * w * self.drag),
            moment_b: -(v_perp * (sigma * self.spin * w * self.rolling)),
            thrust_n: thrust,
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
