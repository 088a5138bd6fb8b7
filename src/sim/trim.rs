//! Trim: the controls and attitude of steady flight (hover for a multirotor).
//!
//! May use: [`crate::actuators`], [`crate::airframe`], [`crate::config`],
//! [`crate::dynamics`], [`crate::earth`], [`crate::frames`] and the rest of [`crate::sim`]
//! (the solver, the world); nothing above the simulation.
//!
//! Fixed wing, after Stevens, Lewis & Johnson, *Aircraft Control and Simulation* (3rd ed.),
//! sec. 3.6: the unknowns are alpha, beta and the commands of every propulsor channel and
//! every control-surface channel (flaps are held at zero). Given the airspeed V, the
//! flight-path angle gamma and the turn rate psi_dot, the bank angle comes from the
//! coordinated-turn constraint (eq. 3.6-5), the pitch attitude from the rate-of-climb
//! constraint (eq. 3.6-3), and the body rates from the turn rate (eq. 3.6-6). The residuals
//! are the six body-axis accelerations u', v', w', p', q', r', driven to zero by damped least
//! squares with the effectors at steady state ([`World::steady_derivative`]).
//!
//! Multirotor hover: level, at rest, the unknowns are the motor commands; the same residuals.
//! A motor channel whose propulsors have all failed (`SIM_ENGINE_FAIL`) is no unknown.
//! With more channels than independent equations (two ailerons, four rotors) the solver
//! keeps the solution nearest its symmetric start.
//!
//! A VTOL is both: its airframe file says which channels each trim holds instead of solving
//! for them (`[trim] hover_hold`, `cruise_hold`: the pusher off in a hover, the lift rotors
//! off in cruise, the tilt servos upright or forward), and a hover trim of a vehicle with
//! aerodynamics is asked for with airspeed 0. A vehicle whose rotors tilt hovers with the
//! tilt it is held at, which need not be upright: its hover trim solves for pitch and
//! roll as well.

use super::solve::least_squares;
use super::world::{CHANNELS, ChannelCommands, World};
use crate::actuators::ChannelRole;
use crate::dynamics::RigidBodyState;
use crate::earth::{FlatGravity, Geodetic};
use crate::frames::{Vec3, quat_from_euler};

/// What steady flight is asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimRequest {
    /// True airspeed, m/s; `None` (or a vehicle without aerodynamics) means hover.
    pub airspeed_mps: Option<f64>,
    /// Flight-path angle, rad (climb positive).
    pub climb_rad: f64,
    /// Turn rate, rad/s (right positive).
    pub turn_rate_rps: f64,
    /// Heading, rad.
    pub heading_rad: f64,
}

impl TrimRequest {
    /// Straight and level (or a hover when `airspeed_mps` is None or 0), heading north.
    pub fn level(airspeed_mps: Option<f64>) -> Self {
        TrimRequest {
            airspeed_mps,
            climb_rad: 0.0,
            turn_rate_rps: 0.0,
            heading_rad: 0.0,
        }
    }
}

/// A trimmed flight condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Trim {
    pub hover: bool,
    pub channels: ChannelCommands,
    /// Channels the trim solved for.
    pub trimmed_channels: Vec<usize>,
    /// Channels the airframe holds in this trim (`[trim] hover_hold` / `cruise_hold`).
    pub held_channels: Vec<usize>,
    pub airspeed_mps: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub phi_rad: f64,
    pub theta_rad: f64,
    pub psi_rad: f64,
    /// Body rates (p, q, r), rad/s.
    pub rates_rps: Vec3,
    /// The trimmed state (frame E of the world).
    pub state: RigidBodyState,
    /// Norm of the residual accelerations, m/s^2 and rad/s^2.
    pub residual: f64,
    pub converged: bool,
    /// The unknowns the solution left on a bound of their range: what ran out when no
    /// steady flight exists (a control at full deflection, alpha at its search limit).
    pub at_limits: Vec<TrimLimit>,
    /// The range the solver searched alpha in, rad: [`WING_ALPHA_RAD`], or
    /// [`ROTORCRAFT_ALPHA_RAD`] when thrust, not a wing, carries the weight.
    pub alpha_search_rad: [f64; 2],
}

/// An unknown of the trim at a bound of its range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrimLimit {
    /// Angle of attack, rad, at the search bound.
    Alpha(f64),
    /// Sideslip, rad, at the search bound.
    Beta(f64),
    /// Bank angle, rad, at the search bound (a vehicle without a rudder).
    Bank(f64),
    /// A hover's pitch or roll, rad, at the search bound (a vehicle with tilting rotors).
    Attitude(f64),
    /// A channel at -1, 0 (motor) or +1: (channel, command).
    Channel(usize, f64),
}

/// The request as it will be honoured, or why it cannot be: it names something the vehicle
/// cannot do, or something a trim of this kind cannot honour. With no airspeed, a vehicle
/// with aerodynamics and a cruise speed (`[trim] cruise_airspeed_mps`) trims at that speed;
/// otherwise no airspeed asks for a hover, refused for a vehicle that cannot hover.
pub fn check_request(world: &World, req: &TrimRequest) -> Result<TrimRequest, String> {
    let mut req = *req;
    let vehicle = world.vehicle();
    if req.airspeed_mps.is_none() && vehicle.aero.is_some() {
        req.airspeed_mps = vehicle.cruise_airspeed_mps;
    }
    check_honoured(world, &req)?;
    Ok(req)
}

fn check_honoured(world: &World, req: &TrimRequest) -> Result<(), String> {
    let vehicle = world.vehicle();
    let name = &vehicle.name;
    let motors = (0..CHANNELS).any(|ch| vehicle.actuators.role(ch) == ChannelRole::Motor);
    let servos = (0..CHANNELS).any(|ch| vehicle.actuators.role(ch) == ChannelRole::Servo);
    if !motors && !servos {
        return Err(format!(
            "{name} has no controls to trim (no motor and no control surface): there is nothing \
             to solve for; fly it from a scenario's initial condition instead"
        ));
    }
    let asks_flight = req.airspeed_mps.is_some_and(|v| v > 0.0);
    if vehicle.aero.is_none() && asks_flight {
        return Err(format!(
            "{name} has no aerodynamic model, so its trim is hover only: --airspeed {} cannot \
             be honoured (omit it for the hover trim)",
            req.airspeed_mps.unwrap_or(0.0)
        ));
    }
    if !asks_flight && vehicle.aero.is_some() {
        let (up_n, weight_n) = (static_lift_n(world, |_| true), weight_n(world));
        if up_n < weight_n {
            let instead = match vehicle.cruise_airspeed_mps {
                Some(v) => format!("omit --airspeed for its cruise trim at {v} m/s"),
                None => "its airframe file gives no cruise speed ([trim] cruise_airspeed_mps)"
                    .to_string(),
            };
            return Err(format!(
                "{name} cannot hover (its propulsors lift at most {up_n:.1} N against a weight \
                 of {weight_n:.1} N): give --airspeed for a flight trim ({instead})"
            ));
        }
    }
    if !asks_flight && (req.climb_rad != 0.0 || req.turn_rate_rps != 0.0) {
        return Err(format!(
            "a hover trim is level and at rest: --climb-deg and --turn-rate need a flight trim \
             (give --airspeed{})",
            if vehicle.aero.is_none() {
                format!("; {name} has no aerodynamic model, so it has only the hover trim")
            } else {
                String::new()
            }
        ));
    }
    if asks_flight && !motors && req.climb_rad >= 0.0 {
        return Err(format!(
            "{name} has no propulsor: it cannot fly level or climb steadily (a glider trims \
             only in a descent: give a negative --climb-deg)"
        ));
    }
    Ok(())
}

/// The upward part of the full-command static thrust of the propulsors on the channels
/// `on` accepts, here (the air's density at the vehicle), N: what they lift in a hover.
fn static_lift_n(world: &World, on: impl Fn(usize) -> bool) -> f64 {
    let rho = world.aux().air.density_kgpm3;
    let propulsors = world.vehicle().propulsors.iter();
    propulsors
        .filter(|p| on(p.channel))
        .map(|p| p.max_static_lift_n(rho))
        .sum()
}

/// The vehicle's weight here, N.
fn weight_n(world: &World) -> f64 {
    world.vehicle().mass.mass_kg * world.aux().gravity_mps2
}

/// Alpha's search range for a fixed wing, rad: -15..25 deg, where a stability-derivative
/// model means something (a wing stalls at about 15 deg; past the top of the range a
/// linear lift model would go on lifting as no wing does).
pub const WING_ALPHA_RAD: [f64; 2] = [-0.2617993877991494, 0.4363323129985824];

/// Alpha's search range for a rotorcraft (the propulsors the trim solves for lift its
/// weight), rad: -80..80 deg. Its thrust, not a wing, holds it up, and it flies forward by
/// tilting its thrust: nose down by atan(drag / weight), about 20 deg for a PX4 Iris at
/// 10 m/s (rotor drag 4 x 1.75e-4 N s^2/(rad m) x 800 rad/s x 10 m/s = 5.6 N against
/// 15.2 N), 40 deg and more near its top speed, where its motors run out first.
pub const ROTORCRAFT_ALPHA_RAD: [f64; 2] = [-1.3962634015954636, 1.3962634015954636];

/// Residual accelerations below which a trim counts as found.
pub const TOLERANCE: f64 = 1e-7;

/// Solve for steady flight of `world`'s vehicle at its current position.
pub fn trim(world: &World, req: &TrimRequest) -> Trim {
    let vehicle = world.vehicle();
    let hover = vehicle.aero.is_none() || req.airspeed_mps.is_none_or(|v| v <= 0.0);
    let actuators = &vehicle.actuators;
    // a channel whose propulsors have all failed moves nothing: no unknown, left at 0
    let trimmed_channels: Vec<usize> = trimmed_channels(vehicle, hover)
        .into_iter()
        .filter(|&ch| !world.channel_dead(ch))
        .collect();
    let position_e = world.state().position_e;
    let earth = &world.environment().earth;
    let ned_from_e = earth.ned_from_e(&position_e);
    let v = if hover {
        0.0
    } else {
        req.airspeed_mps.unwrap_or(0.0)
    };
    let g = earth.gravity_e(&position_e).norm();

    // unknowns: [alpha, beta, (phi), channels...] (alpha, beta unused in hover; phi only
    // for a vehicle without a rudder, see `free_bank`)
    let bank = !hover && free_bank(vehicle, &trimmed_channels);
    // a hover of a vehicle whose rotors tilt: its held tilt need not be upright, so the
    // hover attitude (pitch, roll) is solved for too
    let tilted_hover = hover && vehicle.propulsors.iter().any(|p| p.tilt.is_some());
    let lead = if hover {
        if tilted_hover { 2 } else { 0 }
    } else if bank {
        3
    } else {
        2
    };
    // thrust, not a wing, carries the weight: a wider range of alpha (ROTORCRAFT_ALPHA_RAD)
    let alpha_search_rad =
        if !hover && static_lift_n(world, |ch| trimmed_channels.contains(&ch)) >= weight_n(world) {
            ROTORCRAFT_ALPHA_RAD
        } else {
            WING_ALPHA_RAD
        };
    let mut x0 = vec![3f64.to_radians(), 0.0];
    let mut lower = vec![alpha_search_rad[0], -BETA_LIMIT_RAD];
    let mut upper = vec![alpha_search_rad[1], BETA_LIMIT_RAD];
    if bank {
        x0.push(0.0);
        lower.push(-BANK_LIMIT_RAD);
        upper.push(BANK_LIMIT_RAD);
    }
    for &ch in &trimmed_channels {
        let motor = actuators.role(ch) == ChannelRole::Motor;
        x0.push(if motor { 0.5 } else { 0.0 });
        lower.push(if motor { 0.0 } else { -1.0 });
        upper.push(1.0);
    }
    let (x0, lower, upper) = if tilted_hover {
        // [theta, phi, channels...]
        let mut x = vec![0.0, 0.0];
        let mut lo = vec![-HOVER_ATTITUDE_LIMIT_RAD, -HOVER_ATTITUDE_LIMIT_RAD];
        let mut hi = vec![HOVER_ATTITUDE_LIMIT_RAD, HOVER_ATTITUDE_LIMIT_RAD];
        x.extend_from_slice(&x0[2..]);
        lo.extend_from_slice(&lower[2..]);
        hi.extend_from_slice(&upper[2..]);
        (x, lo, hi)
    } else if hover {
        (x0[2..].to_vec(), lower[2..].to_vec(), upper[2..].to_vec())
    } else {
        (x0, lower, upper)
    };

    let condition = |x: &[f64]| -> (RigidBodyState, ChannelCommands, [f64; 6]) {
        let (alpha, beta, cmds) = if hover {
            (0.0, 0.0, &x[lead..])
        } else {
            (x[0], x[1], &x[lead..])
        };
        let phi_given = bank.then(|| x[2]);
        let mut channels = [0.0; CHANNELS];
        for &(ch, u) in held(vehicle, hover) {
            channels[ch] = u;
        }
        for (k, &ch) in trimmed_channels.iter().enumerate() {
            channels[ch] = cmds[k];
        }
        let (phi, theta, rates) = if tilted_hover {
            (x[1], x[0], Vec3::zeros())
        } else {
            attitude_for(
                v,
                alpha,
                beta,
                req.climb_rad,
                req.turn_rate_rps,
                g,
                phi_given,
            )
        };
        let attitude_ned = quat_from_euler(phi, theta, req.heading_rad);
        let state = RigidBodyState {
            position_e,
            velocity_b: Vec3::new(
                alpha.cos() * beta.cos(),
                beta.sin(),
                alpha.sin() * beta.cos(),
            ) * v,
            attitude: ned_from_e.inverse() * attitude_ned,
            omega_b: rates
                + (ned_from_e.inverse() * attitude_ned)
                    .inverse_transform_vector(&earth.omega_ie_e()),
        };
        (
            state,
            channels,
            [phi, theta, rates.x, rates.y, rates.z, 0.0],
        )
    };
    let residual = |x: &[f64]| -> Vec<f64> {
        let (state, channels, _) = condition(x);
        let d = world.steady_derivative(&state, &channels, true);
        (3..6).chain(10..13).map(|i| d[i]).collect()
    };
    let sol = least_squares(residual, &x0, &lower, &upper, TOLERANCE, 200);
    let (state, channels, att) = condition(&sol.x);
    let (alpha, beta) = if hover {
        (0.0, 0.0)
    } else {
        (sol.x[0], sol.x[1])
    };
    let near = |v: f64, bound: f64| (v - bound).abs() <= 1e-6 * (1.0 + bound.abs());
    let mut at_limits = Vec::new();
    for (k, &v) in sol.x.iter().enumerate() {
        if !(near(v, lower[k]) || near(v, upper[k])) {
            continue;
        }
        at_limits.push(match k {
            0 | 1 if tilted_hover => TrimLimit::Attitude(v),
            0 if !hover => TrimLimit::Alpha(v),
            1 if !hover => TrimLimit::Beta(v),
            2 if bank => TrimLimit::Bank(v),
            _ => TrimLimit::Channel(trimmed_channels[k - lead], v),
        });
    }
    Trim {
        hover,
        channels,
        trimmed_channels,
        held_channels: held(vehicle, hover).iter().map(|&(ch, _)| ch).collect(),
        at_limits,
        alpha_search_rad,
        airspeed_mps: v,
        alpha_rad: alpha,
        beta_rad: beta,
        phi_rad: att[0],
        theta_rad: att[1],
        psi_rad: req.heading_rad,
        rates_rps: Vec3::new(att[2], att[3], att[4]),
        state,
        residual: sol.residual_norm,
        converged: sol.converged,
    }
}

/// The channels a trim solves for: every motor, and in flight the steering surfaces. A
/// channel whose surfaces move a flap stays at zero; so does a stabilator, unless the
/// airframe names it as its pitch-trim surface, and then the channels whose surfaces move
/// only the elevator stay at zero instead (as FLIGHT trims its business jet with the
/// stabilator, Stengel, *Flight Dynamics*, 2004, sec. 3.6).
///
/// The channels the airframe holds for this trim (`[trim] hover_hold` / `cruise_hold`) are
/// not solved for.
pub fn trimmed_channels(vehicle: &crate::airframe::Vehicle, hover: bool) -> Vec<usize> {
    let actuators = &vehicle.actuators;
    let pitch_trim = vehicle.pitch_trim_channel;
    let mut out = Vec::new();
    for ch in 0..CHANNELS {
        if held(vehicle, hover).iter().any(|&(c, _)| c == ch) {
            continue;
        }
        match actuators.role(ch) {
            ChannelRole::Motor => out.push(ch),
            ChannelRole::Servo if !hover => {
                let on_ch = || actuators.surfaces().iter().filter(move |s| s.channel == ch);
                let steers = on_ch().any(|s| {
                    s.mix[3] == 0.0
                        && s.mix[4] == 0.0
                        && (s.mix[0] != 0.0 || s.mix[1] != 0.0 || s.mix[2] != 0.0)
                });
                if Some(ch) == pitch_trim || (steers && !held_for_pitch_trim(vehicle, ch)) {
                    out.push(ch);
                }
            }
            _ => {}
        }
    }
    out
}

/// The `(channel, command)` pairs the airframe holds in a hover (`hover`) or a flight trim.
pub fn held(vehicle: &crate::airframe::Vehicle, hover: bool) -> &[(usize, f64)] {
    if hover {
        &vehicle.hover_hold
    } else {
        &vehicle.cruise_hold
    }
}

/// True when `ch` is a channel a flight trim holds at zero because the airframe trims pitch
/// with another surface: its surfaces move only the elevator.
pub fn held_for_pitch_trim(vehicle: &crate::airframe::Vehicle, ch: usize) -> bool {
    let mut on_ch = vehicle
        .actuators
        .surfaces()
        .iter()
        .filter(|s| s.channel == ch)
        .peekable();
    vehicle.pitch_trim_channel.is_some_and(|p| p != ch)
        && on_ch.peek().is_some()
        && on_ch.all(|s| s.mix[1] != 0.0 && s.mix[0] == 0.0 && s.mix[2] == 0.0)
}

/// Largest pitch or roll of a tilting vehicle's hover trim, rad.
const HOVER_ATTITUDE_LIMIT_RAD: f64 = 0.3490658503988659; // 20 deg

/// Largest sideslip a flight trim searches, rad.
const BETA_LIMIT_RAD: f64 = 0.3490658503988659; // 20 deg

/// Largest bank a trim without a rudder may use, rad.
const BANK_LIMIT_RAD: f64 = 0.3490658503988659; // 20 deg

/// Whether a flight trim solves for the bank angle: when none of the steering channels it
/// solves for moves a rudder. With a rudder, bank follows from the coordinated-turn
/// constraint and the rudder and sideslip balance side force and yaw (Stevens & Lewis
/// sec. 3.6); without one (a flying wing, PX4's standard VTOL), steady straight flight
/// against an asymmetric moment (the propeller's torque and rolling moment) needs a little
/// bank with its sideslip, so the bank is an unknown instead.
fn free_bank(vehicle: &crate::airframe::Vehicle, trimmed: &[usize]) -> bool {
    !vehicle
        .actuators
        .surfaces()
        .iter()
        .any(|s| s.mix[2] != 0.0 && trimmed.contains(&s.channel))
}

/// Bank, pitch and body rates of steady flight (Stevens & Lewis eq. 3.6-3, 3.6-5, 3.6-6);
/// the bank is `phi_given` when the trim solves for it.
fn attitude_for(
    v: f64,
    alpha: f64,
    beta: f64,
    gamma: f64,
    psi_dot: f64,
    g: f64,
    phi_given: Option<f64>,
) -> (f64, f64, Vec3) {
    if v <= 0.0 {
        return (0.0, 0.0, Vec3::zeros());
    }
    // coordinated turn: bank angle
    let gg = psi_dot * v / g;
    let phi = if let Some(phi) = phi_given {
        phi
    } else if gg == 0.0 {
        0.0
    } else {
        let (ta, sb, cb) = (alpha.tan(), beta.sin(), beta.cos());
        let a = 1.0 - gg * ta * sb;
        let b = gamma.sin() / cb;
        let c = 1.0 + gg * gg * cb * cb;
        let num = gg * cb / alpha.cos()
            * ((a - b * b) + b * ta * (c * (1.0 - b * b) + gg * gg * sb * sb).sqrt());
        let den = a * a - b * b * (1.0 + c * ta * ta);
        (num / den).atan()
    };
    // rate of climb: pitch attitude
    let a = alpha.cos() * beta.cos();
    let b = phi.sin() * beta.sin() + phi.cos() * alpha.sin() * beta.cos();
    let sg = gamma.sin();
    let theta = ((a * b + sg * (a * a - sg * sg + b * b).sqrt()) / (a * a - sg * sg)).atan();
    let rates = Vec3::new(
        -theta.sin(),
        phi.sin() * theta.cos(),
        phi.cos() * theta.cos(),
    ) * psi_dot;
    (phi, theta, rates)
}

/// A scenario file that starts in the trimmed condition and holds the trimmed commands.
pub fn scenario_toml(
    t: &Trim,
    airframe: &str,
    home: &Geodetic,
    alt_m: f64,
    duration_s: f64,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Written by `sixdof trim`: steady flight, residual {:.2e}",
        t.residual
    );
    let _ = writeln!(s, "airframe = \"{airframe}\"");
    let _ = writeln!(s, "duration_s = {duration_s:?}");
    let _ = writeln!(s, "output_rate_hz = 50.0\n\n[initial]");
    let _ = writeln!(s, "lat_deg = {:?}", home.lat_rad.to_degrees());
    let _ = writeln!(s, "lon_deg = {:?}", home.lon_rad.to_degrees());
    let _ = writeln!(s, "alt_m = {alt_m:?}");
    let _ = writeln!(s, "home_alt_m = {:?}", home.alt_m);
    if !t.hover {
        let _ = writeln!(s, "airspeed_mps = {:?}", t.airspeed_mps);
        let _ = writeln!(s, "alpha_deg = {:?}", t.alpha_rad.to_degrees());
        let _ = writeln!(s, "beta_deg = {:?}", t.beta_rad.to_degrees());
    }
    let _ = writeln!(
        s,
        "euler_deg = [{:?}, {:?}, {:?}]",
        t.phi_rad.to_degrees(),
        t.theta_rad.to_degrees(),
        t.psi_rad.to_degrees()
    );
    let _ = writeln!(
        s,
        "rates_dps = [{:?}, {:?}, {:?}]",
        t.rates_rps.x.to_degrees(),
        t.rates_rps.y.to_degrees(),
        t.rates_rps.z.to_degrees()
    );
    for &ch in t.trimmed_channels.iter().chain(&t.held_channels) {
        let _ = writeln!(
            s,
            "\n[[controls]]\nchannel = {ch}\nkind = \"constant\"\nvalue = {:?}",
            t.channels[ch]
        );
    }
    s
}

/// PX4's default SITL home (Zurich): 47.397742 N, 8.545594 E, 488 m.
pub const PX4_HOME: (f64, f64, f64) = (47.397742, 8.545594, 488.0);

/// A world for trimming `airframe` (built-in name or path) at `alt_m` above the ellipsoid
/// over PX4's default home, flat Earth, still air.
pub fn world_for(airframe: &str, alt_m: f64) -> Result<World, crate::config::ConfigError> {
    world_over(airframe, alt_m, PX4_HOME.2)
}

/// As [`world_for`], with the home (and so the ground) at `home_alt_m`.
pub fn world_over(
    airframe: &str,
    alt_m: f64,
    home_alt_m: f64,
) -> Result<World, crate::config::ConfigError> {
    world_with_gravity(airframe, alt_m, home_alt_m, FlatGravity::Normal)
}

/// As [`world_over`], with the flat Earth's gravity model (`Constant`: g0 everywhere, as
/// Stengel's FLIGHT).
pub fn world_with_gravity(
    airframe: &str,
    alt_m: f64,
    home_alt_m: f64,
    gravity: FlatGravity,
) -> Result<World, crate::config::ConfigError> {
    let mut initial =
        super::scenario::InitialCondition::on_ground_at(PX4_HOME.0, PX4_HOME.1, alt_m);
    initial.on_ground = false;
    initial.home_alt_m = Some(home_alt_m);
    // the airframe is the command's argument: an error there is the command line's (a
    // file's own errors name the file, line and key)
    let on_command_line = |e: &crate::config::ValidationError| crate::config::ConfigError {
        file: "<command line>".into(),
        line: 0,
        column: 0,
        key: match e.key_path.as_str() {
            "airframe" => "AIRFRAME".into(),
            key => key.into(),
        },
        message: e.message.clone(),
    };
    let scenario = super::WorldBuilder::new(airframe, initial)
        .environment(super::scenario::EnvironmentConfig {
            earth: crate::earth::EarthConfig::Flat { gravity },
            ..Default::default()
        })
        .scenario_located("<command line>", &on_command_line)?;
    Ok(scenario.world())
}

/// Why a trim found no steady flight, in words: what ran out, and whose limit that is. A
/// channel at the end of its range is the vehicle's own limit (its envelope: thrust or
/// control power); alpha, beta, the bank or a hover attitude at a bound is the solver's
/// search range, said with the range, and on its own means no steady flight inside it.
pub fn failure_text(vehicle: &crate::airframe::Vehicle, t: &Trim) -> String {
    let rotorcraft = t.alpha_search_rad == ROTORCRAFT_ALPHA_RAD;
    // "alpha at -15 deg, the bound of trim's search (a fixed wing's range, -15..+25 deg)"
    let bound = |what: &str, v: f64, [lo, hi]: [f64; 2], whose: &str| {
        format!(
            "{what} at {:+.0} deg, the bound of trim's search ({whose}{:+.0}..{:+.0} deg)",
            v.to_degrees(),
            lo.to_degrees(),
            hi.to_degrees()
        )
    };
    let mut vehicle_limits = Vec::new();
    let mut search_bounds = Vec::new();
    // what running out of alpha says about the vehicle
    let mut hint = "";
    for l in &t.at_limits {
        search_bounds.push(match *l {
            TrimLimit::Channel(ch, u) => {
                vehicle_limits.push(format!(
                    "channel {ch} ({}) at {u:+.0}",
                    vehicle.channel_label(ch)
                ));
                continue;
            }
            TrimLimit::Alpha(a) => {
                hint = match (rotorcraft, a > 0.0) {
                    (true, _) => "; its thrust would have to tilt further still",
                    (false, true) => "; a wing that needs more alpha than that is below its stall speed",
                    (false, false) => "; a wing that needs less alpha than that is beyond its top speed or in too steep a dive",
                };
                let whose = if rotorcraft {
                    "a rotorcraft's range, "
                } else {
                    "a fixed wing's range, "
                };
                bound("alpha", a, t.alpha_search_rad, whose)
            }
            TrimLimit::Beta(b) => bound("beta", b, [-BETA_LIMIT_RAD, BETA_LIMIT_RAD], ""),
            TrimLimit::Attitude(a) => bound(
                "hover attitude",
                a,
                [-HOVER_ATTITUDE_LIMIT_RAD, HOVER_ATTITUDE_LIMIT_RAD],
                "",
            ),
            TrimLimit::Bank(p) => bound(
                "bank",
                p,
                [-BANK_LIMIT_RAD, BANK_LIMIT_RAD],
                "no rudder to balance the yaw; ",
            ),
        });
    }
    let mut parts = Vec::new();
    if !vehicle_limits.is_empty() {
        parts.push(format!(
            "{} (the vehicle's own limits): the condition is outside its envelope, above its \
             ceiling, below its stall speed or beyond its thrust or control power",
            vehicle_limits.join(", ")
        ));
    }
    if !search_bounds.is_empty() {
        let alone = if vehicle_limits.is_empty() {
            format!(
                ": no control is at its limit, so what ran out is the solver's search range, \
                 not the vehicle: no steady flight exists inside that range{hint}"
            )
        } else {
            String::new()
        };
        parts.push(format!("{}{alone}", search_bounds.join(", ")));
    }
    if parts.is_empty() {
        format!(
            "the residual accelerations stayed at {:.3e} (the solver found no exact balance)",
            t.residual
        )
    } else {
        parts.join("; ")
    }
}
