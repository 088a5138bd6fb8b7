//! Actuators (src/actuators.rs): the servo's rate limit and lag measured against the
//! configured values, the command mapping (reversal, scale, offset, limits), the mixes of
//! elevons and V-tails into the aerodynamic deflections (sign conventions of
//! `sixdof::aero::Deflections`), and the sanitiser: NaN/inf never reaches the physics.

use serde::Deserialize;
use sixdof::actuators::{Actuators, ChannelRole, SurfaceConfig};
use sixdof::sim::CHANNELS;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    surfaces: Vec<SurfaceConfig>,
}

fn build(text: &str, motor_channels: &[usize]) -> Result<Actuators, String> {
    let f: File = sixdof::config::from_str("test.toml", text).map_err(|e| e.to_string())?;
    Actuators::new(&f.surfaces, motor_channels)
        .map_err(|e| format!("{}: {}", e.key_path, e.message))
}

/// One surface on channel 0 with the given extra keys.
fn single(keys: &str) -> Actuators {
    build(
        &format!(
            r#"
            [[surfaces]]
            name = "s"
            channel = 0
            mix = {{ elevator = 1.0 }}
            {keys}
            "#
        ),
        &[],
    )
    .unwrap()
}

fn channels(values: &[(usize, f64)]) -> [f64; CHANNELS] {
    let mut c = [0.0; CHANNELS];
    for &(i, v) in values {
        c[i] = v;
    }
    c
}

/// Hold a command for `steps` steps of `dt`, recording the elevator deflection after each.
fn run(act: &mut Actuators, cmd: &[f64; CHANNELS], dt: f64, steps: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        act.command(cmd, true, k as f64 * dt);
        act.advance(dt);
        out.push(act.deflections().elevator_rad);
    }
    out
}

/// A step from 0 to +1 (30 deg) with rate_limit_dps = 120 and no lag is a ramp: the slope
/// measured between 10 % and 90 % of the step equals 120 deg/s. Bound: within 1 %; the
/// ramp adds exactly R dt per step, so the slope is 120 deg/s to rounding and 1e-6 of it
/// is asserted too; it arrives at 30 deg after 0.25 s and stays.
#[test]
fn measured_rate_limit_equals_the_configured_one() {
    let mut act = single("max_deflection_deg = 30.0\nrate_limit_dps = 120.0");
    let dt = 0.001;
    let d = run(&mut act, &channels(&[(0, 1.0)]), dt, 400);
    let full = 30f64.to_radians();
    let i10 = d.iter().position(|&x| x >= 0.1 * full).unwrap();
    let i90 = d.iter().position(|&x| x >= 0.9 * full).unwrap();
    let slope_dps = (d[i90] - d[i10]).to_degrees() / ((i90 - i10) as f64 * dt);
    assert!((slope_dps - 120.0).abs() < 0.01 * 120.0, "{slope_dps}");
    assert!((slope_dps - 120.0).abs() < 1e-6 * 120.0, "{slope_dps}");
    // After 250 steps of 0.12 deg: at the target (to rounding), and held there.
    assert!((d[249] - full).abs() < 1e-12, "{}", d[249].to_degrees());
    assert_eq!(d[399], full);
}

/// A step to 20 deg with time_constant_s = 0.05 and no rate limit: the time at which the
/// deflection passes 1 - 1/e of the step (linear interpolation between 1 ms samples) is the
/// configured 0.05 s. Bound: within 2 %. The discretisation is exact at the samples, so the
/// only error is the interpolation of a curve sampled at tau/50 (~1e-4 relative): 1e-3 is
/// asserted too.
#[test]
fn measured_lag_time_constant_equals_the_configured_one() {
    let mut act = single("max_deflection_deg = 20.0\ntime_constant_s = 0.05");
    let dt = 0.001;
    let d = run(&mut act, &channels(&[(0, 1.0)]), dt, 300);
    let level = (1.0 - (-1.0f64).exp()) * 20f64.to_radians();
    // d[k] is the deflection at t = (k + 1) dt.
    let k = d.iter().position(|&x| x >= level).unwrap();
    let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
    let (d0, d1) = if k == 0 {
        (0.0, d[0])
    } else {
        (d[k - 1], d[k])
    };
    let t = t0 + (level - d0) / (d1 - d0) * (t1 - t0);
    assert!((t - 0.05).abs() < 0.02 * 0.05, "{t}");
    assert!((t - 0.05).abs() < 1e-3 * 0.05, "{t}");
}

/// With both a lag and a rate limit the deflection never moves faster than the limit, and
/// still settles on the target.
#[test]
fn rate_limit_bounds_a_lagged_response() {
    let mut act =
        single("max_deflection_deg = 20.0\ntime_constant_s = 0.02\nrate_limit_dps = 60.0");
    let dt = 0.001;
    let d = run(&mut act, &channels(&[(0, 1.0)]), dt, 2000);
    let max_step = 60f64.to_radians() * dt;
    let mut previous = 0.0;
    for x in &d {
        // Rounding of one addition: 1e-12 rad.
        assert!(x - previous <= max_step + 1e-12);
        previous = *x;
    }
    assert!((d[1999] - 20f64.to_radians()).abs() < 1e-9);
}

/// Reversal, scale and offset: u' = clamp(-u * 0.5 + 0.1, -1, 1). Command 0.4 gives
/// u' = -0.1 -> -0.1 * 25 deg (min defaults to -max); command -1 gives u' = 0.6 -> 15 deg.
#[test]
fn reversal_scale_and_offset_map_the_command() {
    let mut act = single("max_deflection_deg = 25.0\nreversed = true\nscale = 0.5\noffset = 0.1");
    for (u, expected_deg) in [(0.4, -2.5), (-1.0, 15.0), (0.2, 0.0)] {
        act.command(&channels(&[(0, u)]), true, 0.0);
        act.settle();
        let got = act.deflections().elevator_rad.to_degrees();
        // Rounding of a few operations on numbers ~25: 1e-12 deg.
        assert!((got - expected_deg).abs() < 1e-12, "u {u}: {got}");
    }
}

/// Unequal travel (differential ailerons): +1 -> max_deflection_deg, -1 ->
/// min_deflection_deg, half commands halfway on each side.
#[test]
fn unequal_travel_maps_each_side_to_its_limit() {
    let mut act = single("max_deflection_deg = 15.0\nmin_deflection_deg = -25.0");
    for (u, expected_deg) in [(1.0, 15.0), (-1.0, -25.0), (0.5, 7.5), (-0.5, -12.5)] {
        act.command(&channels(&[(0, u)]), true, 0.0);
        act.settle();
        let got = act.deflections().elevator_rad.to_degrees();
        assert!((got - expected_deg).abs() < 1e-12, "u {u}: {got}");
    }
}

fn pair(left_mix: &str, right_mix: &str) -> Actuators {
    build(
        &format!(
            r#"
            [[surfaces]]
            name = "left"
            channel = 0
            max_deflection_deg = 20.0
            mix = {left_mix}

            [[surfaces]]
            name = "right"
            channel = 1
            max_deflection_deg = 20.0
            mix = {right_mix}
            "#
        ),
        &[2, 3],
    )
    .unwrap()
}

/// Elevons (both trailing edge down for +): together they are elevator
/// (d_l + d_r) / 2; opposite, right down and left up, they are positive aileron
/// (d_r - d_l) / 2 (right aileron trailing edge down, rolls left).
#[test]
fn elevon_mix_gives_elevator_and_aileron() {
    let mut act = pair(
        "{ elevator = 0.5, aileron = -0.5 }",
        "{ elevator = 0.5, aileron = 0.5 }",
    );
    let ten = 10f64.to_radians();
    act.command(&channels(&[(0, 0.5), (1, 0.5)]), true, 0.0);
    act.settle();
    let d = act.deflections();
    assert!(
        (d.elevator_rad - ten).abs() < 1e-15 && d.aileron_rad.abs() < 1e-15,
        "{d:?}"
    );
    act.command(&channels(&[(0, -0.5), (1, 0.5)]), true, 0.0);
    act.settle();
    let d = act.deflections();
    assert!(
        (d.aileron_rad - ten).abs() < 1e-15 && d.elevator_rad.abs() < 1e-15,
        "{d:?}"
    );
    assert_eq!((d.rudder_rad, d.flap_rad), (0.0, 0.0));
}

/// V-tail ruddervators (trailing edge down for +): together elevator; left down and right up
/// push the tail right, nose left: positive rudder (trailing edge left convention).
#[test]
fn v_tail_mix_gives_elevator_and_rudder() {
    let mut act = pair(
        "{ elevator = 0.5, rudder = 0.5 }",
        "{ elevator = 0.5, rudder = -0.5 }",
    );
    let ten = 10f64.to_radians();
    act.command(&channels(&[(0, -0.5), (1, -0.5)]), true, 0.0);
    act.settle();
    let d = act.deflections();
    assert!(
        (d.elevator_rad + ten).abs() < 1e-15 && d.rudder_rad.abs() < 1e-15,
        "{d:?}"
    );
    act.command(&channels(&[(0, 0.5), (1, -0.5)]), true, 0.0);
    act.settle();
    let d = act.deflections();
    assert!(
        (d.rudder_rad - ten).abs() < 1e-15 && d.elevator_rad.abs() < 1e-15,
        "{d:?}"
    );
    assert_eq!((d.aileron_rad, d.flap_rad), (0.0, 0.0));
}

/// NaN, +inf and -inf on a servo and a motor channel: the last good values are held (the
/// deflection does not move, the motor command stays 0.6), and each is counted.
#[test]
fn nan_and_inf_commands_are_held_and_counted() {
    let mut act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    let good = channels(&[(0, 0.3), (2, 0.6)]);
    act.command(&good, true, 0.0);
    act.settle();
    let before = act.deflections();
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        act.command(
            &channels(&[(0, bad), (2, bad)]),
            true,
            0.001 * (k + 1) as f64,
        );
        act.advance(0.001);
        assert_eq!(act.deflections(), before, "{bad}");
        assert_eq!(act.motor_command(2), 0.6, "{bad}");
    }
    assert_eq!(act.non_finite_count(0), 3);
    assert_eq!(act.non_finite_count(2), 3);
    assert_eq!(act.non_finite_count(1), 0);
    assert_eq!(act.rejected_total(), 6);
}

/// A NaN before any good value holds the initial 0: centred surface, stopped motor.
#[test]
fn nan_before_any_good_value_holds_zero() {
    let mut act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    act.command(&channels(&[(0, f64::NAN), (2, f64::NAN)]), true, 0.0);
    act.settle();
    assert_eq!(act.deflections().elevator_rad, 0.0);
    assert_eq!(act.motor_command(2), 0.0);
}

/// Out of range: a servo at 1.7 is clamped to +1 (full deflection), a motor at -0.2 to 0
/// and at 3 to 1, each counted; 1 + 1e-9 (float rounding of full scale) is clamped but not
/// counted.
#[test]
fn out_of_range_commands_are_clamped_and_counted() {
    let mut act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    act.command(&channels(&[(0, 1.7), (2, -0.2), (3, 3.0)]), true, 0.0);
    act.settle();
    assert!((act.deflections().elevator_rad - 20f64.to_radians()).abs() < 1e-15);
    assert_eq!(act.motor_command(2), 0.0);
    assert_eq!(act.motor_command(3), 1.0);
    assert_eq!(
        (
            act.out_of_range_count(0),
            act.out_of_range_count(2),
            act.out_of_range_count(3)
        ),
        (1, 1, 1)
    );
    act.command(&channels(&[(0, 1.0 + 1e-9), (3, 1.0 + 1e-9)]), true, 0.0);
    assert_eq!(act.motor_command(3), 1.0);
    assert_eq!(act.rejected_total(), 3);
}

/// Disarmed: motors stopped and surfaces centred whatever the channels say (even with an
/// offset configured), and nothing is counted since nothing is read.
#[test]
fn disarmed_means_motors_stopped_and_surfaces_centred() {
    let mut act = build(
        r#"
        [[surfaces]]
        name = "elevator"
        channel = 0
        max_deflection_deg = 20.0
        offset = 0.2
        rate_limit_dps = 1000.0
        mix = { elevator = 1.0 }
        "#,
        &[2],
    )
    .unwrap();
    act.command(&channels(&[(0, 0.8), (2, 0.9)]), true, 0.0);
    act.settle();
    assert!(act.deflections().elevator_rad > 0.0);
    for k in 0..100 {
        act.command(
            &channels(&[(0, 0.8), (2, f64::NAN)]),
            false,
            0.001 * k as f64,
        );
        act.advance(0.001);
    }
    assert!(!act.armed());
    assert_eq!(act.motor_command(2), 0.0);
    assert_eq!(act.deflections().elevator_rad, 0.0);
    assert_eq!(act.rejected_total(), 0);
}

/// A stream of garbage (NaN, inf, huge, tiny, in range) never yields a non-finite or
/// out-of-limit deflection or motor command: NaN/inf never reaches the physics (the
/// sanitiser of src/channels.rs and the limits of src/actuators.rs).
#[test]
fn garbage_commands_never_reach_the_physics() {
    let mut act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    let garbage = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        f64::MIN_POSITIVE,
        -0.0,
        0.5,
        -0.7,
        2.0,
    ];
    let limit = 20f64.to_radians();
    for k in 0..1000 {
        let mut c = [0.0; CHANNELS];
        for (i, v) in c.iter_mut().enumerate() {
            *v = garbage[(k * 7 + i * 3) % garbage.len()];
        }
        act.command(&c, k % 50 != 0, k as f64 * 0.001);
        act.advance(0.001);
        for &d in act.surface_deflections_rad() {
            assert!(d.is_finite() && d.abs() <= limit, "step {k}: {d}");
        }
        for ch in [2, 3] {
            let m = act.motor_command(ch);
            assert!(m.is_finite() && (0.0..=1.0).contains(&m), "step {k}: {m}");
        }
        let d = act.deflections();
        assert!(d.elevator_rad.is_finite() && d.aileron_rad.is_finite());
    }
    assert!(act.rejected_total() > 0);
}

/// NaN on two channels at 1 kHz for 2 s of simulated time: at most one warning per channel
/// per second, so 2 per channel (at t = 0 and t = 1 s), 4 in all, for 4000 rejections.
#[test]
fn warnings_are_rate_limited_to_one_per_channel_per_second() {
    let mut act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    let bad = channels(&[(0, f64::NAN), (2, f64::NAN)]);
    for k in 0..2000 {
        act.command(&bad, true, k as f64 / 1000.0);
    }
    assert_eq!(act.rejected_total(), 4000);
    assert_eq!(act.warnings_logged(), 4);
}

/// A non-finite or non-positive step leaves the deflections alone.
#[test]
fn bad_step_changes_nothing() {
    let mut act = single("max_deflection_deg = 20.0\ntime_constant_s = 0.05");
    act.command(&channels(&[(0, 1.0)]), true, 0.0);
    for dt in [f64::NAN, 0.0, -1.0, f64::INFINITY] {
        act.advance(dt);
        assert_eq!(act.deflections().elevator_rad, 0.0, "dt {dt}");
    }
}

/// Channel roles: motors from the propulsors, servos from the surfaces, the rest unused.
#[test]
fn channel_roles_follow_the_configuration() {
    let act = pair("{ elevator = 1.0 }", "{ aileron = 1.0 }");
    assert_eq!(act.role(0), ChannelRole::Servo);
    assert_eq!(act.role(2), ChannelRole::Motor);
    assert_eq!(act.role(5), ChannelRole::Unused);
    assert_eq!(act.role(99), ChannelRole::Unused);
    assert_eq!(act.motor_command(99), 0.0);
}

/// Semantic errors name the key: a channel shared by a motor and a surface, a surface
/// that drives nothing, a channel beyond 15, a zero rate limit, a positive minimum.
#[test]
fn validation_errors_name_the_key() {
    let with = |keys: &str, motors: &[usize]| {
        build(
            &format!(
                r#"
                [[surfaces]]
                name = "ok"
                channel = 5
                max_deflection_deg = 20.0
                mix = {{ flap = 1.0 }}

                [[surfaces]]
                name = "s"
                max_deflection_deg = 20.0
                {keys}
                "#
            ),
            motors,
        )
    };
    assert!(with("channel = 0\nmix = { rudder = 1.0 }", &[1]).is_ok());
    let cases: [(&str, &[usize], &str); 5] = [
        (
            "channel = 1\nmix = { rudder = 1.0 }",
            &[1],
            "surfaces[1].channel",
        ),
        (
            "channel = 0\nmix = { rudder = 0.0 }",
            &[],
            "surfaces[1].mix",
        ),
        (
            "channel = 16\nmix = { rudder = 1.0 }",
            &[],
            "surfaces[1].channel",
        ),
        (
            "channel = 0\nmix = { rudder = 1.0 }\nrate_limit_dps = 0.0",
            &[],
            "surfaces[1].rate_limit_dps",
        ),
        (
            "channel = 0\nmix = { rudder = 1.0 }\nmin_deflection_deg = 5.0",
            &[],
            "surfaces[1].min_deflection_deg",
        ),
    ];
    for (keys, motors, key) in cases {
        let err = with(keys, motors).unwrap_err();
        assert!(err.starts_with(&format!("{key}:")), "{keys}: {err}");
    }
}

/// Unknown keys, in the surface or its mix, are rejected with their line.
#[test]
fn unknown_keys_are_rejected_with_their_line() {
    let err = build(
        "[[surfaces]]\nname = \"s\"\nchannel = 0\nmax_deflection_deg = 20.0\nmix = { elevatr = 1.0 }\n",
        &[],
    )
    .unwrap_err();
    assert!(err.starts_with("test.toml:5:"), "{err}");
    assert!(err.contains("elevatr"), "{err}");
}

/// The TOML example in the module documentation of src/actuators.rs is a valid file.
#[test]
fn documented_example_parses() {
    let source = include_str!("../src/actuators.rs");
    let toml: String = source
        .lines()
        .skip_while(|l| l.trim() != "//! ```toml")
        .skip(1)
        .take_while(|l| l.trim() != "//! ```")
        .map(|l| l.trim_start_matches("//!").trim_start_matches(' '))
        .collect::<Vec<_>>()
        .join("\n");
    let act = build(&toml, &[]).unwrap();
    assert_eq!(act.surfaces().len(), 1);
    assert_eq!(act.surfaces()[0].name, "elevon_left");
}

/// Steering and brake channels go through the sanitiser like every other: a steering-only
/// channel (no surface on it) gets the servo range, a brake channel 0..1; armed, a NaN is
/// held at the last good value and a value out of range is clamped and counted; disarmed,
/// both read 0 (the wheel centred, the brake off).
#[test]
fn ground_steering_and_brake_channels_are_sanitised_and_disarm_to_zero() {
    let act = build(
        r#"
        [[surfaces]]
        name = "rudder"
        channel = 2
        max_deflection_deg = 25.0
        mix = { rudder = 1.0 }
        "#,
        &[4],
    )
    .unwrap();
    // the rudder also steers contact 0; channel 5 steers contact 1; channel 7 brakes
    let mut act = act
        .with_ground_channels(&[(0, 2), (1, 5)], &[(2, 7)])
        .unwrap();
    assert_eq!(act.role(5), ChannelRole::Servo);
    assert_eq!(act.role(7), ChannelRole::Brake);
    act.command(&channels(&[(5, 0.4), (7, 0.8)]), true, 0.0);
    assert_eq!((act.sanitised()[5], act.sanitised()[7]), (0.4, 0.8));
    act.command(&channels(&[(5, f64::NAN), (7, 1.5)]), true, 0.01);
    assert_eq!(act.sanitised()[5], 0.4, "NaN held");
    assert_eq!(act.sanitised()[7], 1.0, "clamped to the brake's 0..1");
    assert_eq!((act.non_finite_count(5), act.out_of_range_count(7)), (1, 1));
    act.command(&channels(&[(5, 0.4), (7, 0.8)]), false, 0.02);
    assert_eq!(
        (act.sanitised()[5], act.sanitised()[7]),
        (0.0, 0.0),
        "disarmed"
    );
    // a brake on a surface's channel, or steering on a motor's, is refused with its key
    let clash = build(
        "[[surfaces]]\nname = \"e\"\nchannel = 3\nmax_deflection_deg = 20.0\nmix = { elevator = 1.0 }\n",
        &[4],
    )
    .unwrap()
    .with_ground_channels(&[(0, 4)], &[])
    .unwrap_err();
    assert_eq!(clash.key_path, "ground.contacts[0].steering_channel");
    let clash = build(
        "[[surfaces]]\nname = \"e\"\nchannel = 3\nmax_deflection_deg = 20.0\nmix = { elevator = 1.0 }\n",
        &[4],
    )
    .unwrap()
    .with_ground_channels(&[], &[(1, 3)])
    .unwrap_err();
    assert_eq!(clash.key_path, "ground.contacts[1].brake_channel");
}
