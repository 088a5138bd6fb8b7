//! Linear modes about a trim: the small-perturbation state matrix of the full nonlinear model
//! ([`super::linearize`]), its longitudinal (u, w, q, theta) and lateral (v, p, r, phi)
//! sets taken apart, and their eigenvalues named as the classic modes (Etkin & Reid,
//! *Dynamics of Flight*, ch. 6-7): short period and phugoid, Dutch roll, roll subsidence
//! and spiral. These leave out the couplings between the sets and with the height;
//! [`super::linearize::roots`] gives the roots of the whole A.
//!
//! May use: the rest of [`crate::sim`] (the trim, the linear model, the world); nothing
//! above the simulation.

use super::trim::Trim;
use super::world::World;
use nalgebra::{Complex, Matrix4};

/// An oscillatory mode: natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillation {
    pub omega_n_rps: f64,
    pub zeta: f64,
}

impl Oscillation {
    fn from_eigenvalue(l: Complex<f64>) -> Self {
        let omega_n = l.norm();
        Oscillation {
            omega_n_rps: omega_n,
            zeta: if omega_n > 0.0 { -l.re / omega_n } else { 0.0 },
        }
    }

    /// Damped period, s (infinite when not oscillatory).
    pub fn period_s(&self) -> f64 {
        let wd = self.omega_n_rps * (1.0 - self.zeta * self.zeta).max(0.0).sqrt();
        if wd > 0.0 {
            2.0 * std::f64::consts::PI / wd
        } else {
            f64::INFINITY
        }
    }
}

/// The classic modes of a fixed-wing aircraft at a trim point. Modes that are not found in
/// the expected form (e.g. a short period split into two real roots) are `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct Modes {
    pub longitudinal_eigenvalues: Vec<Complex<f64>>,
    pub lateral_eigenvalues: Vec<Complex<f64>>,
    pub short_period: Option<Oscillation>,
    pub phugoid: Option<Oscillation>,
    pub dutch_roll: Option<Oscillation>,
    /// Roll-subsidence eigenvalue, 1/s (negative = stable).
    pub roll: Option<f64>,
    /// Spiral eigenvalue, 1/s (positive = divergent).
    pub spiral: Option<f64>,
}

/// Linearise `world`'s vehicle about `trim` and find its modes: the sets (u, w, q, theta)
/// and (v, p, r, phi) of the full state matrix of [`super::linearize`].
pub fn modes(world: &World, trim: &Trim) -> Modes {
    let a = super::linearize::state_matrix(world, trim);
    // indices in the linear state (u v w north east down p q r phi theta psi)
    const LON: [usize; 4] = [0, 2, 7, 10];
    const LAT: [usize; 4] = [1, 6, 8, 9];
    let sub = |idx: [usize; 4]| Matrix4::from_fn(|i, j| a[(idx[i], idx[j])]);
    let lon = sub(LON).complex_eigenvalues();
    let lat = sub(LAT).complex_eigenvalues();
    let lon: Vec<Complex<f64>> = lon.iter().copied().collect();
    let lat: Vec<Complex<f64>> = lat.iter().copied().collect();

    let oscillations = |ev: &[Complex<f64>]| {
        let mut o: Vec<Oscillation> = ev
            .iter()
            .filter(|l| l.im > 1e-9)
            .map(|l| Oscillation::from_eigenvalue(*l))
            .collect();
        o.sort_by(|x, y| x.omega_n_rps.total_cmp(&y.omega_n_rps));
        o
    };
    let lon_osc = oscillations(&lon);
    let (short_period, phugoid) = match lon_osc.len() {
        2 => (Some(lon_osc[1]), Some(lon_osc[0])),
        1 => {
            // one pair only: it is the phugoid if slow, else the short period
            if lon_osc[0].omega_n_rps < 1.0 {
                (None, Some(lon_osc[0]))
            } else {
                (Some(lon_osc[0]), None)
            }
        }
        _ => (None, None),
    };
    let lat_osc = oscillations(&lat);
    let mut reals: Vec<f64> = lat
        .iter()
        .filter(|l| l.im.abs() <= 1e-9)
        .map(|l| l.re)
        .collect();
    reals.sort_by(f64::total_cmp);
    let (roll, spiral) = if reals.len() == 2 {
        (Some(reals[0]), Some(reals[1]))
    } else {
        (None, None)
    };
    Modes {
        longitudinal_eigenvalues: lon,
        lateral_eigenvalues: lat,
        short_period,
        phugoid,
        dutch_roll: lat_osc.last().copied(),
        roll,
        spiral,
    }
}
