//! The lockstep state machine driven with fake wall time (no sockets, no clock).
//!
//! May use: [`crate::sim`] and the rest of [`crate::link`].
use super::*;
use crate::link::plant::DEFAULT_LOCKSTEP_TIMEOUT;
use crate::link::{RunConfig, world_for};
use crate::sim::{Param, Source};

const DT_US: u64 = 4000;
const HDR: MavHeader = MavHeader {
    system_id: 1,
    component_id: 1,
    sequence: 0,
};

fn ms(x: u64) -> Duration {
    Duration::from_millis(x)
}

/// The plant around `world`: no log, the default lockstep timeout.
fn plant(world: World) -> Plant {
    Plant::new(world, None, 50.0, DEFAULT_LOCKSTEP_TIMEOUT).expect("no log to open")
}

fn setup(speed: Speed) -> (Plant, Px4Session) {
    let mut world = world_for(&RunConfig::default()).expect("quadx at home");
    world
        .set_param(Param::Speedup, speed.as_param(), Source::CommandLine)
        .expect("a valid speed");
    let plant = plant(world);
    let s = Px4Session::new(&plant, Duration::ZERO);
    (plant, s)
}

fn sensors(out: &[MavMessage]) -> Vec<HIL_SENSOR_DATA> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::HIL_SENSOR(d) => Some(d.clone()),
            _ => None,
        })
        .collect()
}

fn actuators(time_usec: u64, u: f32, armed: bool) -> MavMessage {
    let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: mavlink::dialects::common::HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls: [u; 16],
        mode,
    })
}

/// Freewheel until `n` sensors went out (fake time in 4 ms steps).
fn freewheel(world: &mut Plant, s: &mut Px4Session, n: usize) -> (Duration, Vec<MavMessage>) {
    let mut out = Vec::new();
    let mut now = Duration::ZERO;
    while sensors(&out).len() < n {
        s.poll(world, now, &mut out);
        now += ms(1);
    }
    (now, out)
}

#[test]
fn freewheel_streams_sensors_at_250_hz_of_wall_time_from_4000_us() {
    let (mut w, mut s) = setup(Speed::Factor(1.0));
    let mut out = Vec::new();
    // the first step is due at once, without any message from PX4
    assert!(s.poll(&mut w, Duration::ZERO, &mut out));
    assert!(!s.poll(&mut w, ms(3), &mut out), "next slot is at 4 ms");
    assert!(s.poll(&mut w, ms(4), &mut out));
    assert!(s.poll(&mut w, ms(8), &mut out));
    let t: Vec<u64> = sensors(&out).iter().map(|d| d.time_usec).collect();
    assert_eq!(t, vec![4000, 8000, 12000]);
    assert_eq!(s.phase(), Phase::Freewheel);
    assert_eq!(s.counters.freewheel_steps, 3);
}

#[test]
fn lockstep_sends_exactly_one_sensor_per_actuator_message() {
    let (mut w, mut s) = setup(Speed::Max);
    let (mut now, _) = freewheel(&mut w, &mut s, 5);
    let mut out = Vec::new();
    for k in 0..50u64 {
        out.clear();
        let t = s.last_sensor_time_us();
        assert!(s.on_message(&mut w, now, &HDR, &actuators(t, 0.0, false), &mut out));
        let got = sensors(&out);
        assert_eq!(got.len(), 1, "step {k}");
        assert_eq!(got[0].time_usec, t + DT_US, "time grows by exactly dt");
        // nothing more until the next actuator message (or the timeout)
        out.clear();
        now += ms(1);
        assert!(!s.poll(&mut w, now, &mut out));
        assert!(out.is_empty());
    }
    assert_eq!(s.phase(), Phase::Lockstep);
    assert_eq!(s.counters.lockstep_steps, 50);
    assert_eq!(s.counters.lockstep_timeouts, 0);
}

#[test]
fn without_actuators_the_plant_steps_after_the_timeout_and_counts_it() {
    let (mut w, mut s) = setup(Speed::Max);
    let (now, _) = freewheel(&mut w, &mut s, 3);
    let mut out = Vec::new();
    let t = s.last_sensor_time_us();
    s.on_message(&mut w, now, &HDR, &actuators(t, 0.0, false), &mut out);
    out.clear();
    // 99 ms: still waiting; 100 ms: one step, counted
    assert!(!s.poll(&mut w, now + ms(99), &mut out));
    assert!(s.poll(&mut w, now + ms(100), &mut out));
    assert_eq!(s.counters.lockstep_timeouts, 1);
    assert_eq!(sensors(&out).len(), 1);
    // the late answer to the earlier sensor takes effect but does not step again
    out.clear();
    assert!(!s.on_message(
        &mut w,
        now + ms(101),
        &HDR,
        &actuators(t + DT_US, 0.0, false),
        &mut out
    ));
    assert_eq!(s.counters.stale_actuators, 1);
    // the answer to the latest sensor steps
    let latest = s.last_sensor_time_us();
    assert!(s.on_message(
        &mut w,
        now + ms(102),
        &HDR,
        &actuators(latest, 0.0, false),
        &mut out
    ));
}

#[test]
fn a_speed_factor_paces_the_lockstep_to_wall_time() {
    let (mut w, mut s) = setup(Speed::Factor(2.0)); // 2 ms of wall time per 4 ms step
    let mut out = Vec::new();
    assert!(s.poll(&mut w, Duration::ZERO, &mut out));
    let slot = s.next_deadline();
    assert_eq!(slot, ms(2), "freewheel at 2 x real time");
    // PX4 answers at once: the first lockstep step takes the next slot
    let t = s.last_sensor_time_us();
    assert!(!s.on_message(&mut w, ms(1), &HDR, &actuators(t, 0.0, false), &mut out));
    assert!(s.poll(&mut w, slot, &mut out));
    // the next answer comes early too: it waits until 2 ms after the last slot
    let t = s.last_sensor_time_us();
    let early = slot + Duration::from_micros(1900);
    assert!(!s.on_message(&mut w, early, &HDR, &actuators(t, 0.0, false), &mut out));
    assert!(!s.poll(&mut w, early, &mut out));
    assert!(s.poll(&mut w, slot + ms(2), &mut out));
    assert_eq!(s.counters.lockstep_steps, 2);
}

#[test]
fn ground_truth_follows_the_set_message_interval_request() {
    let (mut w, mut s) = setup(Speed::Max);
    let mut out = Vec::new();
    s.poll(&mut w, Duration::ZERO, &mut out);
    assert!(
        !out.iter()
            .any(|m| matches!(m, MavMessage::HIL_STATE_QUATERNION(_)))
    );
    // what PX4 sends right after connecting: 511, param1 115, param2 5000 us
    let req = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 115.0,
        param2: 5000.0,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    out.clear();
    s.on_message(&mut w, Duration::ZERO, &HDR, &req, &mut out);
    assert!(matches!(
        &out[0],
        MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED
    ));
    out.clear();
    let mut now = Duration::ZERO;
    for _ in 0..100 {
        let t = s.last_sensor_time_us();
        s.on_message(&mut w, now, &HDR, &actuators(t, 0.0, false), &mut out);
        now += ms(4);
    }
    let n = out
        .iter()
        .filter(|m| matches!(m, MavMessage::HIL_STATE_QUATERNION(_)))
        .count();
    // 100 steps of 4 ms = 400 ms at one per 5 ms: 80 (+-1 for the phase)
    assert!((79..=81).contains(&n), "{n} ground-truth messages");
}

#[test]
fn fields_updated_flags_each_sensor_only_when_it_sampled() {
    let (mut w, mut s) = setup(Speed::Max);
    let mut out = Vec::new();
    let mut now = Duration::ZERO;
    for _ in 0..250 {
        s.poll(&mut w, now, &mut out);
        now += ms(4);
    }
    let flags: Vec<u32> = sensors(&out)
        .iter()
        .map(|d| d.fields_updated.bits())
        .collect();
    assert_eq!(flags.len(), 250);
    assert!(
        flags.iter().all(|f| f & 0x3F == 0x3F),
        "accel + gyro every step"
    );
    assert!(
        flags.iter().all(|f| f & 0x8000_0000 == 0),
        "never the reset bit"
    );
    assert!(
        flags.iter().all(|f| f & !0x1BFF == 0),
        "quadx has no pitot: no 0x400"
    );
    let mag = flags.iter().filter(|f| *f & 0x1C0 == 0x1C0).count();
    let baro = flags.iter().filter(|f| *f & 0x1A00 == 0x1A00).count();
    // one simulated second: mag 100 Hz, baro 50 Hz (the sensors' default rates)
    assert!((99..=101).contains(&mag), "mag {mag}");
    assert!((49..=51).contains(&baro), "baro {baro}");
    // a group is all or nothing
    assert!(flags.iter().all(|f| matches!(f & 0x1C0, 0 | 0x1C0)));
    assert!(flags.iter().all(|f| matches!(f & 0x1A00, 0 | 0x1A00)));
}

#[test]
fn an_airframe_with_a_pitot_flags_diff_pressure_at_its_rate() {
    let world = world_for(&RunConfig {
        airframe: "plane".into(),
        ..RunConfig::default()
    })
    .expect("plane at home");
    let mut w = plant(world);
    let mut s = Px4Session::new(&w, Duration::ZERO);
    let mut out = Vec::new();
    for k in 0..250u64 {
        s.poll(&mut w, ms(4 * k), &mut out);
    }
    let d = sensors(&out);
    let pitot: Vec<_> = d
        .iter()
        .filter(|d| d.fields_updated.bits() & 0x400 != 0)
        .collect();
    // plane.toml: [sensors.airspeed] rate_hz = 20; at rest in still air ~0 hPa (noise
    // 1 Pa = 0.01 hPa)
    assert!(
        (19..=21).contains(&pitot.len()),
        "{} pitot samples",
        pitot.len()
    );
    assert!(pitot.iter().all(|d| d.diff_pressure.abs() < 0.05));
    assert!(d.iter().all(|d| d.fields_updated.bits() & !0x1FFF == 0));
}

#[test]
fn nan_and_out_of_range_controls_are_counted_and_never_reach_the_output() {
    let (mut w, mut s) = setup(Speed::Max);
    let (now, _) = freewheel(&mut w, &mut s, 2);
    let mut out = Vec::new();
    let t = s.last_sensor_time_us();
    let mut m = actuators(t, 0.5, true);
    if let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &mut m {
        d.controls[0] = f32::NAN;
        d.controls[1] = f32::INFINITY;
        d.controls[2] = 7.0; // a motor beyond 1
        d.controls[3] = -0.5; // a motor below 0
    }
    assert!(s.on_message(&mut w, now, &HDR, &m, &mut out));
    // counted once, by the world's channel sanitiser (quadx: channels 0..3 are motors)
    assert_eq!(w.controls().non_finite, 2);
    assert_eq!(w.controls().out_of_range, 2);
    for _ in 0..20 {
        if let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &mut m {
            d.time_usec = s.last_sensor_time_us();
        }
        assert!(s.on_message(&mut w, now, &HDR, &m, &mut out));
    }
    assert_eq!(w.controls().non_finite, 42);
    for d in sensors(&out) {
        let v = [
            d.xacc,
            d.yacc,
            d.zacc,
            d.xgyro,
            d.ygyro,
            d.zgyro,
            d.xmag,
            d.abs_pressure,
        ];
        assert!(v.iter().all(|x| x.is_finite()));
    }
    assert!(w.world().state().is_finite());
    assert_eq!(s.counters.non_finite_outputs, 0);
}

#[test]
fn disarmed_controls_are_zero_whatever_was_sent() {
    let (mut w, mut s) = setup(Speed::Max);
    let (now, _) = freewheel(&mut w, &mut s, 2);
    let mut out = Vec::new();
    let t = s.last_sensor_time_us();
    s.on_message(&mut w, now, &HDR, &actuators(t, 0.9, false), &mut out);
    assert!(!s.armed());
    assert!(s.channels().iter().all(|c| *c == 0.0));
    assert!(
        w.world().propulsor_states().iter().all(|p| p.value == 0.0),
        "{:?}",
        w.world().propulsor_states()
    );
}

#[test]
fn unknown_commands_are_answered_unsupported_and_other_messages_ignored() {
    let (mut w, mut s) = setup(Speed::Max);
    let mut out = Vec::new();
    let cmd = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_NAV_TAKEOFF,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    s.on_message(&mut w, Duration::ZERO, &HDR, &cmd, &mut out);
    assert!(matches!(
        &out[0],
        MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_UNSUPPORTED
    ));
    let other = <MavMessage as mavlink::Message>::default_message_from_id(30).unwrap(); // ATTITUDE
    assert!(!s.on_message(&mut w, Duration::ZERO, &HDR, &other, &mut out));
    assert_eq!(s.counters.ignored_messages, 1);
}

/// HITL's session at wall time zero, one HIL_SENSOR per step.
fn real_time() -> (Plant, Px4Session) {
    let world = world_for(&RunConfig::default()).expect("quadx at home");
    let plant = plant(world);
    let s = Px4Session::real_time(&plant, Duration::ZERO, 1);
    (plant, s)
}

/// In real time the wall clock steps the world, 4 ms a step; an actuator message sets
/// the controls and steps nothing (no lockstep), and a request for HIL_STATE_QUATERNION is
/// refused (on a board PX4 would take it as its own estimate).
#[test]
fn real_time_steps_by_the_wall_clock_and_actuators_only_set_the_controls() {
    let (mut w, mut s) = real_time();
    let mut out = Vec::new();
    assert!(s.poll(&mut w, Duration::ZERO, &mut out));
    assert!(!s.poll(&mut w, ms(3), &mut out));
    let stepped = s.on_message(&mut w, ms(3), &HDR, &actuators(4000, 0.5, true), &mut out);
    assert!(!stepped, "an actuator message does not step the world");
    assert_eq!((w.world().steps(), s.phase()), (1, Phase::RealTime));
    assert!(s.armed());
    let req = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 115.0,
        param2: 5000.0,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    s.on_message(&mut w, ms(3), &HDR, &req, &mut out);
    assert_eq!(s.ground_truth_interval_us(), None);
    assert_eq!(s.next_deadline(), ms(4));
    assert!(s.poll(&mut w, ms(4), &mut out));
    let t: Vec<u64> = sensors(&out).iter().map(|d| d.time_usec).collect();
    assert_eq!(t, vec![4000, 8000]);
    assert_eq!(s.counters.real_time_steps, 2);
}

/// A wake-up 36 ms late (a USB or scheduler latency spike) steps through the nine missed
/// slots and the due one and sends ONE HIL_SENSOR, stamped at the end, whose
/// accelerometer is the mean of the ten steps (at rest: -g on z, the noise averaged
/// down); the next slot is back on the schedule, so no burst follows.
#[test]
fn a_late_wake_up_catches_up_in_one_sensor_message_without_a_burst() {
    let (mut w, mut s) = real_time();
    let mut out = Vec::new();
    s.poll(&mut w, Duration::ZERO, &mut out);
    out.clear();
    assert!(s.poll(&mut w, ms(40), &mut out));
    let sent = sensors(&out);
    assert_eq!(sent.len(), 1, "one message, not a burst");
    assert_eq!(w.world().steps(), 11);
    assert_eq!(sent[0].time_usec, 44_000);
    assert!(
        (sent[0].zacc + 9.8).abs() < 0.2,
        "mean z accel {}",
        sent[0].zacc
    );
    assert_eq!((s.counters.late_wakeups, s.counters.catch_up_steps), (1, 9));
    assert_eq!(s.next_deadline(), ms(44));
    out.clear();
    assert!(!s.poll(&mut w, ms(43), &mut out));
    assert!(s.poll(&mut w, ms(44), &mut out));
    assert_eq!(sensors(&out).len(), 1);
    assert_eq!(s.counters.dropped_steps, 0);
}

/// A stall of a second (a suspended process, not a latency spike): the message makes up
/// for MAX_CATCH_UP (62 slots of 4 ms), the rest is counted as dropped and the schedule
/// starts again from the present.
#[test]
fn a_stall_beyond_the_catch_up_limit_re_anchors_and_counts_the_steps_dropped() {
    let (mut w, mut s) = real_time();
    let mut out = Vec::new();
    s.poll(&mut w, Duration::ZERO, &mut out);
    out.clear();
    assert!(s.poll(&mut w, ms(1004), &mut out));
    assert_eq!(sensors(&out).len(), 1);
    let most = (MAX_CATCH_UP.as_micros() / 4000) as u64;
    assert_eq!(w.world().steps(), 1 + 1 + most);
    assert_eq!(s.counters.dropped_steps, 250 - most);
    assert_eq!(s.next_deadline(), ms(1008));
    // the device away and back: the time away is not owed
    s.resume(ms(5000));
    out.clear();
    assert!(s.poll(&mut w, ms(5000), &mut out));
    assert_eq!(s.counters.late_wakeups, 1);
}
