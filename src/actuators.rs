//! Actuators: from the autopilot's normalised output channels to control-surface
//! deflections and motor commands, with the servo's limits, rate limit and lag.
//!
//! Owns the `[[surfaces]]` schema, its validation, the channel map (which channel drives a
//! motor or a surface), the servo dynamics and the surface mixes. May use:
//! [`crate::channels`] (the channel count, roles and sanitiser), [`crate::aero`] (the
//! deflections it feeds) and [`crate::config`] (validation errors); nothing above physics.
//!
//! Each control surface is one `[[surfaces]]` table of the airframe file:
//!
//! ```toml
//! [[surfaces]]
//! name = "elevon_left"
//! channel = 0                 # autopilot output channel, 0..15, command -1..1
//! max_deflection_deg = 25.0   # deflection at command +1 (trailing edge down)
//! min_deflection_deg = -20.0  # optional: deflection at command -1; default -max
//! scale = 1.0                 # optional; default 1
//! offset = 0.0                # optional, normalised units (trim); default 0
//! reversed = false            # optional; default false
//! rate_limit_dps = 300.0      # optional; no rate limit when absent
//! time_constant_s = 0.02      # optional first-order lag; default 0 (none)
//! mix = { elevator = 0.5, aileron = -0.5 }    # what it drives, per radian of its own
//! ```
//!
//! Motors have no table here: the propulsors' `channel`s are motor channels (command 0..1).
//! A channel may drive several surfaces (one servo, linked surfaces) or several motors, but
//! not both a motor and a surface.
//!
//! # From command to deflection
//!
//! 1. The channel value `u` is sanitised ([`Actuators::command`], by the channel
//!    [`Sanitiser`]): NaN or infinite values are held at the channel's last good value,
//!    values outside the channel's range (servos -1..1, motors 0..1) are clamped, both
//!    counted and logged (the sanitising rules are in [`crate::channels`]). The physics
//!    never sees a non-finite or out-of-range command.
//! 2. Per surface: `u' = clamp(s u scale + offset, -1, 1)` with `s = -1` when `reversed`;
//!    the target angle is `u' max_deflection` for `u' >= 0` and `-u' min_deflection` for
//!    `u' < 0` (so unequal up and down travel, e.g. differential ailerons, is possible).
//! 3. The deflection `d` follows the target `d_c` through a first-order lag and a rate limit
//!    ([`Actuators::advance`], once per step of `dt`): first the lag, exact for a target held
//!    over the step, `d_lag = d_c + (d - d_c) exp(-dt / tau)`; then the change is limited,
//!    `d += clamp(d_lag - d, -R dt, R dt)`. Without a lag (`tau = 0`) a step of the command
//!    becomes a ramp of slope exactly `R`; without a rate limit the response is exactly
//!    `1 - exp(-t / tau)` at the step instants; with both, the servo slews at `R` until the
//!    lag asks for less. The deflection always stays between the limits.
//! 4. Disarmed (or before the first command): motor commands are 0 (motors stopped) and
//!    every surface's target is 0 rad (centred, regardless of `offset`); the channel
//!    values are not read, and the held "last good" values are reset to 0.
//!
//! # Mixing into the aerodynamic deflections
//!
//! The aerodynamic model ([`crate::aero::Deflections`]) sees five equivalent deflections,
//! with its sign conventions: elevator, flap and stabilator positive trailing edge down, aileron
//! positive with the right aileron trailing edge down (rolls left), rudder positive
//! trailing edge left (yaws left). Each surface adds `mix.x * d` to deflection `x`, where
//! `d` is its own deflection. Take a surface's own positive sense as trailing edge down
//! (trailing edge left for a vertical surface); then, with the equivalent deflections the
//! average of the left and right halves (`elevator = (d_l + d_r) / 2`,
//! `aileron = (d_r - d_l) / 2`, `rudder = (d_l - d_r) / 2` for a V-tail):
//!
//! | configuration | surface | mix |
//! |---|---|---|
//! | conventional | aileron servo driving both ailerons (right TE down for +) | `{ aileron = 1.0 }` |
//! | | elevator | `{ elevator = 1.0 }` |
//! | | rudder (TE left for +) | `{ rudder = 1.0 }` |
//! | | flaps | `{ flap = 1.0 }` |
//! | stabilator (all-moving tail) | stabilator (TE down for +) | `{ elevator = 1.0 }` |
//! | separate (differential) ailerons | left aileron / right aileron | `{ aileron = -0.5 }` / `{ aileron = 0.5 }` |
//! | flying wing, elevons | left elevon / right elevon | `{ elevator = 0.5, aileron = -0.5 }` / `{ elevator = 0.5, aileron = 0.5 }` |
//! | V-tail, ruddervators | left / right (TE down for +) | `{ elevator = 0.5, rudder = 0.5 }` / `{ elevator = 0.5, rudder = -0.5 }` |
//!
//! (The V-tail signs: the left panel's lifting normal points up and inboard, to the right,
//! so its trailing edge down pushes the tail right and yaws the nose left, which is positive
//! rudder; the right panel's does the opposite. The dihedral's share of pitch and yaw
//! power is in the aerodynamic derivatives of the equivalent elevator and rudder.)
//! A stabilator is an elevator whose derivative is that of the whole tail. An aircraft with
//! both, an all-moving tail for trim and an elevator on it (Stengel's business jet), gives
//! the tail `{ stabilator = 1.0 }`, with its own derivatives (`cl_stabilator`,
//! `cm_stabilator`), and names it in `[trim] pitch_surface`.
//!
//! # Per-step cost
//!
//! Fixed arrays of [`CHANNELS`] entries and vectors built once: [`Actuators::command`],
//! [`Actuators::advance`] and [`Actuators::deflections`] allocate nothing.

use crate::aero::Deflections;
use crate::channels::{CHANNELS, Sanitiser};
use crate::config::ValidationError;
use serde::Deserialize;

pub use crate::channels::ChannelRole;

/// Which equivalent deflections a surface drives, per radian of its own deflection.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixConfig {
    #[serde(default)]
    pub aileron: f64,
    #[serde(default)]
    pub elevator: f64,
    #[serde(default)]
    pub rudder: f64,
    #[serde(default)]
    pub flap: f64,
    #[serde(default)]
    pub stabilator: f64,
}

/// One `[[surfaces]]` entry of an airframe file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceConfig {
    pub name: String,
    pub channel: usize,
    /// Deflection at command +1, deg (> 0).
    pub max_deflection_deg: f64,
    /// Deflection at command -1, deg (< 0); default `-max_deflection_deg`.
    #[serde(default)]
    pub min_deflection_deg: Option<f64>,
    #[serde(default = "default_scale")]
    pub scale: f64,
    /// Added to the (reversed, scaled) command, normalised units.
    #[serde(default)]
    pub offset: f64,
    #[serde(default)]
    pub reversed: bool,
    /// Maximum deflection rate, deg/s; unlimited when absent.
    #[serde(default)]
    pub rate_limit_dps: Option<f64>,
    /// First-order lag, s; 0 = none.
    #[serde(default)]
    pub time_constant_s: f64,
    pub mix: MixConfig,
}

fn default_scale() -> f64 {
    1.0
}

impl SurfaceConfig {
    /// Name of the array of tables in the airframe file.
    pub const ARRAY: &'static str = "surfaces";
}

/// A validated control surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub name: String,
    pub channel: usize,
    /// Deflection at command +1 (> 0) and -1 (< 0), rad.
    pub max_rad: f64,
    pub min_rad: f64,
    pub scale: f64,
    pub offset: f64,
    pub reversed: bool,
    /// rad/s; infinite when unlimited.
    pub rate_limit_rps: f64,
    pub time_constant_s: f64,
    /// [aileron, elevator, rudder, flap, stabilator] per radian of this surface.
    pub mix: [f64; 5],
}

impl Surface {
    /// Target deflection for a sanitised channel value `u` in -1..1, rad.
    pub fn target_rad(&self, u: f64) -> f64 {
        let s = if self.reversed { -1.0 } else { 1.0 };
        let v = (s * u * self.scale + self.offset).clamp(-1.0, 1.0);
        if v >= 0.0 {
            v * self.max_rad
        } else {
            -v * self.min_rad
        }
    }
}

fn check(key: String, ok: bool, v: f64, rule: &str) -> Result<f64, ValidationError> {
    if ok && v.is_finite() {
        Ok(v)
    } else {
        Err(ValidationError::new(
            key,
            format!("must be {rule}, got {v}"),
        ))
    }
}

impl SurfaceConfig {
    /// Validate; `index` is the entry's place in `[[surfaces]]` (errors name
    /// `surfaces[index].key`). Rules: channel 0..15; max deflection in (0, 180] deg, min in
    /// [-180, 0); scale and offset finite; rate limit > 0 if given; time constant >= 0; mix
    /// finite with at least one non-zero entry.
    pub fn build(&self, index: usize) -> Result<Surface, ValidationError> {
        self.build_read(index, false)
    }

    /// As [`SurfaceConfig::build`]; `read_elsewhere`: something besides the aerodynamics reads
    /// the deflection (a propulsor's tilt), so the mix may be empty.
    pub fn build_read(
        &self,
        index: usize,
        read_elsewhere: bool,
    ) -> Result<Surface, ValidationError> {
        let k = |key: &str| format!("{}[{index}].{key}", SurfaceConfig::ARRAY);
        if self.channel >= CHANNELS {
            return Err(ValidationError::new(
                k("channel"),
                format!("must be 0..{}, got {}", CHANNELS - 1, self.channel),
            ));
        }
        let max = self.max_deflection_deg;
        check(
            k("max_deflection_deg"),
            max > 0.0 && max <= 180.0,
            max,
            "in (0, 180] deg",
        )?;
        let min = self.min_deflection_deg.unwrap_or(-max);
        check(
            k("min_deflection_deg"),
            (-180.0..0.0).contains(&min),
            min,
            "in [-180, 0) deg",
        )?;
        check(k("scale"), true, self.scale, "finite")?;
        check(k("offset"), true, self.offset, "finite")?;
        let rate = match self.rate_limit_dps {
            Some(r) => check(k("rate_limit_dps"), r > 0.0, r, "> 0")?.to_radians(),
            None => f64::INFINITY,
        };
        let tau = self.time_constant_s;
        check(k("time_constant_s"), tau >= 0.0, tau, ">= 0")?;
        let m = &self.mix;
        let mix = [m.aileron, m.elevator, m.rudder, m.flap, m.stabilator];
        let names = ["aileron", "elevator", "rudder", "flap", "stabilator"];
        for (name, v) in names.iter().zip(mix) {
            check(k(&format!("mix.{name}")), true, v, "finite")?;
        }
        if mix.iter().all(|v| *v == 0.0) && !read_elsewhere {
            return Err(ValidationError::new(
                k("mix"),
                "drives no deflection and tilts no propulsor: name it in a propulsor's \
                 `tilt.servo`, or give at least one of aileron, elevator, rudder, flap, \
                 stabilator",
            ));
        }
        Ok(Surface {
            name: self.name.clone(),
            channel: self.channel,
            max_rad: max.to_radians(),
            min_rad: min.to_radians(),
            scale: self.scale,
            offset: self.offset,
            reversed: self.reversed,
            rate_limit_rps: rate,
            time_constant_s: tau,
            mix,
        })
    }
}

/// The actuators of one vehicle: the channel sanitiser, the surfaces' servo dynamics and
/// the motor commands.
#[derive(Clone, Debug)]
pub struct Actuators {
    surfaces: Vec<Surface>,
    /// Deflection state of each surface, rad.
    deflection_rad: Vec<f64>,
    /// Target of each surface from the last command, rad.
    target_rad: Vec<f64>,
    channels: Sanitiser,
}

impl Actuators {
    /// Build from the `[[surfaces]]` entries and the propulsors' channels (motor channels).
    /// Errors name `surfaces[i].key`; a channel that drives a surface and a motor is an error
    /// at `surfaces[i].channel`.
    pub fn new(
        surfaces: &[SurfaceConfig],
        motor_channels: &[usize],
    ) -> Result<Actuators, ValidationError> {
        Actuators::with_servos(surfaces, motor_channels, &[])
    }

    /// As [`Actuators::new`], with the names of the surfaces whose deflection something
    /// besides the aerodynamics reads (tilt servos): their mix may be empty.
    pub fn with_servos(
        surfaces: &[SurfaceConfig],
        motor_channels: &[usize],
        read_elsewhere: &[&str],
    ) -> Result<Actuators, ValidationError> {
        let mut role = [ChannelRole::Unused; CHANNELS];
        for &c in motor_channels {
            if let Some(r) = role.get_mut(c) {
                *r = ChannelRole::Motor;
            }
        }
        let mut built = Vec::with_capacity(surfaces.len());
        for (i, cfg) in surfaces.iter().enumerate() {
            let s = cfg.build_read(i, read_elsewhere.contains(&cfg.name.as_str()))?;
            if role[s.channel] == ChannelRole::Motor {
                return Err(ValidationError::new(
                    format!("{}[{i}].channel", SurfaceConfig::ARRAY),
                    format!(
                        "channel {} already drives a motor (motors take 0..1, servos -1..1)",
                        s.channel
                    ),
                ));
            }
            if surfaces[..i].iter().any(|o| o.name == cfg.name) {
                return Err(ValidationError::new(
                    format!("{}[{i}].name", SurfaceConfig::ARRAY),
                    format!("duplicate surface name `{}`", cfg.name),
                ));
            }
            role[s.channel] = ChannelRole::Servo;
            built.push(s);
        }
        let n = built.len();
        Ok(Actuators {
            surfaces: built,
            deflection_rad: vec![0.0; n],
            target_rad: vec![0.0; n],
            channels: Sanitiser::new(role),
        })
    }

    /// Give the ground contacts' steering and brake channels their roles, so that they too
    /// are read through the sanitiser (NaN held, range clamped and counted, 0 disarmed):
    /// `steering` and `brakes` are (contact index, channel). A steering channel may be a
    /// surface's (a rudder that also steers the nose wheel), not a motor's; a brake
    /// channel drives nothing else. Errors name `ground.contacts[i].KEY`.
    pub fn with_ground_channels(
        mut self,
        steering: &[(usize, usize)],
        brakes: &[(usize, usize)],
    ) -> Result<Actuators, ValidationError> {
        let mut role = self.channels.roles();
        let clash = |i: usize, key: &str, ch: usize, what: &str| {
            ValidationError::new(
                format!("ground.contacts[{i}].{key}"),
                format!("channel {ch} already drives {what}"),
            )
        };
        for &(i, ch) in steering {
            match role.get(ch) {
                Some(ChannelRole::Motor) => {
                    return Err(clash(i, "steering_channel", ch, "a motor (0..1)"));
                }
                Some(ChannelRole::Brake) => {
                    return Err(clash(i, "steering_channel", ch, "a brake (0..1)"));
                }
                Some(_) => role[ch] = ChannelRole::Servo,
                None => {}
            }
        }
        for &(i, ch) in brakes {
            match role.get(ch) {
                Some(ChannelRole::Motor) => return Err(clash(i, "brake_channel", ch, "a motor")),
                Some(ChannelRole::Servo) => {
                    return Err(clash(
                        i,
                        "brake_channel",
                        ch,
                        "a surface or steering (-1..1)",
                    ));
                }
                Some(_) => role[ch] = ChannelRole::Brake,
                None => {}
            }
        }
        self.channels = Sanitiser::new(role);
        Ok(self)
    }

    /// The sanitised commands of every channel: what [`Actuators::held`] gives for each.
    pub fn sanitised(&self) -> [f64; CHANNELS] {
        std::array::from_fn(|ch| self.channels.held(ch))
    }

    /// Take one set of channel commands at simulated time `time_s` (for the warning rate).
    /// Sanitises them (module documentation, step 1) and sets the surfaces' targets; the
    /// deflections move in [`Actuators::advance`].
    pub fn command(&mut self, channels: &[f64; CHANNELS], armed: bool, time_s: f64) {
        self.channels.command(channels, armed, time_s);
        for (s, target) in self.surfaces.iter().zip(self.target_rad.iter_mut()) {
            *target = if armed {
                s.target_rad(self.channels.held(s.channel))
            } else {
                0.0
            };
        }
    }

    /// Move every surface toward its target over `dt_s` (module documentation, step 3).
    /// A non-finite or non-positive `dt_s` changes nothing.
    pub fn advance(&mut self, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        for ((s, d), &target) in self
            .surfaces
            .iter()
            .zip(self.deflection_rad.iter_mut())
            .zip(self.target_rad.iter())
        {
            let lagged = if s.time_constant_s > 0.0 {
                target + (*d - target) * (-dt_s / s.time_constant_s).exp()
            } else {
                target
            };
            let max_step = s.rate_limit_rps * dt_s;
            *d = (*d + (lagged - *d).clamp(-max_step, max_step)).clamp(s.min_rad, s.max_rad);
        }
    }

    /// Put every surface at its target at once (steady state, for trim and start-up).
    pub fn settle(&mut self) {
        self.deflection_rad.copy_from_slice(&self.target_rad);
    }

    /// Back to the initial condition: disarmed, centred, nothing held, counters zero.
    pub fn reset(&mut self) {
        self.deflection_rad.fill(0.0);
        self.target_rad.fill(0.0);
        self.channels.reset();
    }

    /// The equivalent deflections the aerodynamic model sees: the mixed sum.
    pub fn deflections(&self) -> Deflections {
        let mut out = Deflections::default();
        for (s, &d) in self.surfaces.iter().zip(self.deflection_rad.iter()) {
            out.aileron_rad += s.mix[0] * d;
            out.elevator_rad += s.mix[1] * d;
            out.rudder_rad += s.mix[2] * d;
            out.flap_rad += s.mix[3] * d;
            out.stabilator_rad += s.mix[4] * d;
        }
        out
    }

    /// The sanitised motor command of `channel`, 0..1: 0 when disarmed, or when the channel
    /// is not a motor channel (or does not exist).
    pub fn motor_command(&self, channel: usize) -> f64 {
        self.channels.motor_command(channel)
    }

    pub fn armed(&self) -> bool {
        self.channels.armed()
    }

    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// Each surface's deflection, rad, in the order of `[[surfaces]]`.
    pub fn surface_deflections_rad(&self) -> &[f64] {
        &self.deflection_rad
    }

    /// Each surface's current target, rad.
    pub fn surface_targets_rad(&self) -> &[f64] {
        &self.target_rad
    }

    /// The last good (sanitised) command of `channel`: 0 when disarmed or before any good
    /// value, or for a channel that does not exist.
    pub fn held(&self, channel: usize) -> f64 {
        if channel < CHANNELS {
            self.channels.held(channel)
        } else {
            0.0
        }
    }

    /// What `channel` drives (Unused for a channel that does not exist).
    pub fn role(&self, channel: usize) -> ChannelRole {
        self.channels.role(channel)
    }

    /// NaN/inf commands received on `channel` (held).
    pub fn non_finite_count(&self, channel: usize) -> u64 {
        self.channels.non_finite_count(channel)
    }

    /// Out-of-range commands received on `channel` (clamped).
    pub fn out_of_range_count(&self, channel: usize) -> u64 {
        self.channels.out_of_range_count(channel)
    }

    /// All rejected commands (non-finite + out of range) on all channels.
    pub fn rejected_total(&self) -> u64 {
        self.channels.rejected_total()
    }

    /// Warnings logged so far (at most one per channel per second of simulated time).
    pub fn warnings_logged(&self) -> u64 {
        self.channels.warnings_logged()
    }
}
