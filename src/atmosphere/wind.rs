//! Wind: steady vector + linear shear with altitude + Dryden turbulence + 1 - cosine gust.
//!
//! May use: [`crate::config`], [`crate::frames`] and the rest of [`crate::atmosphere`] (the
//! turbulence and the gust); nothing above physics.
//!
//! Every wind here is the **velocity of the air relative to the Earth**, NED, m/s (a "west
//! wind" of 10 m/s blows towards the east: `[0, 10, 0]`). The total is
//!
//!   wind_ned(h) = steady + shear(h) + turbulence + gust,
//!
//! where h is the height above ground and
//! * shear(h) = w_ground + (w_ref - w_ground) h / h_ref, linear in h and extrapolated
//!   linearly beyond [0, h_ref] in both directions (NESC check case 8, NASA/TM-2015-218675:
//!   east wind 70 ft/s at 30,000 ft to -20 ft/s at 0 ft is `ref_alt_agl_m = 9144`,
//!   `wind_at_ref_ned_mps = [0, 21.336, 0]`, `wind_at_ground_ned_mps = [0, -6.096, 0]`);
//! * turbulence is the Dryden model of [`super::turbulence`], resolved into NED with the
//!   axes chosen in the config: u along the horizontal mean wind (steady + shear at the
//!   current height, the default) or along the heading given in [`WindInput`], v to
//!   its right, w down;
//! * gust is the 1 - cosine gust of [`super::gust`].
//!
//! `Wind::update` advances the turbulence and the gust once per step (with the height,
//! airspeed, heading and time of the step); `Wind::wind_ned` then evaluates the steady and
//! shear parts at the height asked for and adds the turbulence and gust of the step. Stateful
//! parts sanitise their inputs (see the turbulence and gust docs) so their state never
//! becomes NaN; the stateless shear propagates a NaN height as a NaN wind.

use super::gust::{Gust, GustConfig};
use super::turbulence::{Dryden, Severity, TurbulenceAxes, TurbulenceConfig};
use crate::config::ValidationError;
use crate::frames::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// ChaCha stream used for the turbulence noise: the generator is
/// `ChaCha8Rng::seed_from_u64(seed)` with `set_stream(TURBULENCE_RNG_STREAM)`, so other
/// models seeded from the same run seed on another stream draw independent numbers.
pub const TURBULENCE_RNG_STREAM: u64 = 0x7475_7262; // "turb"

/// `[environment.wind.shear]`: a wind linear in height above ground.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearConfig {
    /// Height above ground of the upper reference point, m. > 0.
    pub ref_alt_agl_m: f64,
    /// Shear wind at `ref_alt_agl_m`, NED, m/s.
    pub wind_at_ref_ned_mps: [f64; 3],
    /// Shear wind at the ground (0 m above ground), NED, m/s. Default zero.
    #[serde(default)]
    pub wind_at_ground_ned_mps: [f64; 3],
}

/// `[environment.wind]`. Every key is optional; the default is still air.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    /// Steady wind at every height, NED, m/s (velocity of the air). Default zero.
    #[serde(default)]
    pub steady_ned_mps: [f64; 3],
    /// Linear shear, added to the steady wind. Default none.
    #[serde(default)]
    pub shear: Option<ShearConfig>,
    /// Dryden turbulence (MIL-F-8785C). Default none.
    #[serde(default)]
    pub turbulence: Option<TurbulenceConfig>,
    /// One 1 - cosine discrete gust. Default none.
    #[serde(default)]
    pub gust: Option<GustConfig>,
}

/// The strongest wind any wind key takes, m/s: the cap of the steady wind's
/// `SIM_WIND_SPD` (crate::sim::params), for every wind a file gives too (the steady wind,
/// both ends of a shear, a gust's peak, turbulence's 20 ft wind), so that a file cannot ask
/// for what the live parameter refuses. Beyond the strongest surface winds measured
/// (113 m/s, Barrow Island 1996), and far beyond what any airframe here flies in.
pub const MAX_WIND_SPEED_MPS: f64 = 100.0;

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A wind vector's check: finite components, and a speed of at most
/// [`MAX_WIND_SPEED_MPS`].
fn wind_vector(key: &str, v: &[f64; 3]) -> Result<(), ValidationError> {
    if !finite3(v) {
        return Err(err(key, "components must be finite"));
    }
    let speed = Vec3::from(*v).norm();
    if speed > MAX_WIND_SPEED_MPS {
        return Err(err(
            key,
            format!(
                "a wind of {speed} m/s is beyond the {MAX_WIND_SPEED_MPS} m/s that every wind \
                 key (and SIM_WIND_SPD) takes"
            ),
        ));
    }
    Ok(())
}

fn err(key: &str, message: impl Into<String>) -> ValidationError {
    ValidationError::new(format!("environment.wind.{key}"), message)
}

impl WindConfig {
    /// Semantic checks; key paths are absolute (`environment.wind.shear.ref_alt_agl_m`).
    pub fn validate(&self) -> Result<(), ValidationError> {
        wind_vector("steady_ned_mps", &self.steady_ned_mps)?;
        if let Some(s) = &self.shear {
            if !(s.ref_alt_agl_m > 0.0 && s.ref_alt_agl_m.is_finite()) {
                return Err(err(
                    "shear.ref_alt_agl_m",
                    format!(
                        "reference height must be finite and > 0 m, got {}",
                        s.ref_alt_agl_m
                    ),
                ));
            }
            wind_vector("shear.wind_at_ref_ned_mps", &s.wind_at_ref_ned_mps)?;
            wind_vector("shear.wind_at_ground_ned_mps", &s.wind_at_ground_ned_mps)?;
        }
        if let Some(t) = &self.turbulence {
            if let Some(w20) = t.w20_mps
                && !(0.0..=MAX_WIND_SPEED_MPS).contains(&w20)
            {
                return Err(err(
                    "turbulence.w20_mps",
                    format!(
                        "wind speed at 20 ft must be in 0..{MAX_WIND_SPEED_MPS} m/s, got {w20}"
                    ),
                ));
            }
            if let Some(s) = t.sigma_mps
                && !s.iter().all(|x| *x >= 0.0 && x.is_finite())
            {
                return Err(err(
                    "turbulence.sigma_mps",
                    format!("intensities must be finite and >= 0 m/s, got {s:?}"),
                ));
            }
            if let Some(l) = t.length_m
                && !l.iter().all(|x| *x > 0.0 && x.is_finite())
            {
                return Err(err(
                    "turbulence.length_m",
                    format!("scale lengths must be finite and > 0 m, got {l:?}"),
                ));
            }
        }
        if let Some(g) = &self.gust {
            if !g.start_s.is_finite() {
                return Err(err("gust.start_s", "start time must be finite"));
            }
            wind_vector("gust.amplitude_ned_mps", &g.amplitude_ned_mps)?;
            match (g.duration_s, g.length_m) {
                (Some(_), Some(_)) | (None, None) => {
                    return Err(err(
                        "gust",
                        "give exactly one of duration_s (time-based) and length_m (distance-based)",
                    ));
                }
                (Some(d), None) if !(d > 0.0 && d.is_finite()) => {
                    return Err(err(
                        "gust.duration_s",
                        format!("must be finite and > 0 s, got {d}"),
                    ));
                }
                (None, Some(l)) if !(l > 0.0 && l.is_finite()) => {
                    return Err(err(
                        "gust.length_m",
                        format!("must be finite and > 0 m, got {l}"),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// The turbulence noise generator of a run seed ([`TURBULENCE_RNG_STREAM`]).
fn turbulence_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(TURBULENCE_RNG_STREAM);
    rng
}

/// Inputs the wind model needs once per step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindInput {
    /// Simulation time of the step, s (the wind after `update` is valid at this time).
    pub t_s: f64,
    /// Step length, s: the turbulence is advanced by this much (nothing if <= 0 or NaN).
    pub dt_s: f64,
    /// Height above ground, m: sets the turbulence intensities and scale lengths and the
    /// mean wind used for the `mean_wind` turbulence axes.
    pub alt_agl_m: f64,
    /// True airspeed, m/s: T = L / V of the turbulence (floored at 1 m/s) and the progress of
    /// a distance-based gust.
    pub airspeed_mps: f64,
    /// Heading of the vehicle (yaw psi, clockwise from north), rad: direction of the
    /// turbulence u axis when `axes = "heading"`, and the fallback of `"mean_wind"` in a
    /// calm. NaN or inf counts as 0 (north).
    pub heading_rad: f64,
}

/// Shear precomputed as wind(h) = ground + slope * h.
#[derive(Clone, Copy, Debug)]
struct Shear {
    ground_ned: Vec3,
    slope_ned_per_m: Vec3,
}

/// Wind model of a run.
#[derive(Clone, Debug)]
pub struct Wind {
    steady_ned: Vec3,
    shear: Option<Shear>,
    turbulence: Option<Dryden>,
    gust: Option<Gust>,
    turbulence_ned: Vec3,
    /// The run seed, for turbulence switched on later ([`Wind::set_turbulence_severity`]).
    seed: u64,
}

impl Wind {
    /// The wind of a run from its (validated) configuration and the run seed. Never panics;
    /// a shear with a non-positive reference height is treated as the constant ground wind.
    pub fn new(cfg: &WindConfig, seed: u64) -> Self {
        let shear = cfg.shear.map(|s| {
            let ground = Vec3::from(s.wind_at_ground_ned_mps);
            let at_ref = Vec3::from(s.wind_at_ref_ned_mps);
            let slope = if s.ref_alt_agl_m > 0.0 {
                (at_ref - ground) / s.ref_alt_agl_m
            } else {
                Vec3::zeros()
            };
            Shear {
                ground_ned: ground,
                slope_ned_per_m: slope,
            }
        });
        let turbulence = cfg
            .turbulence
            .map(|t| Dryden::new(&t, turbulence_rng(seed)));
        Wind {
            steady_ned: Vec3::from(cfg.steady_ned_mps),
            shear,
            turbulence,
            gust: cfg.gust.as_ref().map(Gust::new),
            turbulence_ned: Vec3::zeros(),
            seed,
        }
    }

    /// The steady wind (without shear, turbulence or gust), NED, m/s.
    pub fn steady_ned(&self) -> Vec3 {
        self.steady_ned
    }

    /// Replace the steady wind from the next evaluation on.
    pub fn set_steady_ned(&mut self, steady_ned: Vec3) {
        self.steady_ned = steady_ned;
    }

    /// The MIL-F-8785C severity of the turbulence; None without turbulence.
    pub fn turbulence_severity(&self) -> Option<Severity> {
        self.turbulence.as_ref().map(Dryden::severity)
    }

    /// Switch the turbulence to a MIL-F-8785C severity (its W20 and intensities; explicit
    /// intensities, scale lengths and W20 of the configuration give way, the axes stay), or
    /// off with None. Turbulence switched on for the first time starts from the stationary
    /// state drawn with the run seed's turbulence stream, as at the start of a run; one
    /// switched to another severity keeps its filter state, so its output changes scale
    /// without a jump in its time history.
    pub fn set_turbulence_severity(&mut self, severity: Option<Severity>) {
        match (severity, &mut self.turbulence) {
            (None, _) => {
                self.turbulence = None;
                self.turbulence_ned = Vec3::zeros();
            }
            (Some(s), Some(d)) => d.set_severity(s),
            (Some(s), None) => {
                let cfg = TurbulenceConfig {
                    severity: s,
                    ..TurbulenceConfig::default()
                };
                self.turbulence = Some(Dryden::new(&cfg, turbulence_rng(self.seed)));
            }
        }
    }

    /// Whether [`Wind::update`] reads [`WindInput::heading_rad`]: only the turbulence does.
    pub fn uses_heading(&self) -> bool {
        self.turbulence.is_some()
    }

    /// Advance the stochastic and time-dependent parts by one step.
    pub fn update(&mut self, input: &WindInput) {
        if let Some(g) = &mut self.gust {
            g.update(input.t_s, input.dt_s, input.airspeed_mps);
        }
        let mean = self.mean_wind_ned(input.alt_agl_m);
        let Some(turb) = &mut self.turbulence else {
            return;
        };
        turb.update(input.dt_s, input.airspeed_mps, input.alt_agl_m);
        let heading = if input.heading_rad.is_finite() {
            input.heading_rad
        } else {
            0.0
        };
        let psi = match turb.axes() {
            TurbulenceAxes::Heading => heading,
            TurbulenceAxes::MeanWind => {
                if mean.x.is_finite() && mean.y.is_finite() && (mean.x != 0.0 || mean.y != 0.0) {
                    mean.y.atan2(mean.x)
                } else {
                    heading
                }
            }
        };
        let [u, v, w] = turb.uvw_mps();
        let (s, c) = psi.sin_cos();
        // u axis (cos psi, sin psi, 0), v axis (-sin psi, cos psi, 0), w axis down.
        self.turbulence_ned = Vec3::new(c * u - s * v, s * u + c * v, w);
    }

    /// Steady + shear wind at a height above ground, NED, m/s (no turbulence or gust).
    pub fn mean_wind_ned(&self, alt_agl_m: f64) -> Vec3 {
        match &self.shear {
            Some(s) => self.steady_ned + s.ground_ned + s.slope_ned_per_m * alt_agl_m,
            None => self.steady_ned,
        }
    }

    /// Turbulence of the current step, NED, m/s (zero before the first update).
    pub fn turbulence_ned(&self) -> Vec3 {
        self.turbulence_ned
    }

    /// Gust of the current step, NED, m/s (zero before the first update).
    pub fn gust_ned(&self) -> Vec3 {
        self.gust.as_ref().map_or_else(Vec3::zeros, Gust::value_ned)
    }

    /// Total wind (velocity of the air relative to the Earth), NED, m/s, at an altitude above
    /// ground, valid for the current step.
    pub fn wind_ned(&self, alt_agl_m: f64) -> Vec3 {
        self.mean_wind_ned(alt_agl_m) + self.turbulence_ned + self.gust_ned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default configuration is still air at every height and time.
    #[test]
    fn default_is_still_air() {
        let mut w = Wind::new(&WindConfig::default(), 1);
        w.update(&WindInput {
            t_s: 1.0,
            dt_s: 0.01,
            alt_agl_m: 100.0,
            airspeed_mps: 20.0,
            heading_rad: 0.3,
        });
        assert_eq!(w.wind_ned(100.0), Vec3::zeros());
        assert_eq!(w.wind_ned(-1.0), Vec3::zeros());
    }

    /// Unknown keys are rejected (deny_unknown_fields), known ones parse.
    #[test]
    fn toml_keys_are_checked() {
        let ok: WindConfig = toml::from_str(
            "steady_ned_mps = [1.0, 2.0, 0.0]\n\
             [shear]\nref_alt_agl_m = 100.0\nwind_at_ref_ned_mps = [0.0, 5.0, 0.0]\n\
             [turbulence]\nseverity = \"moderate\"\naxes = \"mean_wind\"\n\
             [gust]\nstart_s = 5.0\nduration_s = 2.0\namplitude_ned_mps = [0.0, 0.0, -3.0]\n",
        )
        .unwrap();
        assert!(ok.validate().is_ok());
        assert!(toml::from_str::<WindConfig>("steady_ned = [1.0, 2.0, 0.0]").is_err());
        assert!(toml::from_str::<WindConfig>("[turbulence]\nsigma = 1.0").is_err());
    }

    /// Validation names the offending key.
    #[test]
    fn validation_points_at_the_key() {
        let mut cfg = WindConfig {
            shear: Some(ShearConfig {
                ref_alt_agl_m: 0.0,
                wind_at_ref_ned_mps: [0.0; 3],
                wind_at_ground_ned_mps: [0.0; 3],
            }),
            ..WindConfig::default()
        };
        assert_eq!(
            cfg.validate().unwrap_err().key_path,
            "environment.wind.shear.ref_alt_agl_m"
        );
        cfg.shear = None;
        cfg.gust = Some(GustConfig {
            start_s: 1.0,
            duration_s: Some(1.0),
            length_m: Some(10.0),
            amplitude_ned_mps: [0.0; 3],
        });
        assert_eq!(
            cfg.validate().unwrap_err().key_path,
            "environment.wind.gust"
        );
        cfg.gust = None;
        cfg.turbulence = Some(TurbulenceConfig {
            length_m: Some([100.0, 0.0, 100.0]),
            ..TurbulenceConfig::default()
        });
        assert_eq!(
            cfg.validate().unwrap_err().key_path,
            "environment.wind.turbulence.length_m"
        );
    }

    /// With mean-wind axes and a wind towards the east, u lies along east and v along south
    /// (to the right of east): check with a turbulence that has only a u part.
    #[test]
    fn mean_wind_axes_follow_the_wind_direction() {
        let cfg = WindConfig {
            steady_ned_mps: [0.0, 10.0, 0.0],
            turbulence: Some(TurbulenceConfig {
                sigma_mps: Some([1.0, 0.0, 0.0]),
                ..TurbulenceConfig::default()
            }),
            ..WindConfig::default()
        };
        let mut w = Wind::new(&cfg, 3);
        w.update(&WindInput {
            t_s: 0.01,
            dt_s: 0.01,
            alt_agl_m: 50.0,
            airspeed_mps: 10.0,
            heading_rad: 1.0, // ignored: the mean wind sets the axes
        });
        let t = w.turbulence_ned();
        assert!(t.y.abs() > 1e-6, "u component expected along east");
        assert!(t.x.abs() < 1e-12 && t.z.abs() < 1e-12);
    }

    /// With heading axes, heading 90 deg puts v (right of the nose) along south.
    #[test]
    fn heading_axes_follow_the_heading() {
        let cfg = WindConfig {
            turbulence: Some(TurbulenceConfig {
                sigma_mps: Some([0.0, 1.0, 0.0]),
                axes: TurbulenceAxes::Heading,
                ..TurbulenceConfig::default()
            }),
            ..WindConfig::default()
        };
        let mut w = Wind::new(&cfg, 3);
        w.update(&WindInput {
            t_s: 0.01,
            dt_s: 0.01,
            alt_agl_m: 50.0,
            airspeed_mps: 10.0,
            heading_rad: std::f64::consts::FRAC_PI_2,
        });
        let t = w.turbulence_ned();
        assert!(t.x.abs() > 1e-6, "v component expected along north/south");
        assert!(t.y.abs() < 1e-12 && t.z.abs() < 1e-12);
    }
}
