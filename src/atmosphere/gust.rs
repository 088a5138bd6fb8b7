//! Discrete "1 - cosine" gust (MIL-F-8785C 3.7.4; FAR/CS 25.341 use the same shape).
//!
//! May use: [`crate::frames`]; nothing above physics.
//!
//! MIL-F-8785C writes the gust ramp as v = (v_m / 2) (1 - cos(pi x / d_m)) for 0 <= x <= d_m,
//! reaching v_m at the gust gradient distance d_m. Here the ramp is followed by its mirror
//! image, giving the full pulse used for gust-response checks:
//!
//!   v(x) = (A / 2) (1 - cos(2 pi x / len)) for 0 <= x <= len, 0 otherwise,
//!
//! i.e. d_m = len / 2, the peak A is reached in the middle of the gust and the velocity is
//! continuous with a continuous first derivative at both ends.
//!
//! The progress x is either **time** since `start_s` (when `duration_s` is given: len is the
//! duration) or **distance flown through the air** since `start_s` (when `length_m` is given:
//! x = sum of airspeed * dt over the steps after `start_s`, with the airspeed handed to
//! `Wind::update`; a vehicle at zero airspeed never gets through such a gust).

use crate::frames::Vec3;
use serde::Deserialize;

/// `[environment.wind.gust]`: one 1 - cosine gust. Give exactly one of `duration_s` and
/// `length_m`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustConfig {
    /// Simulation time at which the gust begins, s.
    pub start_s: f64,
    /// Total duration of the gust, s (time-based gust). > 0.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Total length of the gust along the flight path, m (distance-based gust: twice the
    /// MIL-F-8785C gradient distance d_m). > 0.
    #[serde(default)]
    pub length_m: Option<f64>,
    /// Peak gust velocity (velocity of the air), NED, m/s, reached in the middle of the gust.
    pub amplitude_ned_mps: [f64; 3],
}

/// 1 - cosine shape factor in [0, 1] at progress `x` of a gust of total extent `len`
/// (0 outside [0, len], also for NaN x or a non-positive len).
#[inline]
pub fn one_minus_cosine(x: f64, len: f64) -> f64 {
    if len > 0.0 && x >= 0.0 && x <= len {
        0.5 * (1.0 - (2.0 * std::f64::consts::PI * x / len).cos())
    } else {
        0.0
    }
}

/// How the gust progresses.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Extent {
    /// Time-based, total duration, s.
    Duration(f64),
    /// Distance-based, total length, m.
    Length(f64),
}

/// State of one gust during a run.
#[derive(Clone, Debug)]
pub struct Gust {
    start_s: f64,
    extent: Extent,
    amplitude_ned: Vec3,
    /// Distance flown through the air since the start, m (distance-based gusts only).
    distance_m: f64,
    /// Current gust velocity, NED, m/s.
    value_ned: Vec3,
}

impl Gust {
    /// A gust from its configuration. If both or neither of `duration_s`/`length_m` are set
    /// (rejected by `WindConfig::validate`), `duration_s` wins and a missing one means a
    /// gust that never blows.
    pub fn new(cfg: &GustConfig) -> Self {
        let extent = match (cfg.duration_s, cfg.length_m) {
            (Some(d), _) => Extent::Duration(d),
            (None, Some(l)) => Extent::Length(l),
            (None, None) => Extent::Duration(0.0),
        };
        Gust {
            start_s: cfg.start_s,
            extent,
            amplitude_ned: Vec3::from(cfg.amplitude_ned_mps),
            distance_m: 0.0,
            value_ned: Vec3::zeros(),
        }
    }

    /// Evaluate the gust at time `t_s`; for a distance-based gust first add the distance
    /// flown over the part of the step `(t_s - dt_s, t_s]` after the start. A NaN or
    /// negative airspeed counts as 0.
    pub fn update(&mut self, t_s: f64, dt_s: f64, airspeed_mps: f64) {
        let factor = match self.extent {
            Extent::Duration(d) => one_minus_cosine(t_s - self.start_s, d),
            Extent::Length(l) => {
                let since_start = t_s - self.start_s;
                if since_start > 0.0 && dt_s > 0.0 {
                    let dt_in = dt_s.min(since_start);
                    let v = airspeed_mps.max(0.0);
                    if (v * dt_in).is_finite() {
                        self.distance_m += v * dt_in;
                    }
                }
                if since_start >= 0.0 {
                    one_minus_cosine(self.distance_m, l)
                } else {
                    0.0
                }
            }
        };
        self.value_ned = self.amplitude_ned * factor;
    }

    /// Current gust velocity, NED, m/s.
    pub fn value_ned(&self) -> Vec3 {
        self.value_ned
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time_gust() -> Gust {
        Gust::new(&GustConfig {
            start_s: 2.0,
            duration_s: Some(1.0),
            length_m: None,
            amplitude_ned_mps: [0.0, 0.0, -4.0],
        })
    }

    /// Distance-based: at 50 m/s the 100 m gust peaks 1 s after the start, ends after 2 s.
    #[test]
    fn distance_gust_progresses_with_airspeed() {
        let mut g = Gust::new(&GustConfig {
            start_s: 1.0,
            duration_s: None,
            length_m: Some(100.0),
            amplitude_ned_mps: [3.0, 0.0, 0.0],
        });
        let dt = 0.01;
        let mut peak: f64 = 0.0;
        let mut peak_t = 0.0;
        for k in 1..=400 {
            let t = k as f64 * dt;
            g.update(t, dt, 50.0);
            if g.value_ned().x > peak {
                peak = g.value_ned().x;
                peak_t = t;
            }
            if !(1.0..=3.0 + 1e-9).contains(&t) {
                assert!(g.value_ned().x.abs() < 1e-9, "t = {t}");
            }
        }
        assert!((peak - 3.0).abs() < 1e-9);
        assert!((peak_t - 2.0).abs() < 1e-6);
    }

    /// A distance-based gust does not advance at zero (or NaN) airspeed.
    #[test]
    fn distance_gust_stands_still_at_zero_airspeed() {
        let mut g = Gust::new(&GustConfig {
            start_s: 0.0,
            duration_s: None,
            length_m: Some(10.0),
            amplitude_ned_mps: [1.0, 1.0, 1.0],
        });
        for k in 1..100 {
            g.update(k as f64 * 0.1, 0.1, if k % 2 == 0 { 0.0 } else { f64::NAN });
            assert_eq!(g.value_ned(), Vec3::zeros());
        }
    }

    /// NaN time gives no gust rather than NaN.
    #[test]
    fn nan_time_gives_zero() {
        let mut g = time_gust();
        g.update(f64::NAN, 0.01, 10.0);
        assert_eq!(g.value_ned(), Vec3::zeros());
    }
}
