//! The VTOLs (airframes/quadplane.toml, PX4's Gazebo standard VTOL; airframes/tiltrotor.toml,
//! PX4's Gazebo tiltrotor) as whole aircraft: their hover and cruise trims hold, a
//! scheduled open-loop transition reaches wing-borne flight, and the parts they brought:
//! the tilt servo (its rate limit, the pose it gives the rotor), the pusher's thrust fade
//! and its speed cap, the trim's held channels.

mod common;

use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, PropulsorState};
use sixdof::sim::trim::{Trim, TrimRequest, check_request, trim, world_over};
use sixdof::sim::{Scenario, World};

fn request(airspeed: Option<f64>) -> TrimRequest {
    TrimRequest::level(airspeed)
}

/// A world trimmed at 100 m over a sea-level home (hover: airspeed 0; cruise: the
/// airframe's cruise speed), started in that condition.
fn trimmed(airframe: &str, airspeed: Option<f64>) -> (World, Trim) {
    let mut world = world_over(airframe, 100.0, 0.0).unwrap_or_else(|e| panic!("{e}"));
    let req = check_request(&world, &request(airspeed)).unwrap_or_else(|e| panic!("{e}"));
    let t = trim(&world, &req);
    assert!(t.converged, "{airframe} trims (residual {:e})", t.residual);
    world.set_initial_state(t.state);
    world.settle_effectors(&t.channels, true);
    (world, t)
}

/// Largest excursions over `steps` steps of the trimmed commands: height (m), airspeed
/// (m/s), and the attitude's angle from the trimmed attitude (deg).
fn hold(world: &mut World, t: &Trim, steps: usize) -> (f64, f64, f64) {
    let h0 = world.aux().geodetic.alt_m;
    let v0 = world.aux().aero.tas_mps;
    let q0 = world.aux().attitude_ned;
    let (mut dh, mut dv, mut da): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..steps {
        world.step(&t.channels, true);
        let a = world.aux();
        dh = dh.max((a.geodetic.alt_m - h0).abs());
        dv = dv.max((a.aero.tas_mps - v0).abs());
        da = da.max(a.attitude_ned.angle_to(&q0).to_degrees());
    }
    assert!(world.stop().is_none(), "no crash or divergence");
    (dh, dv, da)
}

/// Both VTOLs hover at the commands `sixdof trim AIRFRAME --airspeed 0` finds, the pusher
/// held off (quadplane) and the pods at PX4's multicopter command -1 (tiltrotor, which then
/// hovers pitched 4.93 deg nose down against its pods' 9.66 deg backward lean). Open loop a
/// hover is an unstable equilibrium (airframes/quadx.toml's scenario notes the same), so the
/// bounds are for 5 s: height within 0.01 m and attitude within 0.1 deg (measured: below
/// 1e-6 m and 1e-5 deg, round-off growing through the unstable modes).
#[test]
fn the_vtols_hover_trims_hold_for_five_seconds() {
    for airframe in ["quadplane", "tiltrotor"] {
        let (mut w, t) = trimmed(airframe, Some(0.0));
        assert!(t.hover);
        let (dh, _, da) = hold(&mut w, &t, 1250);
        assert!(dh < 0.01, "{airframe}: height moved {dh} m");
        assert!(da < 0.1, "{airframe}: attitude moved {da} deg");
    }
    let (_, t) = trimmed("tiltrotor", Some(0.0));
    assert!(
        (t.theta_rad.to_degrees() + 4.93).abs() < 0.01,
        "tiltrotor hovers nose down, {} deg",
        t.theta_rad.to_degrees()
    );
    assert_eq!(t.held_channels, vec![4, 5]);
    assert_eq!((t.channels[4], t.channels[5]), (-1.0, -1.0));
}

/// Both VTOLs fly wing-borne at their 15 m/s cruise trims, lift rotors held (the
/// quadplane's four at 0; the tiltrotor's rear pair at 0 and its pods forward at +1), for
/// 10 s: height within 0.05 m, airspeed within 0.02 m/s and attitude within 0.05 deg
/// (measured: below 1e-4 m, 1e-5 m/s and 1e-4 deg; the spiral mode, unstable at 0.11 1/s
/// with no dihedral, grows from round-off and takes minutes to show).
#[test]
fn the_vtols_cruise_trims_hold_for_ten_seconds() {
    for airframe in ["quadplane", "tiltrotor"] {
        let (mut w, t) = trimmed(airframe, None);
        assert!(!t.hover && t.airspeed_mps == 15.0);
        let (dh, dv, da) = hold(&mut w, &t, 2500);
        assert!(dh < 0.05, "{airframe}: height moved {dh} m");
        assert!(dv < 0.02, "{airframe}: airspeed moved {dv} m/s");
        assert!(da < 0.05, "{airframe}: attitude moved {da} deg");
    }
}

/// The quadplane's cruise trim: the pusher at PX4 1040's own FW_THR_TRIM (0.25; ours
/// 0.2475, within 0.01), the lift rotors held at 0, and a little bank (it has no rudder:
/// the pusher's torque is balanced by the elevons with sideslip and bank).
#[test]
fn the_quadplane_cruises_on_its_pusher_with_the_lift_rotors_held() {
    let (_, t) = trimmed("quadplane", None);
    assert!(
        (t.channels[4] - 0.25).abs() < 0.01,
        "pusher {}",
        t.channels[4]
    );
    assert_eq!(t.held_channels, vec![0, 1, 2, 3]);
    assert!(t.channels[..4].iter().all(|&u| u == 0.0));
    assert!(t.phi_rad != 0.0 && t.phi_rad.abs() < 1f64.to_radians());
}

/// Per-step excursions of a flown scenario over `from_s..`: (min airspeed, max |roll|,
/// max |pitch|, height range) with roll, pitch in deg.
fn fly(name: &str, from_s: f64) -> (f64, f64, f64, f64) {
    let s: Scenario = common::scenario(name);
    let mut w = s.world();
    let (mut v_min, mut phi, mut theta) = (f64::INFINITY, 0f64, 0f64);
    let (mut h_lo, mut h_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..s.steps() {
        let cmd = s.commands_at(w.time_s());
        w.step(&cmd, s.config.armed);
        assert!(w.stop().is_none(), "{name}: stopped at {} s", w.time_s());
        let a = w.aux();
        h_lo = h_lo.min(a.geodetic.alt_m);
        h_hi = h_hi.max(a.geodetic.alt_m);
        if w.time_s() >= from_s {
            v_min = v_min.min(a.aero.tas_mps);
            phi = phi.max(a.euler.phi_rad.to_degrees().abs());
            theta = theta.max(a.euler.theta_rad.to_degrees().abs());
        }
    }
    (v_min, phi, theta, h_hi - h_lo)
}

/// Wing-borne: the lift (CL up to 1.61 at the wing's stall, alpha 16 deg) holds the weight
/// above V_s = sqrt(2 m g / (rho S CL_max)) = 7.3 m/s at 588 m (rho 1.157); the schedules
/// keep the airspeed above 1.4 V_s = 10.2 m/s once the lift rotors are off, roll within
/// 15 deg and pitch within 25 deg through the phugoid they excite, and the height within
/// 20 m over the flight (measured: quadplane, 15 s, 11.66 m/s, 9.0 deg, 21.5 deg, 11.6 m;
/// tiltrotor, 25 s, 14.50 m/s, 0 deg (symmetric), 4.4 deg, 8.3 m).
fn assert_wing_borne(name: &str, from_s: f64) {
    let (v, phi, theta, dh) = fly(name, from_s);
    assert!(v > 10.2, "{name}: airspeed down to {v} m/s");
    assert!(
        phi < 15.0 && theta < 25.0,
        "{name}: roll {phi} deg, pitch {theta} deg"
    );
    assert!(dh < 20.0, "{name}: height range {dh} m");
}

/// The quadplane: the pusher runs up while the lift rotors run down
/// (tests/scenarios/vtol_quadplane_transition.toml); wing-borne once they stop at 3 s.
#[test]
fn the_quadplane_transitions_to_wing_borne_flight_in_open_loop() {
    assert_wing_borne("vtol_quadplane_transition.toml", 3.0);
}

/// As above for the tiltrotor: the pods turn forward while the rear rotors follow the
/// front's vertical thrust, then the rear rotors run down
/// (tests/scenarios/vtol_tiltrotor_transition.toml); wing-borne once they stop at 14.5 s.
#[test]
fn the_tiltrotor_transitions_to_wing_borne_flight_in_open_loop() {
    assert_wing_borne("vtol_tiltrotor_transition.toml", 14.5);
}

/// The tilt servo slews at its rate limit, 90 deg/s (airframes/tiltrotor.toml), from PX4's
/// multicopter -1 (-9.66 deg) to its fixed-wing +1 (80.34 deg), and stops there: measured
/// per 4 ms step, every step but the last moves exactly 0.36 deg (to 1e-9 deg).
#[test]
fn the_tilt_servo_slews_at_its_rate_limit() {
    let (mut w, t) = trimmed("tiltrotor", Some(0.0));
    let mut ch = t.channels;
    ch[4] = 1.0;
    let surface = |w: &World| w.actuators().surface_deflections_rad()[0].to_degrees();
    let start = surface(&w);
    assert!((start + 9.66).abs() < 0.01, "start {start} deg");
    let mut moves = Vec::new();
    let mut last = start;
    for _ in 0..300 {
        w.step(&ch, true);
        let now = surface(&w);
        if now != last {
            moves.push(now - last);
        }
        last = now;
    }
    assert!((last - 80.34).abs() < 0.01, "end {last} deg");
    let full = &moves[..moves.len() - 1];
    assert_eq!(full.len(), 249, "90 deg at 0.36 deg a step");
    assert!(full.iter().all(|d| (d - 0.36).abs() < 1e-9), "{full:?}");
}

/// A tilted rotor pushes along its turned axis from its turned position: the front right
/// rotor with its pod at 90 deg gives exactly the wrench of the same rotor written with axis
/// [1, 0, 0] at the hinge plus the 0.05 m arm turned forward (Rodrigues about -y), to 1e-12.
#[test]
fn a_tilted_rotor_pushes_along_its_turned_axis() {
    let w = world_over("tiltrotor", 100.0, 0.0).unwrap();
    let p = &w.vehicle().propulsors[0];
    let tilt = p.tilt.expect("the front right rotor tilts");
    let (r, a) = tilt.pose(&p.position_b, &p.axis_b, std::f64::consts::FRAC_PI_2);
    assert!((a - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-15, "axis {a}");
    let arm = p.position_b - tilt.hinge_b;
    assert!((r - (tilt.hinge_b + Vec3::new(-arm.z, 0.0, 0.0))).norm() < 1e-15);
    let input = PropulsionInput {
        v_air_b: Vec3::new(12.0, 1.0, 0.5),
        omega_b: Vec3::new(0.1, -0.2, 0.3),
        density_kgpm3: 1.15,
        altitude_m: 100.0,
    };
    let state: PropulsorState = p.steady_state(0.6, true);
    let mut surface_rad = vec![0.0; w.vehicle().actuators.surfaces().len()];
    surface_rad[tilt.surface] = std::f64::consts::FRAC_PI_2;
    let tilted = p.wrench_tilted(&state, &input, &surface_rad).wrench;
    let text = format!(
        "[[propulsors]]\nkind = \"rotor\"\nname = \"x\"\nchannel = 0\nposition_m = [{}, {}, {}]\naxis = [1.0, 0.0, 0.0]\nspin = \"ccw\"\nthrust_coefficient_n_per_rad2ps2 = 2e-5\nmoment_coefficient_m = 0.06\nmax_speed_radps = 1500.0\ntime_constant_up_s = 0.0125\ntime_constant_down_s = 0.025\nrotor_drag_coefficient = 0.0000806428\nrolling_moment_coefficient = 1e-6\n",
        r.x, r.y, r.z
    );
    let fixed = common::propulsor(&text).wrench(&state, &input).wrench;
    assert!((tilted.force_b - fixed.force_b).norm() < 1e-12);
    assert!((tilted.moment_b - fixed.moment_b).norm() < 1e-12);
}

/// The quadplane's pusher as Gazebo's motor model runs it (gazebo_motor_model.cpp,
/// gazebo_mavlink_interface.cpp): speed min(5500 u, 3500) rad/s, and thrust faded by
/// 1 - |v_axial| / 30 m/s while the reaction torque stays kM times the unfaded thrust.
#[test]
fn the_pusher_has_gazebos_speed_cap_and_thrust_fade() {
    let w = world_over("quadplane", 100.0, 0.0).unwrap();
    let p = w
        .vehicle()
        .propulsors
        .iter()
        .find(|p| p.name == "pusher")
        .unwrap();
    assert_eq!(p.steady_state(0.5, true).value, 2750.0);
    assert_eq!(p.steady_state(1.0, true).value, 3500.0);
    let at = |v: f64| {
        p.wrench(
            &p.steady_state(0.5, true),
            &PropulsionInput {
                v_air_b: Vec3::new(v, 0.0, 0.0),
                omega_b: Vec3::zeros(),
                density_kgpm3: sixdof::atmosphere::us1976::RHO0_KGPM3,
                altitude_m: 0.0,
            },
        )
    };
    let (still, cruise, fast) = (at(0.0), at(15.0), at(40.0));
    let static_thrust = 8.54858e-6 * 2750.0 * 2750.0;
    assert!((still.thrust_n - static_thrust).abs() < 1e-9);
    assert!((cruise.thrust_n - 0.5 * static_thrust).abs() < 1e-9);
    assert_eq!(fast.thrust_n, 0.0);
    assert!((cruise.torque_nm - 0.01 * static_thrust).abs() < 1e-12);
}

/// Bad VTOL data are refused with the key: a tilt naming no surface, a tilt on a
/// power-driven propeller, a held channel out of range or held twice, a command outside
/// the channel's range.
#[test]
fn bad_tilts_and_holds_name_their_key() {
    let base = std::fs::read_to_string(common::path("airframes/tiltrotor.toml")).unwrap();
    for (from, to, key) in [
        (
            "servo = \"tilt_front_right\"",
            "servo = \"no_such\"",
            "propulsors[0].tilt.servo",
        ),
        (
            "{ channel = 4, command = -1.0 }, { channel = 5",
            "{ channel = 4, command = -1.5 }, { channel = 5",
            "trim.hover_hold[0].command",
        ),
        (
            "{ channel = 5, command = -1.0 }]",
            "{ channel = 4, command = -1.0 }]",
            "trim.hover_hold[1].channel",
        ),
        (
            "{ channel = 1, command = 0.0 },",
            "{ channel = 12, command = 0.0 },",
            "trim.cruise_hold[0].channel",
        ),
    ] {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let err = sixdof::airframe::Vehicle::from_toml("t.toml", &text)
            .err()
            .unwrap_or_else(|| panic!("{to} accepted"))
            .to_string();
        assert!(err.contains(key), "{key} not in: {err}");
    }
    let power_tilt = "[[propulsors]]\nkind = \"propeller\"\nname = \"p\"\nchannel = 0\nposition_m = [0.0, 0.0, 0.0]\naxis = [1.0, 0.0, 0.0]\ntilt = { servo = \"s\", hinge_axis = [0.0, 1.0, 0.0] }\nspin = \"ccw\"\ndiameter_m = 0.254\nct = { j = [0.0, 0.8], value = [0.11, 0.03] }\ncp = { j = [0.0, 0.8], value = [0.05, 0.02] }\nmax_power_w = 250.0\nrotor_inertia_kgm2 = 1.3e-4\n[[surfaces]]\nname = \"s\"\nchannel = 1\nmax_deflection_deg = 90.0\nmix = {}\n[mass]\nmass_kg = 1.0\nixx_kgm2 = 1.0\niyy_kgm2 = 1.0\nizz_kgm2 = 1.0\n";
    let err = sixdof::airframe::Vehicle::from_toml(
        "t.toml",
        &format!("name = \"t\"\nsource = \"test\"\n{power_tilt}"),
    )
    .expect_err("a tilting power-mode propeller is refused")
    .to_string();
    assert!(err.contains("propulsors[0].tilt"), "{err}");
}

/// The quadplane's derived aerodynamics against the model they were derived from: PX4's
/// four Gazebo LiftDragPlugin segments, evaluated by tools/liftdrag_derivatives.py
/// (`--reference-csv`, tests/data/quadplane_liftdrag_reference.csv) at 25 conditions
/// around the 15 m/s cruise: alpha -6..10 deg, beta +-5 deg, body rates up to 0.5 rad/s,
/// aileron +-0.1 rad, elevator -0.3..0.1 rad, 10 and 22 m/s, two combined. The static
/// curves are the segments' own (tables); the rest is linear, against segments whose
/// local flow angles and dynamic pressures are not, so the bound is 3 % of the force
/// (moment) magnitude plus 0.05 N (0.03 N m). Measured: the static and control conditions
/// agree to 1e-4 N; the worst are 5 deg of sideslip, 0.68 N of 59.8 N (1.1 %: the segments'
/// cos^3 beta lift) and 0.028 N m of 2.26 N m.
#[test]
fn the_quadplane_aero_matches_the_gazebo_segments_it_came_from() {
    use sixdof::aero::{AeroInput, Deflections, forces};
    let w = world_over("quadplane", 100.0, 0.0).unwrap();
    let model = w.vehicle().aero.as_ref().expect("aero");
    let table = common::Table::read("tests/data/quadplane_liftdrag_reference.csv");
    let (mut worst_f, mut worst_m): (f64, f64) = (0.0, 0.0);
    for row in &table.rows {
        let c = |name: &str| row[table.col(name)];
        let (a, b) = (c("alpha_deg").to_radians(), c("beta_deg").to_radians());
        let v = c("v_mps");
        let out = forces(
            model,
            &AeroInput {
                v_air_b: Vec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos()) * v,
                omega_b: Vec3::new(c("p_rps"), c("q_rps"), c("r_rps")),
                alpha_dot_rps: 0.0,
                density_kgpm3: 1.2041,
                speed_of_sound_mps: 340.0,
                deflections: Deflections {
                    aileron_rad: c("aileron_rad"),
                    elevator_rad: c("elevator_rad"),
                    ..Deflections::default()
                },
                altitude_m: 100.0,
                channels: &[],
                surface_rad: &[],
            },
        );
        let f = Vec3::new(c("fx_n"), c("fy_n"), c("fz_n"));
        let m = Vec3::new(c("mx_nm"), c("my_nm"), c("mz_nm"));
        let (ef, em) = ((out.force_b - f).norm(), (out.moment_b - m).norm());
        worst_f = worst_f.max(ef / (0.03 * f.norm() + 0.05));
        worst_m = worst_m.max(em / (0.03 * m.norm() + 0.03));
    }
    assert!(worst_f <= 1.0, "force error {worst_f} of its bound");
    assert!(worst_m <= 1.0, "moment error {worst_m} of its bound");
}
