//! ArduPilot's SITL "JSON" external-physics interface (`sixdof run --link ardupilot-json`):
//! ArduPilot (`--model JSON:IP`) sends binary servo packets, the plant answers each new frame
//! with one physics step and one line of JSON. Everything here is pure (no sockets, no
//! clock: the transport passes the wall time `now`), so the framing, the lockstep and the
//! channel map are tested without a network; [`super::transport`] holds the thin UDP part.
//!
//! Sources: ArduPilot `libraries/SITL/SIM_JSON.{h,cpp}` (the classic `strstr` parser and the
//! newer streaming `AP_JSON_FieldParser`), `libraries/SITL/examples/JSON/readme.md`,
//! `libraries/SITL/examples/JSON/pybullet/robot.py` (the reference back end),
//! `libraries/SITL/SIM_Aircraft.cpp` (`filtered_servo_angle`, `filtered_servo_range`),
//! `libraries/AP_HAL_SITL/SITL_cmdline.cpp` (ports); summarised in docs/ardupilot-json.md.
//!
//! # Transport
//!
//! The plant binds UDP `BIND:9002 + 10 N` (`--instance N`, ArduPilot's `-I N` moves its
//! `--sim-port-out` by 10 per instance, `SITL_cmdline.cpp`) and answers every packet to the
//! packet's source address: ArduPilot sends from an ephemeral port and needs no target
//! configured on the physics side.
//!
//! # Servo packets ([`parse_servo_packet`])
//!
//! Little-endian, no padding: `u16 magic, u16 frame_rate, u32 frame_count, u16 pwm[n]`,
//! `magic` 18458 with 16 PWM values (40 bytes) or 29569 with 32 (`SERVO_32_ENABLE = 1`, 72
//! bytes). A datagram of any other length for its magic, another magic, or a frame rate of
//! 0 is ignored and counted ([`ArduPilotCounters::malformed`],
//! [`ArduPilotCounters::wrong_magic`]); nothing is answered, so ArduPilot's time waits.
//!
//! # Channel map ([`ServoMap`], the airframe's `[ardupilot]` table)
//!
//! ```toml
//! [ardupilot]
//! servo_channels = [
//!     { servo = 1, channel = 5, reversed = true },  # SERVO1 (1-based) -> channel 5, sign -1
//!     { servo = 1, channel = 6 },                   # one servo may drive several channels
//! ]
//! ```
//!
//! `servo` is ArduPilot's output number SERVOn (1..32), `channel` the airframe's channel
//! (0..15, the same channels its `[[propulsors]]` and `[[surfaces]]` name), `reversed`
//! (default false) flips the sign of a surface channel. What a channel is follows from the
//! airframe: a motor channel takes `(pwm - 1000) / 1000` clamped to 0..1, a surface channel
//! `(pwm - 1500) / 500` clamped to -1..1 (ArduPilot's own SITL models read their outputs
//! this way: `SIM_Aircraft.cpp` `filtered_servo_range` / `filtered_servo_angle`). Each
//! channel is driven by at most one entry; a channel that drives nothing, a reversed motor
//! and servo numbers beyond 32 are errors at load.
//!
//! PWM 0 means "no output" (unused outputs, and every output while ArduPilot boots): that
//! channel's command is 0. The outputs count as armed when some mapped output is active: a
//! surface channel with any PWM, or a motor above its 1000 us minimum (ArduCopter holds
//! disarmed motors at `MOT_PWM_MIN`, 1000 us, and arms them at `MOT_SPIN_ARM`, about
//! 1100 us). With everything at 0, or every motor at 1000 us and no surface mapped, the world
//! steps disarmed: motors stopped, surfaces centred. Values outside 1000..2000 us are clamped
//! and counted ([`ArduPilotCounters::out_of_range_pwm`]).
//!
//! # Lockstep ([`FrameTracker`])
//!
//! * A new `frame_count` (the first, or one above the last) steps the world once and is
//!   answered with the new state. A gap (`count > last + 1`, a lost packet) still steps once;
//!   the missing frames are counted.
//! * A repeated `frame_count` (ArduPilot re-sends its servos about once a second when no reply
//!   came) is answered again with the same bytes, without stepping.
//! * A `frame_count` below the last means ArduPilot restarted: the vehicle goes back to home
//!   at time zero (the CSV log moves on to the next file) and the frame steps the fresh world.
//! * Step size: `dt = 1 / frame_rate` (frame rates below 10 Hz step 0.1 s, the scenario
//!   limit). The world is built at the first frame's rate; a restart at another rate rebuilds
//!   it. Within a session the step stays fixed: a frame whose rate differs by more than
//!   2 Hz (ArduPilot nudges its rate by up to 1 Hz per frame while it follows the physics'
//!   timestamps, and sends it truncated to an integer) is stepped at the session's rate and
//!   counted ([`ArduPilotCounters::rate_mismatches`]), so that physics time and the
//!   timestamps ArduPilot's clock follows never disagree.
//!
//! # Reply ([`write_reply`])
//!
//! One JSON object per datagram, `"\n{...}\n"`:
//!
//! ```text
//! \n{"timestamp":T,"imu":{"gyro":[P,Q,R],"accel_body":[X,Y,Z]},"position":[N,E,D],"velocity":[VN,VE,VD],"quaternion":[W,X,Y,Z],"airspeed":V,"rng_1":D}\n
//! ```
//!
//! * `timestamp` s, the world's time after the step, `steps * dt` (exactly one step per new
//!   frame); `imu.gyro` rad/s, the true body rates; `imu.accel_body` m/s^2, the true specific
//!   force at the CG (at rest `[0, 0, -g]`); `position` m, NED from home; `velocity` m/s, NED;
//!   `quaternion` body -> NED, `[w, x, y, z]`; `airspeed` m/s, only for an airframe with a
//!   pitot (`[sensors.airspeed]`): the true air velocity at the CG along the probe axis, not
//!   below 0 (what ArduPilot's own models feed their simulated pitot, `airspeed_pitot`);
//!   `rng_1` m, only for an airframe with a rangefinder (`[sensors.rangefinder]`): the true
//!   distance along its beam to the ground (`SIM_JSON.cpp` copies `rng_1..rng_6` into the
//!   rangefinders `AP_RangeFinder_SITL` reads; no noise is added there, nor here), 0 when
//!   the ground is nearer than its `min_range_m`, `max_range_m` + 1 m without a return
//!   (ArduPilot's drivers' out-of-range value, [`ReplyFields::rng_m`]). No battery fields.
//!   ArduPilot synthesises its other sensors from this truth (`SIM_*` noise parameters).
//! * The framing serves both of ArduPilot's parsers. The classic one (`SIM_JSON.cpp`
//!   `recv_fdm`) turns every `\n` into NUL and parses the text between the last two NULs of
//!   its buffer, so a reply without a leading `\n` into an empty buffer (the first, or the
//!   first after ArduPilot restarted) is silently dropped: every reply starts with `\n`, as
//!   the reference back end `robot.py` sends them. It finds each key with `strstr`, skips
//!   `key":` and reads vectors with `sscanf("[%f, %f, %f]")`: no space after a colon, and no
//!   key's name appears earlier in the line (no `velocity_wind` before `velocity`). The newer
//!   `AP_JSON_FieldParser` takes strict JSON, one object per line, numbers of at most 40
//!   characters. Numbers are Rust's shortest round-trip decimals, in exponent form below
//!   1e-5 and from 1e16 on (at most 24 characters); a missing required field would freeze
//!   ArduPilot's time, so every required field is always sent, and a non-finite value is
//!   sent as 0 (a quaternion as `[1,0,0,0]`) and counted
//!   ([`ArduPilotCounters::non_finite_outputs`]).
//!
//! Per-frame cost: no allocation (the packet is parsed on the stack, the reply written into
//! a reused buffer); only a world rebuild at a new rate allocates.
//!
//! # Files
//!
//! | file | owns |
//! |---|---|
//! | `servo_map.rs` | the PWM -> channel conversion of the airframe's map ([`ServoMap`]) |
//! | `packet.rs` | servo packets ([`parse_servo_packet`]) and frame counts ([`FrameTracker`]) |
//! | `reply.rs` | the JSON reply ([`write_reply`]) |
//! | `link.rs` | the [`super::protocol::Protocol`] the host runs: lockstep, rebuilds at a new rate, replies, the counters ([`ArduPilotLink`], [`ArduPilotStats`]) |
//!
//! May use: the physics and simulation layers ([`crate::channels`], [`crate::config`],
//! [`crate::frames`], [`crate::output_map`], [`crate::sensors`], [`crate::sim`]; the tests
//! also [`crate::airframe`] and [`crate::dynamics`]), the link's shared parts
//! ([`super::RunConfig`], [`super::plant::Plant`], [`super::protocol`]) and each other;
//! nothing here touches a socket. The CSV log, the status line, the statistics and a ground
//! station (`--gcs`) are the host's ([`super::host`]).

mod link;
mod packet;
mod reply;
mod servo_map;
#[cfg(test)]
mod tests;

pub use crate::output_map::{ArduPilotConfig, ServoChannelConfig, ServoRoute};
pub use link::{ArduPilotCounters, ArduPilotLink, ArduPilotStats};
pub use packet::{FrameKind, FrameTracker, PacketError, ServoPacket, parse_servo_packet};
pub use reply::{ReplyFields, ReplyValues, write_reply};
pub use servo_map::{PwmConversion, ServoMap};

use crate::output_map::{ARDUPILOT_MAX_SERVOS, ARDUPILOT_TABLE};

/// Magic of the 16-output servo packet (`SIM_JSON.h` `servo_packet_16`).
pub const MAGIC_16: u16 = 18458;
/// Magic of the 32-output servo packet (`servo_packet_32`, `SERVO_32_ENABLE = 1`).
pub const MAGIC_32: u16 = 29569;
/// Bytes before the PWM values: magic, frame_rate, frame_count.
pub const HEADER_LEN: usize = 8;
/// Length of a 16-output packet, bytes.
pub const PACKET_16_LEN: usize = HEADER_LEN + 2 * 16;
/// Length of a 32-output packet, bytes.
pub const PACKET_32_LEN: usize = HEADER_LEN + 2 * 32;
/// Most outputs a packet carries.
pub const MAX_SERVOS: usize = ARDUPILOT_MAX_SERVOS;

/// PWM of a motor at zero and full command, and of a centred surface, us (ArduPilot SITL's
/// `filtered_servo_range` and `filtered_servo_angle`).
pub const PWM_MIN_US: u16 = 1000;
pub const PWM_MAX_US: u16 = 2000;
pub const PWM_TRIM_US: u16 = 1500;

/// ArduPilot SITL's default physics rate (`SIM_Aircraft.h` `rate_hz = 1200`), Hz: the rate
/// the world is built at before the first frame says otherwise.
pub const DEFAULT_RATE_HZ: f64 = 1200.0;
/// Slowest physics rate, Hz (the scenario's largest step, 0.1 s).
pub const MIN_RATE_HZ: f64 = 10.0;
/// A frame rate this far from the session's is counted as a mismatch, Hz.
pub const RATE_TOLERANCE_HZ: f64 = 2.0;

/// The name of the airframe table.
pub const TABLE: &str = ARDUPILOT_TABLE;
