//! The linear model about a trim: the Jacobians A (state) and B (controls) of the full
//! nonlinear model, by central differences, and its modes.
//!
//! May use: [`crate::actuators`], [`crate::dynamics`], [`crate::frames`] and the rest of
//! [`crate::sim`] (the trim, the world); nothing above the simulation.
//!
//! # State
//!
//! Twelve states in the order of Stengel's FLIGHT (*Flight Dynamics*, 2004, sec. 3.6;
//! FLIGHT.m's `x = [u v w x y z p q r phi theta psi]`), SI units:
//!
//! | index | name | meaning |
//! |---|---|---|
//! | 0-2 | `u`, `v`, `w` | velocity relative to the Earth, body axes, m/s |
//! | 3-5 | `north`, `east`, `down` | position in the local NED frame at the trim point, m |
//! | 6-8 | `p`, `q`, `r` | body rates relative to the Earth, rad/s |
//! | 9-11 | `phi`, `theta`, `psi` | 3-2-1 Euler angles of the body to local NED, rad |
//!
//! The attitude is the three Euler angles, not the world's quaternion: a quaternion has four
//! components for three degrees of freedom, and its unit-norm direction would be a
//! spurious, singular direction of A. The derivatives are the world's
//! ([`World::steady_derivative_with_alpha_dot`]) for the velocity, position and rates, and
//! the Euler-angle kinematics (Stevens, Lewis & Johnson, *Aircraft Control and Simulation*,
//! 3rd ed., eq. 1.4-4) for the angles. Position enters through the air's density and speed
//! of sound and through gravity, so the height mode (the density-gradient root) appears; north,
//! east and heading enter nothing in still air over the flat Earth and give three neutral
//! (zero) roots.
//!
//! # Effectors and alpha-dot
//!
//! The effectors are at steady state for each command (servos at their targets, motors at
//! their steady speeds), as in trim; B is the response of the state derivative to the
//! channel commands through them. alpha-dot enters the aerodynamics (`cl_alpha_dot`,
//! `cm_alpha_dot`) and depends on w-dot: it is found by a fixed point, alpha-dot =
//! (u w' - w u') / (u^2 + w^2), which converges in a few passes.
//!
//! # Steps
//!
//! Central differences err by h^2 f'''/6 (truncation) and about eps |f| / h (round-off,
//! eps = 2.2e-16). Each step is small against the scale over which the model changes and
//! large against round-off: velocities 0.01 m/s (against airspeeds of 10-100 m/s:
//! truncation ~(0.01/17)^2 = 3e-7 relative), rates 1e-3 rad/s (against 2V/b, 27 rad/s
//! for the smallest airframe), angles 1e-4 rad (against the stall angle, ~0.2 rad), height
//! 1 m (against the density scale height, ~9 km: 1e-8), commands 1e-3 (of a range of 1 or
//! 2, taken one-sided inward within a step of a bound); round-off is below 1e-12 for every
//! one.

use super::trim::{Trim, held_for_pitch_trim};
use super::world::{CHANNELS, World};
use crate::dynamics::RigidBodyState;
use crate::frames::{Vec3, quat_from_euler};
use nalgebra::{Complex, DMatrix};

/// Number of linear states.
pub const STATES: usize = 12;

/// Names of the linear states, in order (see the module documentation).
pub const STATE_NAMES: [&str; STATES] = [
    "u", "v", "w", "north", "east", "down", "p", "q", "r", "phi", "theta", "psi",
];

/// Units of the linear states, in order.
pub const STATE_UNITS: [&str; STATES] = [
    "m/s", "m/s", "m/s", "m", "m", "m", "rad/s", "rad/s", "rad/s", "rad", "rad", "rad",
];

/// Central-difference steps of the states (see the module documentation).
pub const STATE_STEPS: [f64; STATES] = [
    0.01, 0.01, 0.01, 1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4,
];

/// Central-difference step of a channel command.
pub const CONTROL_STEP: f64 = 1e-3;

/// The linear model about a trim.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// d(state')/d(state), [`STATES`] x [`STATES`], in [`STATE_NAMES`] order.
    pub a: DMatrix<f64>,
    /// d(state')/d(command), [`STATES`] x `channels.len()`.
    pub b: DMatrix<f64>,
    /// The channels of B's columns: the trimmed channels, then those held at zero for the
    /// pitch trim (an elevator when a stabilator trims).
    pub channels: Vec<usize>,
}

/// The 12-state derivative at the trim plus `dx`, with the channels at the trim's plus `du`
/// (one entry per `channels`).
pub fn derivative(
    world: &World,
    trim: &Trim,
    dx: &[f64; STATES],
    channels: &[usize],
    du: &[f64],
) -> [f64; STATES] {
    let earth = &world.environment().earth;
    let ned_from_e = earth.ned_from_e(&trim.state.position_e);
    let e_from_ned = ned_from_e.inverse();
    let phi = trim.phi_rad + dx[9];
    let theta = trim.theta_rad + dx[10];
    let psi = trim.psi_rad + dx[11];
    let attitude = e_from_ned * quat_from_euler(phi, theta, psi);
    let omega_ie_b = attitude.inverse_transform_vector(&earth.omega_ie_e());
    let rates = trim.rates_rps + Vec3::new(dx[6], dx[7], dx[8]);
    let x = RigidBodyState {
        position_e: trim.state.position_e + e_from_ned * Vec3::new(dx[3], dx[4], dx[5]),
        velocity_b: trim.state.velocity_b + Vec3::new(dx[0], dx[1], dx[2]),
        attitude,
        omega_b: rates + omega_ie_b,
    };
    let mut cmd = trim.channels;
    for (&ch, &d) in channels.iter().zip(du) {
        cmd[ch] += d;
    }
    let v = x.velocity_b;
    let mut d = world.steady_derivative(&x, &cmd, true);
    for _ in 0..4 {
        let alpha_dot = (v.x * d[5] - v.z * d[3]) / (v.x * v.x + v.z * v.z).max(1e-9);
        d = world.steady_derivative_with_alpha_dot(&x, &cmd, true, alpha_dot);
    }
    let r_dot_ned = ned_from_e * Vec3::new(d[0], d[1], d[2]);
    // Euler-angle kinematics (Stevens & Lewis eq. 1.4-4)
    let (p, q, r) = (rates.x, rates.y, rates.z);
    let (sphi, cphi) = phi.sin_cos();
    let phi_dot = p + theta.tan() * (q * sphi + r * cphi);
    let theta_dot = q * cphi - r * sphi;
    let psi_dot = (q * sphi + r * cphi) / theta.cos();
    [
        d[3],
        d[4],
        d[5],
        r_dot_ned.x,
        r_dot_ned.y,
        r_dot_ned.z,
        d[10],
        d[11],
        d[12],
        phi_dot,
        theta_dot,
        psi_dot,
    ]
}

/// A by central differences with the given state steps.
pub fn state_matrix_with_steps(world: &World, trim: &Trim, steps: &[f64; STATES]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(STATES, STATES);
    for j in 0..STATES {
        let mut plus = [0.0; STATES];
        let mut minus = [0.0; STATES];
        plus[j] = steps[j];
        minus[j] = -steps[j];
        let fp = derivative(world, trim, &plus, &[], &[]);
        let fm = derivative(world, trim, &minus, &[], &[]);
        for i in 0..STATES {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * steps[j]);
        }
    }
    a
}

/// A with the steps of [`STATE_STEPS`].
pub fn state_matrix(world: &World, trim: &Trim) -> DMatrix<f64> {
    state_matrix_with_steps(world, trim, &STATE_STEPS)
}

/// The channels of B: the trimmed ones, then those a pitch-trim surface holds at zero.
pub fn control_channels(world: &World, trim: &Trim) -> Vec<usize> {
    let mut channels = trim.trimmed_channels.clone();
    if !trim.hover {
        channels.extend((0..CHANNELS).filter(|&ch| held_for_pitch_trim(world.vehicle(), ch)));
    }
    channels
}

/// Linearise `world`'s vehicle about `trim`.
pub fn linearize(world: &World, trim: &Trim) -> Linear {
    let a = state_matrix(world, trim);
    let channels = control_channels(world, trim);
    let actuators = &world.vehicle().actuators;
    let mut b = DMatrix::zeros(STATES, channels.len());
    for (j, &ch) in channels.iter().enumerate() {
        let lower = match actuators.role(ch) {
            crate::actuators::ChannelRole::Motor | crate::actuators::ChannelRole::Brake => 0.0,
            _ => -1.0,
        };
        let u0 = trim.channels[ch];
        // one-sided inward at a bound: the model beyond it is the clamped one
        let (hp, hm) = if u0 + CONTROL_STEP > 1.0 {
            (0.0, CONTROL_STEP)
        } else if u0 - CONTROL_STEP < lower {
            (CONTROL_STEP, 0.0)
        } else {
            (CONTROL_STEP, CONTROL_STEP)
        };
        let zero = [0.0; STATES];
        let mut du = vec![0.0; channels.len()];
        du[j] = hp;
        let fp = derivative(world, trim, &zero, &channels, &du);
        du[j] = -hm;
        let fm = derivative(world, trim, &zero, &channels, &du);
        for i in 0..STATES {
            b[(i, j)] = (fp[i] - fm[i]) / (hp + hm);
        }
    }
    Linear { a, b, channels }
}

/// What a root of A is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    ShortPeriod,
    Phugoid,
    /// The density-gradient root of the longitudinal set.
    Height,
    DutchRoll,
    Roll,
    Spiral,
    /// A zero root: north, east or heading, which nothing depends on.
    Neutral,
    /// Not in the expected form (a split pair, a hover).
    Unclassified,
}

impl ModeKind {
    pub fn name(self) -> &'static str {
        match self {
            ModeKind::ShortPeriod => "short period",
            ModeKind::Phugoid => "phugoid",
            ModeKind::Height => "height",
            ModeKind::DutchRoll => "dutch roll",
            ModeKind::Roll => "roll",
            ModeKind::Spiral => "spiral",
            ModeKind::Neutral => "neutral",
            ModeKind::Unclassified => "unclassified",
        }
    }
}

/// One eigenvalue of A and the mode it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    pub eigenvalue: Complex<f64>,
    pub kind: ModeKind,
}

impl Root {
    /// Natural frequency |lambda|, rad/s.
    pub fn omega_n_rps(&self) -> f64 {
        self.eigenvalue.norm()
    }

    /// Damping ratio -Re(lambda) / |lambda| (0 for a zero root).
    pub fn zeta(&self) -> f64 {
        let w = self.omega_n_rps();
        if w > 0.0 {
            -self.eigenvalue.re / w
        } else {
            0.0
        }
    }

    /// Damped period 2 pi / |Im(lambda)|, s, of an oscillatory root.
    pub fn period_s(&self) -> Option<f64> {
        (self.eigenvalue.im.abs() > IMAG_EPS)
            .then(|| 2.0 * std::f64::consts::PI / self.eigenvalue.im.abs())
    }

    /// Time constant -1 / Re(lambda), s, of a real, non-zero root (negative: divergent,
    /// the e-folding time of the growth).
    pub fn time_constant_s(&self) -> Option<f64> {
        (self.eigenvalue.im.abs() <= IMAG_EPS && self.eigenvalue.re != 0.0)
            .then(|| -1.0 / self.eigenvalue.re)
    }
}

/// Imaginary parts at or below this are real roots (as [`super::modes`]).
const IMAG_EPS: f64 = 1e-9;

/// The states whose rates depend on the position and heading only through north, east and
/// down: u v w down p q r phi theta; and north, east, psi, which nothing depends on in
/// still air over the flat Earth.
const DYNAMIC: [usize; 9] = [0, 1, 2, 5, 6, 7, 8, 9, 10];
const NEUTRAL: [usize; 3] = [3, 4, 11];
/// The longitudinal (u, w, down, q, theta) and lateral (v, p, r, phi) sets.
const LONGITUDINAL: [usize; 5] = [0, 2, 5, 7, 10];
const LATERAL: [usize; 4] = [1, 6, 8, 9];

/// Eigenvalues of the square sub-matrix of `a` on `idx`.
fn block_eigenvalues(a: &DMatrix<f64>, idx: &[usize]) -> Vec<Complex<f64>> {
    let n = idx.len();
    let sub = DMatrix::from_fn(n, n, |i, j| a[(idx[i], idx[j])]);
    sub.complex_eigenvalues().iter().copied().collect()
}

/// Name the roots of one set as [`super::modes`] names them: of the oscillatory pairs the
/// faster is the short period (Dutch roll) and the slower the phugoid; the real roots in
/// order of their real part (roll before spiral). A set not in that form is unclassified.
fn classify_set(ev: &[Complex<f64>], pairs: &[ModeKind], reals: &[ModeKind]) -> Vec<Root> {
    let mut osc: Vec<Complex<f64>> = ev.iter().copied().filter(|l| l.im > IMAG_EPS).collect();
    osc.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    let mut real: Vec<Complex<f64>> = ev
        .iter()
        .copied()
        .filter(|l| l.im.abs() <= IMAG_EPS)
        .collect();
    real.sort_by(|x, y| x.re.total_cmp(&y.re));
    let expected = osc.len() == pairs.len() && real.len() == reals.len();
    let name = |list: &[ModeKind], k: usize| {
        if expected {
            list[k]
        } else {
            ModeKind::Unclassified
        }
    };
    let mut out = Vec::new();
    for (k, l) in osc.iter().enumerate() {
        for eigenvalue in [*l, l.conj()] {
            out.push(Root {
                eigenvalue,
                kind: name(pairs, k),
            });
        }
    }
    for (k, l) in real.iter().enumerate() {
        out.push(Root {
            eigenvalue: *l,
            kind: name(reals, k),
        });
    }
    out
}

/// The eigenvalues of A, each named.
///
/// When the columns of north, east and psi are zero in the rows of the other states (still
/// air, flat Earth: nothing depends on them), A is block triangular: its eigenvalues are
/// three exact zeros (the neutral roots) and those of the nine other states, computed from
/// that block alone (the zero block is defective, and a solver on the whole A scatters its
/// roots by ~1e-7, as large as a height root). Otherwise the three roots nearest zero are
/// taken as neutral.
///
/// The names: the longitudinal set (u, w, down, q, theta) and the lateral set (v, p, r, phi)
/// are classified as [`super::modes`] classifies (short period, phugoid and the height
/// root; Dutch roll, roll, spiral), and each eigenvalue of A takes the name of the nearest
/// of those roots, the closest pairs first. A hover has no such modes: its roots are
/// neutral or unclassified.
pub fn roots(a: &DMatrix<f64>, hover: bool) -> Vec<Root> {
    let scale = 1.0 + a.amax();
    let triangular = DYNAMIC
        .iter()
        .all(|&i| NEUTRAL.iter().all(|&j| a[(i, j)].abs() <= 1e-9 * scale));
    let neutral_root = |l: Complex<f64>| Root {
        eigenvalue: l,
        kind: ModeKind::Neutral,
    };
    let (mut out, dynamic): (Vec<Root>, Vec<Complex<f64>>) = if triangular {
        (
            vec![neutral_root(Complex::new(0.0, 0.0)); 3],
            block_eigenvalues(a, &DYNAMIC),
        )
    } else {
        let mut all: Vec<Complex<f64>> = a.clone().complex_eigenvalues().iter().copied().collect();
        all.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
        let rest = all.split_off(3);
        (all.into_iter().map(neutral_root).collect(), rest)
    };
    let named: Vec<Root> = if hover {
        Vec::new()
    } else {
        let mut n = classify_set(
            &block_eigenvalues(a, &LONGITUDINAL),
            &[ModeKind::ShortPeriod, ModeKind::Phugoid],
            &[ModeKind::Height],
        );
        n.extend(classify_set(
            &block_eigenvalues(a, &LATERAL),
            &[ModeKind::DutchRoll],
            &[ModeKind::Roll, ModeKind::Spiral],
        ));
        n
    };
    // closest pairs first: every (eigenvalue, named root) pair by distance
    let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
    for (i, l) in dynamic.iter().enumerate() {
        for (k, r) in named.iter().enumerate() {
            pairs.push((i, k, (r.eigenvalue - l).norm()));
        }
    }
    pairs.sort_by(|x, y| x.2.total_cmp(&y.2));
    let mut kind = vec![ModeKind::Unclassified; dynamic.len()];
    let (mut done, mut used) = (vec![false; dynamic.len()], vec![false; named.len()]);
    for (i, k, _) in pairs {
        if !done[i] && !used[k] {
            kind[i] = named[k].kind;
            done[i] = true;
            used[k] = true;
        }
    }
    out.extend(dynamic.iter().zip(kind).map(|(l, kind)| Root {
        eigenvalue: *l,
        kind,
    }));
    out.sort_by(|x, y| {
        y.omega_n_rps()
            .total_cmp(&x.omega_n_rps())
            .then(y.eigenvalue.im.total_cmp(&x.eigenvalue.im))
    });
    out
}
