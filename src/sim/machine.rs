//! Machine-readable output of `sixdof trim --json` and `sixdof linearize`: JSON documents
//! and CSV matrices, every field named with its unit.
//!
//! May use: the rest of [`crate::sim`] (the trim, the linear model, the modes, the world);
//! nothing above the simulation.

use super::linearize::{Linear, Root, STATE_NAMES, STATE_UNITS};
use super::modes::{Modes, Oscillation};
use super::trim::{Trim, TrimLimit, TrimRequest, held_for_pitch_trim};
use super::world::{CHANNELS, World};
use serde_json::{Value, json};

/// `x` rounded to 5 significant digits (the precision the modes are printed to).
pub fn sig5(x: f64) -> f64 {
    if x.is_finite() && x != 0.0 {
        format!("{x:.4e}").parse().unwrap_or(x)
    } else {
        x
    }
}

/// The trim as JSON: the flight condition asked for, what was found (airspeed, alpha,
/// beta, Euler angles, rates, every trimmed or held channel with its label), the simulation
/// parameters in force, the residual, convergence and the unknowns at a limit, and the modes
/// of a converged flight trim.
pub fn trim_json(world: &World, req: &TrimRequest, alt_m: f64, t: &Trim) -> Value {
    let vehicle = world.vehicle();
    let channel = |ch: usize, role: &str| {
        json!({
            "channel": ch,
            "label": vehicle.channel_label(ch),
            "command": t.channels[ch],
            "role": role,
        })
    };
    let mut channels: Vec<Value> = t
        .trimmed_channels
        .iter()
        .map(|&ch| channel(ch, "trimmed"))
        .collect();
    if !t.hover {
        channels.extend(
            (0..CHANNELS)
                .filter(|&ch| held_for_pitch_trim(vehicle, ch))
                .map(|ch| channel(ch, "held for the pitch trim")),
        );
    }
    let at_limits: Vec<Value> = t
        .at_limits
        .iter()
        .map(|l| match *l {
            TrimLimit::Alpha(a) => json!({"unknown": "alpha", "value_deg": a.to_degrees()}),
            TrimLimit::Beta(b) => json!({"unknown": "beta", "value_deg": b.to_degrees()}),
            TrimLimit::Bank(p) => json!({"unknown": "phi", "value_deg": p.to_degrees()}),
            TrimLimit::Attitude(a) => json!({"unknown": "attitude", "value_deg": a.to_degrees()}),
            TrimLimit::Channel(ch, u) => json!({
                "unknown": "channel",
                "channel": ch,
                "label": vehicle.channel_label(ch),
                "command": u,
            }),
        })
        .collect();
    let modes = (!t.hover && t.converged).then(|| modes_json(&super::modes::modes(world, t)));
    // the simulation parameters the trim was solved with (the last value of each)
    let params: serde_json::Map<String, Value> = world
        .param_changes()
        .iter()
        .map(|c| (c.param.name().to_string(), json!(c.value)))
        .collect();
    json!({
        "airframe": vehicle.name,
        "params": params,
        "kind": if t.hover { "hover" } else { "flight" },
        "altitude_m": alt_m,
        "climb_deg": req.climb_rad.to_degrees(),
        "turn_rate_dps": req.turn_rate_rps.to_degrees(),
        "airspeed_mps": t.airspeed_mps,
        "alpha_deg": t.alpha_rad.to_degrees(),
        "beta_deg": t.beta_rad.to_degrees(),
        "euler_deg": {
            "phi": t.phi_rad.to_degrees(),
            "theta": t.theta_rad.to_degrees(),
            "psi": t.psi_rad.to_degrees(),
        },
        "rates_rps": {"p": t.rates_rps.x, "q": t.rates_rps.y, "r": t.rates_rps.z},
        "channels": channels,
        "residual": t.residual,
        "converged": t.converged,
        "at_limits": at_limits,
        "modes": modes,
    })
}

fn oscillation_json(o: Option<Oscillation>) -> Value {
    match o {
        Some(o) => json!({
            "omega_n_rps": sig5(o.omega_n_rps),
            "zeta": sig5(o.zeta),
            "period_s": sig5(o.period_s()),
        }),
        None => Value::Null,
    }
}

/// The classic modes as [`super::modes`] finds them (the printed ones).
pub fn modes_json(m: &Modes) -> Value {
    json!({
        "short_period": oscillation_json(m.short_period),
        "phugoid": oscillation_json(m.phugoid),
        "dutch_roll": oscillation_json(m.dutch_roll),
        "roll_subsidence_per_s": m.roll.map(sig5),
        "spiral_per_s": m.spiral.map(sig5),
    })
}

fn root_json(r: &Root) -> Value {
    json!({
        "mode": r.kind.name(),
        "real": sig5(r.eigenvalue.re),
        "imag": sig5(r.eigenvalue.im),
        "omega_n_rps": sig5(r.omega_n_rps()),
        "zeta": sig5(r.zeta()),
        "period_s": r.period_s().map(sig5),
        "time_constant_s": r.time_constant_s().map(sig5),
    })
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The linear model as JSON: state and control names, A and B (rows are the derivatives of
/// the states, in order), the trim, and every eigenvalue of A with its mode.
pub fn linear_json(trim: Value, world: &World, lin: &Linear, roots: &[Root]) -> Value {
    let vehicle = world.vehicle();
    let states: Vec<Value> = STATE_NAMES
        .iter()
        .zip(STATE_UNITS)
        .map(|(n, u)| json!({"name": n, "unit": u}))
        .collect();
    let controls: Vec<Value> = lin
        .channels
        .iter()
        .map(|&ch| json!({"channel": ch, "label": vehicle.channel_label(ch), "unit": "normalised command"}))
        .collect();
    json!({
        "airframe": vehicle.name,
        "states": states,
        "controls": controls,
        "a": rows(&lin.a),
        "b": rows(&lin.b),
        "trim": trim,
        "modes": roots.iter().map(root_json).collect::<Vec<_>>(),
    })
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A matrix as CSV: a header row of the column names after a `state` column, then one row
/// per state derivative, named by its state.
pub fn matrix_csv(m: &nalgebra::DMatrix<f64>, columns: &[String]) -> String {
    let mut s = String::from("state");
    for c in columns {
        s.push(',');
        s.push_str(&field(c));
    }
    s.push('\n');
    for (i, name) in STATE_NAMES.iter().enumerate() {
        s.push_str(name);
        for j in 0..m.ncols() {
            s.push_str(&format!(",{:e}", m[(i, j)]));
        }
        s.push('\n');
    }
    s
}

/// Column names of B: `ch<N> <label>`.
pub fn control_names(world: &World, lin: &Linear) -> Vec<String> {
    lin.channels
        .iter()
        .map(|&ch| format!("ch{ch} {}", world.vehicle().channel_label(ch)))
        .collect()
}

/// The text `sixdof trim` prints: the condition, the parameters in force (`params`), the
/// attitude and rates, each trimmed and held channel, the residual and, for a converged
/// flight trim, the decoupled modes.
pub fn trim_text(
    world: &World,
    altitude: f64,
    t: &Trim,
    params: &std::collections::BTreeMap<&str, f64>,
) -> String {
    use std::fmt::Write;
    let vehicle = world.vehicle();
    let mut r = String::new();
    let _ = writeln!(
        r,
        "{} trim of {} at {altitude} m:",
        if t.hover { "hover" } else { "flight" },
        vehicle.name
    );
    for (name, value) in params {
        let _ = writeln!(r, "  with {name} = {value}");
    }
    if !t.hover {
        let _ = writeln!(
            r,
            "  airspeed {:.3} m/s  alpha {:.4} deg  beta {:.4} deg",
            t.airspeed_mps,
            t.alpha_rad.to_degrees(),
            t.beta_rad.to_degrees()
        );
    }
    let _ = writeln!(
        r,
        "  attitude phi {:.4} theta {:.4} psi {:.4} deg; rates p {:.5} q {:.5} r {:.5} rad/s",
        t.phi_rad.to_degrees(),
        t.theta_rad.to_degrees(),
        t.psi_rad.to_degrees(),
        t.rates_rps.x,
        t.rates_rps.y,
        t.rates_rps.z
    );
    for &ch in &t.trimmed_channels {
        let at_limit = t
            .at_limits
            .iter()
            .any(|l| matches!(l, TrimLimit::Channel(c, _) if *c == ch));
        let _ = writeln!(
            r,
            "  channel {ch:2} ({}): {:+.6}{}",
            vehicle.channel_label(ch),
            t.channels[ch],
            if at_limit { " (AT ITS LIMIT)" } else { "" }
        );
    }
    for ch in (0..CHANNELS).filter(|&ch| world.channel_dead(ch)) {
        let _ = writeln!(
            r,
            "  channel {ch:2} ({}): failed (SIM_ENGINE_FAIL), not trimmed",
            vehicle.channel_label(ch)
        );
    }
    for &ch in &t.held_channels {
        let _ = writeln!(
            r,
            "  channel {ch:2} ({}): {:+.6} (held by the airframe's [trim] {})",
            vehicle.channel_label(ch),
            t.channels[ch],
            if t.hover { "hover_hold" } else { "cruise_hold" }
        );
    }
    if !t.hover {
        for ch in (0..CHANNELS).filter(|&ch| held_for_pitch_trim(vehicle, ch)) {
            let _ = writeln!(
                r,
                "  channel {ch:2} ({}): {:+.6} (held: pitch trims with channel {})",
                vehicle.channel_label(ch),
                t.channels[ch],
                vehicle.pitch_trim_channel.unwrap_or(ch)
            );
        }
    }
    let _ = writeln!(
        r,
        "  residual {:.3e} ({})",
        t.residual,
        if t.converged {
            "converged"
        } else {
            "NOT converged"
        }
    );
    if !t.hover && t.converged {
        let m = super::modes::modes(world, t);
        let mut osc = |name: &str, o: Option<Oscillation>| {
            let _ = match o {
                Some(o) => writeln!(
                    r,
                    "  {name}: omega_n {:.3} rad/s, zeta {:.3}, period {:.2} s",
                    o.omega_n_rps,
                    o.zeta,
                    o.period_s()
                ),
                None => writeln!(r, "  {name}: not oscillatory"),
            };
        };
        osc("short period", m.short_period);
        osc("phugoid", m.phugoid);
        osc("dutch roll", m.dutch_roll);
        if let (Some(ro), Some(sp)) = (m.roll, m.spiral) {
            let _ = writeln!(r, "  roll subsidence {ro:.3} 1/s, spiral {sp:.4} 1/s");
        }
    }
    r
}
