//! Noise processes and sample scheduling shared by the sensor models.
//!
//! May use: [`crate::frames`]; nothing above physics.
//!
//! * Every sensor draws from its own ChaCha8 stream: the run seed is the key
//!   (`ChaCha8Rng::seed_from_u64(seed)`) and the sensor's fixed stream number is the ChaCha
//!   nonce (`set_stream`). The numbers ([`STREAM_ACCEL`], ...) spell four ASCII letters, like
//!   the atmosphere's `TURBULENCE_RNG_STREAM` ("turb"), so no two models of a run share a
//!   stream. Streams are independent: a sensor that draws more or fewer numbers (another GPS
//!   rate, a turn-on bias switched on) does not shift any other sensor's noise.
//! * White noise of a sensor sampled at `rate_hz` with a (one-sided) noise density `N` has the
//!   per-sample standard deviation `sigma = N * sqrt(rate_hz)`: the discrete equivalent of an
//!   integrating sampler (kalibr "IMU Noise Model"; the same `1/sqrt(dt)` scaling as
//!   PX4-SITL_gazebo-classic `src/gazebo_imu_plugin.cpp`, `addNoise`). Its Allan deviation is
//!   `N / sqrt(tau)` (IEEE Std 952-1997, Annex C: angle/velocity random walk, slope -1/2).
//! * Biases are first-order Gauss-Markov processes driven by a random walk `K` with correlation
//!   time `tau`, discretised exactly over the sample interval `T` (Maybeck, *Stochastic Models,
//!   Estimation and Control* Vol. 1, eq. 4-114, as in gazebo_imu_plugin.cpp):
//!   `b[k+1] = exp(-T/tau) b[k] + w[k]`, `var(w) = K^2 tau/2 (1 - exp(-2T/tau))`.
//!   With `tau = inf` this is the pure random walk, `var(w) = K^2 T`.

use crate::frames::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// ChaCha stream of the accelerometer.
pub const STREAM_ACCEL: u64 = 0x6163_6365; // "acce"
/// ChaCha stream of the gyroscope.
pub const STREAM_GYRO: u64 = 0x6779_726f; // "gyro"
/// ChaCha stream of the barometer.
pub const STREAM_BARO: u64 = 0x6261_726f; // "baro"
/// ChaCha stream of the magnetometer.
pub const STREAM_MAG: u64 = 0x6d61_676e; // "magn"
/// ChaCha stream of the differential-pressure (airspeed) sensor.
pub const STREAM_AIRSPEED: u64 = 0x7069_746f; // "pito"
/// ChaCha stream of the GPS receiver.
pub const STREAM_GPS: u64 = 0x676e_7373; // "gnss"
/// ChaCha stream of the rangefinder.
pub const STREAM_RANGEFINDER: u64 = 0x726e_6766; // "rngf"

/// The generator of one sensor: key from the run seed, nonce = the sensor's stream.
pub fn stream_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// One standard normal number (Ziggurat, rand_distr).
#[inline]
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// Per-sample standard deviation of white noise of density `density` sampled at `rate_hz`.
#[inline]
pub fn white_sigma(density: f64, rate_hz: f64) -> f64 {
    density * rate_hz.sqrt()
}

/// A first-order Gauss-Markov process (or a pure random walk), advanced once per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussMarkov {
    /// State transition over one sample interval, exp(-T/tau).
    phi: f64,
    /// Standard deviation of the driving noise over one sample interval.
    sigma_d: f64,
    /// Current value.
    pub value: f64,
}

impl GaussMarkov {
    /// From a random-walk density `random_walk` (units of the quantity per sqrt(s)), the
    /// correlation time `tau_s` (`f64::INFINITY` for a pure random walk) and the sample
    /// interval `dt_s`; starts at zero. Maybeck eq. 4-114.
    pub fn from_random_walk(random_walk: f64, tau_s: f64, dt_s: f64) -> Self {
        let (phi, sigma_d) = if tau_s.is_infinite() {
            (1.0, random_walk * dt_s.sqrt())
        } else {
            let phi = (-dt_s / tau_s).exp();
            let var = random_walk * random_walk * tau_s / 2.0 * -(-2.0 * dt_s / tau_s).exp_m1();
            (phi, var.sqrt())
        };
        GaussMarkov {
            phi,
            sigma_d,
            value: 0.0,
        }
    }

    /// From the stationary standard deviation `sigma` and correlation time `tau_s`:
    /// `var(w) = sigma^2 (1 - exp(-2T/tau))`. Starts at zero; see [`GaussMarkov::start_stationary`].
    pub fn from_stationary_sigma(sigma: f64, tau_s: f64, dt_s: f64) -> Self {
        let phi = (-dt_s / tau_s).exp();
        let sigma_d = sigma * (-(-2.0 * dt_s / tau_s).exp_m1()).sqrt();
        GaussMarkov {
            phi,
            sigma_d,
            value: 0.0,
        }
    }

    /// Draw the initial value from the stationary distribution N(0, sigma^2).
    pub fn start_stationary(&mut self, sigma: f64, rng: &mut ChaCha8Rng) {
        self.value = sigma * standard_normal(rng);
    }

    /// Advance one sample interval and return the new value. Always draws exactly one number,
    /// so the stream layout does not depend on the parameter values.
    #[inline]
    pub fn step(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        self.value = self.phi * self.value + self.sigma_d * standard_normal(rng);
        self.value
    }
}

/// The error model of a three-axis inertial or magnetic sensor, per axis independently:
/// `y_i = (1 + s_i) x_i + b0_i + b_i(t) + sigma n_i`, saturated at `+-range`
/// (scale factor `s`, turn-on bias `b0`, Gauss-Markov bias `b(t)`, white noise `n`).
#[derive(Clone, Debug, PartialEq)]
pub struct NoisyTriad {
    sigma_white: f64,
    scale_factor_error: Vec3,
    turn_on_bias: Vec3,
    bias: [GaussMarkov; 3],
    range: f64,
}

impl NoisyTriad {
    /// `sigma_white`: per-sample white noise; `random_walk`, `tau_s`: bias process;
    /// `turn_on_sigma`: standard deviation of the constant turn-on bias, drawn here from `rng`;
    /// `dt_s`: sample interval; `range`: saturation (`f64::INFINITY` for none).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sigma_white: f64,
        random_walk: f64,
        tau_s: f64,
        turn_on_sigma: f64,
        scale_factor_error: [f64; 3],
        range: f64,
        dt_s: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let mut turn_on_bias = Vec3::zeros();
        for b in turn_on_bias.iter_mut() {
            *b = turn_on_sigma * standard_normal(rng);
        }
        NoisyTriad {
            sigma_white,
            scale_factor_error: Vec3::from(scale_factor_error),
            turn_on_bias,
            bias: [GaussMarkov::from_random_walk(random_walk, tau_s, dt_s); 3],
            range,
        }
    }

    /// One measurement of the true vector `x`. Draws two numbers per axis (bias, then white),
    /// axis by axis, as gazebo_imu_plugin.cpp does.
    #[inline]
    pub fn measure(&mut self, x: &Vec3, rng: &mut ChaCha8Rng) -> Vec3 {
        let mut y = Vec3::zeros();
        for i in 0..3 {
            let b = self.bias[i].step(rng);
            let n = self.sigma_white * standard_normal(rng);
            let v = (1.0 + self.scale_factor_error[i]) * x[i] + self.turn_on_bias[i] + b + n;
            // f64::clamp keeps a NaN (documented: NaN in, NaN out).
            y[i] = v.clamp(-self.range, self.range);
        }
        y
    }

    /// The constant turn-on bias drawn for this run.
    pub fn turn_on_bias(&self) -> Vec3 {
        self.turn_on_bias
    }
}

/// When a sensor of a given rate samples, on a simulation stepping at `dt_s`.
///
/// The first call samples; after that a sample is due at the step nearest to each multiple
/// of the period after the first sample (`t + dt/2 >= t0 + k T`), so a rate that divides the
/// step rate gives exactly equal intervals and no drift accumulates. A rate at or above the step
/// rate samples every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    period_s: f64,
    t0_s: f64,
    next_k: u64,
    started: bool,
}

impl Schedule {
    pub fn new(rate_hz: f64) -> Self {
        Schedule {
            period_s: 1.0 / rate_hz,
            t0_s: 0.0,
            next_k: 0,
            started: false,
        }
    }

    /// Is a sample due at time `t_s`? Call once per step. A NaN time is never due.
    #[inline]
    pub fn due(&mut self, t_s: f64, dt_s: f64) -> bool {
        if !self.started {
            if !t_s.is_finite() {
                return false;
            }
            self.started = true;
            self.t0_s = t_s;
            self.next_k = 1;
            return true;
        }
        let horizon = t_s + 0.5 * dt_s;
        if horizon >= self.t0_s + self.next_k as f64 * self.period_s {
            // Skip whole periods if the clock jumped (never loops).
            let k_now = ((horizon - self.t0_s) / self.period_s).floor();
            self.next_k = if k_now.is_finite() && k_now >= self.next_k as f64 {
                k_now as u64 + 1
            } else {
                self.next_k + 1
            };
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ensemble variance of `n` realisations of a process after `steps` steps.
    fn ensemble_var(mut make: impl FnMut() -> GaussMarkov, steps: usize, n: usize) -> f64 {
        let mut rng = stream_rng(7, 99);
        let mut sum2 = 0.0;
        for _ in 0..n {
            let mut p = make();
            for _ in 0..steps {
                p.step(&mut rng);
            }
            sum2 += p.value * p.value;
        }
        sum2 / n as f64
    }

    #[test]
    fn random_walk_variance_grows_as_k_squared_t() {
        // K = 0.01 /sqrt(s), T = 10 s in 100 steps: var = K^2 T = 1e-3. With 4000 realisations
        // the variance estimate has a relative sd of sqrt(2/4000) = 2.2 %: 10 % is > 4 sigma.
        let var = ensemble_var(
            || GaussMarkov::from_random_walk(0.01, f64::INFINITY, 0.1),
            100,
            4000,
        );
        assert!((var / 1e-3 - 1.0).abs() < 0.1, "var = {var}");
    }

    #[test]
    fn gauss_markov_variance_follows_maybeck_4_114() {
        // K = 0.01, tau = 5 s, after 10 s: var = K^2 tau/2 (1 - exp(-2 * 10/5)) = 2.454e-4.
        let expected = 0.01f64.powi(2) * 5.0 / 2.0 * (1.0 - (-4.0f64).exp());
        let var = ensemble_var(|| GaussMarkov::from_random_walk(0.01, 5.0, 0.1), 100, 4000);
        assert!(
            (var / expected - 1.0).abs() < 0.1,
            "var = {var}, expected {expected}"
        );
    }

    #[test]
    fn stationary_process_keeps_its_sigma() {
        // Started stationary with sigma = 2, the variance stays 4 at any later time.
        let mut rng = stream_rng(3, 1);
        let mut sum2 = 0.0;
        let n = 4000;
        for _ in 0..n {
            let mut p = GaussMarkov::from_stationary_sigma(2.0, 3.0, 0.5);
            p.start_stationary(2.0, &mut rng);
            for _ in 0..7 {
                p.step(&mut rng);
            }
            sum2 += p.value * p.value;
        }
        let var = sum2 / n as f64;
        assert!((var / 4.0 - 1.0).abs() < 0.1, "var = {var}");
    }

    #[test]
    fn streams_of_one_seed_differ_and_repeat() {
        fn draws(seed: u64, stream: u64) -> [f64; 4] {
            let mut rng = stream_rng(seed, stream);
            std::array::from_fn(|_| standard_normal(&mut rng))
        }
        assert_eq!(draws(1, 1), draws(1, 1));
        assert_ne!(draws(1, 1), draws(1, 2));
        assert_ne!(draws(1, 1), draws(2, 1));
    }

    #[test]
    fn schedule_at_50_hz_on_250_hz_steps_samples_every_fifth_step() {
        let dt = 0.004;
        let mut s = Schedule::new(50.0);
        let due: Vec<usize> = (0..26).filter(|&k| s.due(k as f64 * dt, dt)).collect();
        assert_eq!(due, vec![0, 5, 10, 15, 20, 25]);
    }

    #[test]
    fn schedule_faster_than_the_step_samples_every_step() {
        let dt = 0.01;
        let mut s = Schedule::new(1000.0);
        assert!((0..10).all(|k| s.due(k as f64 * dt, dt)));
    }

    #[test]
    fn schedule_ignores_nan_time() {
        let mut s = Schedule::new(10.0);
        assert!(!s.due(f64::NAN, 0.01));
        assert!(s.due(0.0, 0.01));
        assert!(!s.due(f64::NAN, 0.01));
    }
}
