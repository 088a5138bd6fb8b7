//! MAVLink 2 message signing on the ground-station link (mavlink.io, "Message Signing"): the
//! key (`--gcs-key FILE`), the signature on every frame the plant sends to the ground station,
//! the check of every frame it receives from it, and the policy of when a key is required.
//! The host signs what it queues for the GCS and checks what arrives before the ground-station
//! view or the parameter protocol sees it; the autopilot links never come here (PX4's and
//! ArduPilot's simulator links are unsigned by their definition).
//!
//! May use: [`crate::config`] (the key file's errors) and [`super::codec`] (the frames).
//!
//! # The signature
//!
//! A signed v2 frame has incompatibility flag 0x01 (covered by the CRC) and 13 bytes after
//! its CRC (spec, "Frame Format" and "Signature"): the link id (1 byte), the timestamp (6
//! bytes, little endian, in 10 us since 2015-01-01 00:00:00 UTC, Unix time 1420070400) and
//! the first 6 bytes of SHA-256(key + header + payload + CRC + link id + timestamp), the header
//! from the start byte on. pymavlink's `sign_packet` and `check_signature` compute the same
//! bytes (tests/gcs_signing.rs compares them byte for byte).
//!
//! # Timestamps the plant sends
//!
//! Link id [`LINK_ID`]. The timestamp is the wall clock, or one more than the last one sent
//! when the wall clock is not past it ([`Signer::next_timestamp`]): it never repeats or goes
//! back within a run, even when the wall clock is set back; and since the plant sends a few
//! dozen messages a second, far below the 100,000 a second that would carry it ahead of the
//! wall clock, a restarted plant starts past every timestamp it sent before without storing
//! one (the spec's stored timestamp is for systems without a clock). The plant does not take
//! over a received timestamp that is ahead of its own (the spec's rule for systems without a
//! reliable clock): a key holder with a fast clock would push the plant's timestamps past the
//! wall clock, and a restart would take them back. The price: the clocks of the plant's and
//! the ground station's machines must agree within a minute (NTP does).
//!
//! # What is accepted
//!
//! Each frame, in this order (spec, "Timestamp Handling" and "Accepting Signed Packets", as
//! pymavlink's `check_signature` and the C library's `mavlink_signature_check` apply them):
//!
//! * not signed (MAVLink 1, or v2 without the flag): dropped ([`Verdict::Unsigned`]);
//! * a signature that does not match: dropped ([`Verdict::BadSignature`]), and nothing else
//!   is looked at, so that a forged frame never touches the table of streams (pymavlink
//!   records a stream's timestamp before it checks the signature: one forged frame with a
//!   far-future timestamp would then lock the stream's owner out);
//! * a stream (system id, component id, link id) seen before: the timestamp must be greater
//!   than the stream's last one, else the frame is a replay ([`Verdict::Replayed`]);
//! * a new stream: its first timestamp may be at most one minute (6,000,000) behind the
//!   plant's clock ([`NEW_STREAM_WINDOW`]), else it is stale ([`Verdict::Stale`]); at most
//!   [`MAX_STREAMS`] streams are kept (the C library keeps 16), a further new one is
//!   dropped ([`Verdict::TooManyStreams`]).
//!
//! Every message is held to this, whatever its kind: the plant acts on PARAM_SET,
//! PARAM_REQUEST_LIST and _READ, MANUAL_CONTROL and COMMAND_LONG, and nothing it receives
//! needs to pass unsigned (the spec's RADIO_STATUS exception is for telemetry radios, which
//! the plant has none of). SETUP_SIGNING is never acted on: the key comes from the file.
//!
//! # The key (`--gcs-key FILE`)
//!
//! The file holds 64 hex digits, the 32-byte key, or else a passphrase whose SHA-256 is the
//! key, as MAVProxy's `signing setup PASSPHRASE` derives it (`passphrase_to_key`: SHA-256 of
//! the ASCII bytes) and QGroundControl from its "MAVLink 2 Signing" key field (SHA-256 of
//! the text); whitespace around either is ignored. Like ssh with a private key, the plant
//! refuses a file that its group or others may read, write or execute.
//!
//! # Who must sign ([`check_exposure`])
//!
//! Without a key the ground-station link takes anything, as it always did; that is safe only
//! where nothing but the plant's own machine can send to it. So a keyless GCS link must bind
//! and talk to the loopback address itself, 127.0.0.1 or ::1; any other address (a LAN
//! address, 0.0.0.0, and the other 127.0.0.0/8 addresses too, which port forwards, aliases
//! and `route_localnet` can expose) needs `--gcs-key` or an explicit `--gcs-insecure`.

use super::codec::{self, Encoder};
use crate::config::ConfigError;
use mavlink::dialects::common::MavMessage;
use sha2::{Digest, Sha256};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// The link id of the plant's ground-station link.
pub const LINK_ID: u8 = 0;
/// The signing epoch, 2015-01-01 00:00:00 UTC, in Unix seconds.
pub const EPOCH_UNIX_S: u64 = 1_420_070_400;
/// How far (10 us units: one minute) the first timestamp of a new stream may be behind the
/// plant's clock.
pub const NEW_STREAM_WINDOW: u64 = 6_000_000;
/// Streams remembered for replay protection.
pub const MAX_STREAMS: usize = 64;
/// Sources whose drops are written to stderr (one line per source and kind of drop).
const MAX_REPORTED: usize = 64;
/// Timestamps are 48 bits.
const TIMESTAMP_MASK: u64 = (1 << 48) - 1;
/// The signature block: link id, timestamp, signature.
const BLOCK: usize = 13;
/// Bytes of the SHA-256 kept as the signature.
const SIGNATURE: usize = 6;

/// The 32-byte secret key. Its `Debug` shows no byte of it.
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; 32]);

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Key(..)")
    }
}

impl Key {
    pub fn from_bytes(bytes: [u8; 32]) -> Key {
        Key(bytes)
    }

    /// The key of a passphrase: its SHA-256 (MAVProxy's `signing setup`, QGroundControl).
    pub fn from_passphrase(passphrase: &str) -> Key {
        Key(Sha256::digest(passphrase.as_bytes()).into())
    }

    /// The key a key file's text gives (module documentation): 64 hex digits, else a
    /// passphrase; surrounding whitespace trimmed. Empty text is an error.
    pub fn parse(text: &str) -> Result<Key, String> {
        let t = text.trim();
        if t.is_empty() {
            return Err(
                "the key file is empty: give 64 hex digits (the 32-byte key) or a \
                        passphrase"
                    .into(),
            );
        }
        if t.len() == 64 && t.bytes().all(|b| b.is_ascii_hexdigit()) {
            let mut k = [0u8; 32];
            for (i, byte) in k.iter_mut().enumerate() {
                *byte = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).unwrap_or(0);
            }
            return Ok(Key(k));
        }
        Ok(Key::from_passphrase(t))
    }

    /// Read the key file `path` (module documentation): refused when its group or others
    /// have any permission on it (as ssh refuses such a private key); not readable is an
    /// I/O failure.
    pub fn read(path: &Path) -> Result<Key, ConfigError> {
        let file = path.display().to_string();
        let refuse = |message: String| ConfigError {
            file: "<command line>".into(),
            line: 0,
            column: 0,
            key: "--gcs-key".into(),
            message,
        };
        let unreadable = |e: std::io::Error| ConfigError {
            file: file.clone(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!("cannot read the --gcs-key file: {e}"),
        };
        let meta = std::fs::metadata(path).map_err(unreadable)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = meta.permissions().mode() & 0o7777;
            if mode & 0o077 != 0 {
                return Err(refuse(format!(
                    "Permissions {mode:04o} for '{file}' are too open. It is required that \
                     your private key files are NOT accessible by others. This key is \
                     refused: chmod 600 {file}"
                )));
            }
        }
        #[cfg(not(unix))]
        let _ = meta;
        let bytes = std::fs::read(path).map_err(unreadable)?;
        let text =
            String::from_utf8(bytes).map_err(|_| refuse(format!("'{file}' is not UTF-8 text")))?;
        let key = Key::parse(&text).map_err(|e| refuse(format!("'{file}': {e}")))?;
        let t = text.trim();
        let hex = t.len() == 64 && t.bytes().all(|b| b.is_ascii_hexdigit());
        if !hex && t.bytes().any(|b| !b.is_ascii_graphic()) {
            tracing::warn!(
                "the --gcs-key passphrase has spaces or non-ASCII characters: MAVProxy's \
                 `signing setup` takes one ASCII word (QGroundControl and pymavlink take it)"
            );
        }
        Ok(key)
    }
}

/// The signing timestamp of wall time `t`: 10 us units since 2015-01-01 (0 before), 48
/// bits.
pub fn timestamp_at(t: SystemTime) -> u64 {
    let us = t
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros())
        .saturating_sub(u128::from(EPOCH_UNIX_S) * 1_000_000);
    (us / 10) as u64 & TIMESTAMP_MASK
}

/// The signing timestamp of the system clock now.
pub fn wall_timestamp() -> u64 {
    timestamp_at(SystemTime::now())
}

/// The first 6 bytes of SHA-256(key + `signed`).
fn signature(key: &Key, signed: &[u8]) -> [u8; SIGNATURE] {
    let mut h = Sha256::new();
    h.update(key.0);
    h.update(signed);
    let d = h.finalize();
    let mut s = [0u8; SIGNATURE];
    s.copy_from_slice(&d[..SIGNATURE]);
    s
}

/// Append the signature block of the frame `out[start..]` (a v2 frame with the signed flag
/// set and its CRC): link id, 48-bit timestamp, signature.
pub fn append_signature(key: &Key, link_id: u8, timestamp: u64, out: &mut Vec<u8>, start: usize) {
    out.push(link_id);
    out.extend_from_slice(&(timestamp & TIMESTAMP_MASK).to_le_bytes()[..6]);
    let s = signature(key, &out[start..]);
    out.extend_from_slice(&s);
}

/// The signing side of a link: the key, the link id and the last timestamp sent.
#[derive(Clone, Debug)]
pub struct Signer {
    key: Key,
    link_id: u8,
    last: u64,
}

impl Signer {
    pub fn new(key: Key, link_id: u8) -> Signer {
        Signer {
            key,
            link_id,
            last: 0,
        }
    }

    /// The timestamp of the next frame at wall timestamp `wall` (module documentation).
    pub fn next_timestamp(&mut self, wall: u64) -> u64 {
        self.last = wall.max(self.last + 1) & TIMESTAMP_MASK;
        self.last
    }

    /// The last timestamp sent (0 before the first).
    pub fn last(&self) -> u64 {
        self.last
    }

    /// Append the signed v2 frame of `message` to `out` at wall timestamp `wall`; returns
    /// its length.
    pub fn encode(
        &mut self,
        encoder: &mut Encoder,
        message: &MavMessage,
        out: &mut Vec<u8>,
        wall: u64,
    ) -> usize {
        let start = out.len();
        encoder.encode_with_flags(message, codec::IFLAG_SIGNED, out);
        let t = self.next_timestamp(wall);
        append_signature(&self.key, self.link_id, t, out, start);
        out.len() - start
    }
}

/// What the check made of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Accepted,
    Unsigned,
    BadSignature,
    /// The timestamp is not after the last one of its stream.
    Replayed,
    /// The first frame of a new stream, more than a minute behind the plant's clock.
    Stale,
    /// A new stream beyond [`MAX_STREAMS`].
    TooManyStreams,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Accepted => "accepted",
            Verdict::Unsigned => "unsigned",
            Verdict::BadSignature => "badly signed (not signed with the plant's key)",
            Verdict::Replayed => "replayed (its timestamp is not after its stream's last)",
            Verdict::Stale => "stale (a new stream more than a minute behind the plant's clock)",
            Verdict::TooManyStreams => "from one stream too many",
        }
    }
}

/// What the check counted. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SigningCounters {
    pub accepted: u64,
    pub unsigned: u64,
    pub bad_signature: u64,
    pub replayed: u64,
    pub stale: u64,
    pub too_many_streams: u64,
}

impl SigningCounters {
    /// Every frame dropped.
    pub fn dropped(&self) -> u64 {
        self.unsigned + self.bad_signature + self.replayed + self.stale + self.too_many_streams
    }

    fn count(&mut self, v: Verdict) {
        match v {
            Verdict::Accepted => self.accepted += 1,
            Verdict::Unsigned => self.unsigned += 1,
            Verdict::BadSignature => self.bad_signature += 1,
            Verdict::Replayed => self.replayed += 1,
            Verdict::Stale => self.stale += 1,
            Verdict::TooManyStreams => self.too_many_streams += 1,
        }
    }
}

/// One stream's last accepted timestamp.
#[derive(Clone, Copy, Debug)]
struct Stream {
    system_id: u8,
    component_id: u8,
    link_id: u8,
    last: u64,
}

/// The receiving side: the key, the streams seen, the counts, and the sources already
/// reported on stderr. Allocates only when built.
#[derive(Clone, Debug)]
pub struct Verifier {
    key: Key,
    streams: Vec<Stream>,
    reported: Vec<(SocketAddr, Verdict)>,
    pub counters: SigningCounters,
}

impl Verifier {
    pub fn new(key: Key) -> Verifier {
        Verifier {
            key,
            streams: Vec::with_capacity(MAX_STREAMS),
            reported: Vec::with_capacity(MAX_REPORTED),
            counters: SigningCounters::default(),
        }
    }

    /// Check one whole frame (as [`codec::parse`] delimited it, CRC good) against the
    /// plant's clock `local` (module documentation), and count the verdict.
    pub fn check(&mut self, frame: &[u8], local: u64) -> Verdict {
        let v = self.verdict(frame, local);
        self.counters.count(v);
        v
    }

    fn verdict(&mut self, frame: &[u8], local: u64) -> Verdict {
        let n = frame.len();
        let signed = frame.first() == Some(&codec::STX_V2)
            && frame.get(2).is_some_and(|f| f & codec::IFLAG_SIGNED != 0);
        if !signed || n < 12 + BLOCK {
            return Verdict::Unsigned;
        }
        let want = signature(&self.key, &frame[..n - SIGNATURE]);
        let diff = want
            .iter()
            .zip(&frame[n - SIGNATURE..])
            .fold(0u8, |d, (a, b)| d | (a ^ b));
        if diff != 0 {
            return Verdict::BadSignature;
        }
        let link_id = frame[n - BLOCK];
        let mut t = [0u8; 8];
        t[..6].copy_from_slice(&frame[n - BLOCK + 1..n - SIGNATURE]);
        let timestamp = u64::from_le_bytes(t);
        let (system_id, component_id) = (frame[5], frame[6]);
        let full = self.streams.len() >= MAX_STREAMS;
        let known = self.streams.iter_mut().find(|s| {
            (s.system_id, s.component_id, s.link_id) == (system_id, component_id, link_id)
        });
        match known {
            Some(s) if timestamp <= s.last => Verdict::Replayed,
            Some(s) => {
                s.last = timestamp;
                Verdict::Accepted
            }
            None if timestamp + NEW_STREAM_WINDOW < local => Verdict::Stale,
            None if full => Verdict::TooManyStreams,
            None => {
                self.streams.push(Stream {
                    system_id,
                    component_id,
                    link_id,
                    last: timestamp,
                });
                Verdict::Accepted
            }
        }
    }

    /// Say on stderr, once per source and kind of drop, that a frame from `peer` was
    /// dropped (`v` not [`Verdict::Accepted`]); later drops are only counted.
    pub fn report(&mut self, peer: SocketAddr, v: Verdict) {
        if v == Verdict::Accepted || self.reported.contains(&(peer, v)) {
            return;
        }
        if self.reported.len() == MAX_REPORTED {
            return;
        }
        self.reported.push((peer, v));
        let last = if self.reported.len() == MAX_REPORTED {
            "; no further sources are named, their drops only counted"
        } else {
            ""
        };
        tracing::warn!(
            "GCS link: dropped a message from {peer}: {}. The plant runs with --gcs-key and \
             acts only on messages signed with its key (MAVProxy: `signing setup \
             PASSPHRASE`; docs/security.md); further such drops from {peer} are counted on \
             the status line{last}",
            v.text()
        );
    }
}

/// Whether `ip` is the loopback address itself, 127.0.0.1 or ::1 (module documentation).
pub fn is_the_loopback(ip: IpAddr) -> bool {
    ip == IpAddr::V4(Ipv4Addr::LOCALHOST) || ip == IpAddr::V6(Ipv6Addr::LOCALHOST)
}

/// The binding policy (module documentation): a ground-station link whose socket binds
/// `local` and sends to `remote` needs a key unless both are the loopback address, or the
/// risk accepted with `insecure`. The error says why and what to give.
pub fn check_exposure(
    local: IpAddr,
    remote: SocketAddr,
    keyed: bool,
    insecure: bool,
) -> Result<(), String> {
    if keyed || insecure {
        return Ok(());
    }
    let exposed = if !is_the_loopback(local) {
        format!("binds {local}")
    } else if !is_the_loopback(remote.ip()) {
        format!("sends to {remote}")
    } else {
        return Ok(());
    };
    Err(format!(
        "the ground-station link {exposed}, not the loopback address 127.0.0.1 or ::1: \
         whoever can reach it could change the simulation (PARAM_SET, MANUAL_CONTROL, \
         COMMAND_LONG). Give --gcs-key FILE to accept only MAVLink 2 messages signed with \
         that key (docs/security.md), or --gcs-insecure to accept the risk"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavParamType, PARAM_SET_DATA};

    fn key() -> Key {
        Key::from_passphrase("sixdof-test")
    }

    fn set(v: f32) -> MavMessage {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 200,
            target_component: 1,
            param_id: "SIM_WIND_SPD".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    /// A frame signed by (system 255, component 190) with `signer` at wall time `wall`.
    fn signed(signer: &mut Signer, v: f32, wall: u64) -> Vec<u8> {
        let mut out = Vec::new();
        signer.encode(&mut Encoder::new(255, 190), &set(v), &mut out, wall);
        out
    }

    /// SHA-256 of "abc" (FIPS 180-2, appendix B.1): the passphrase derivation is SHA-256.
    #[test]
    fn a_passphrase_key_is_its_sha256_and_64_hex_digits_are_the_key() {
        let abc = Key::from_passphrase("abc");
        let hex = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        assert_eq!(Key::parse(hex), Ok(abc.clone()));
        assert_eq!(
            Key::parse(&format!("  {}\n", hex.to_uppercase())),
            Ok(abc.clone())
        );
        assert_eq!(Key::parse("\n abc \t\n"), Ok(abc.clone()));
        // 63 digits: a passphrase
        assert_eq!(Key::parse(&hex[1..]), Ok(Key::from_passphrase(&hex[1..])));
        assert!(Key::parse(" \n\t").is_err());
        assert_eq!(format!("{abc:?}"), "Key(..)");
    }

    #[test]
    fn timestamps_count_10_us_from_2015() {
        let t = UNIX_EPOCH + std::time::Duration::from_secs(EPOCH_UNIX_S);
        assert_eq!(timestamp_at(t), 0);
        assert_eq!(timestamp_at(t + std::time::Duration::from_millis(1)), 100);
        assert_eq!(timestamp_at(UNIX_EPOCH), 0);
    }

    /// Wall clock when it is ahead, one more than the last one when it is not (set back).
    #[test]
    fn sent_timestamps_follow_the_wall_clock_and_never_go_back() {
        let mut s = Signer::new(key(), LINK_ID);
        assert_eq!(s.next_timestamp(1000), 1000);
        assert_eq!(s.next_timestamp(1000), 1001);
        assert_eq!(s.next_timestamp(500), 1002);
        assert_eq!(s.next_timestamp(5000), 5000);
    }

    /// The frame the signer makes is a good frame that passes the check; one bit flipped
    /// anywhere in it (start byte, header, payload, CRC, link id, timestamp, signature)
    /// fails it, and so does another key.
    #[test]
    fn a_signed_frame_passes_and_any_flipped_bit_fails() {
        let mut s = Signer::new(key(), 3);
        let f = signed(&mut s, 7.0, 10_000_000);
        assert_eq!(f[2], codec::IFLAG_SIGNED);
        assert!(matches!(codec::parse(&f), codec::Parsed::Frame { len, .. } if len == f.len()));
        assert_eq!(
            Verifier::new(key()).check(&f, 10_000_000),
            Verdict::Accepted
        );
        for bit in 0..f.len() * 8 {
            let mut g = f.clone();
            g[bit / 8] ^= 1 << (bit % 8);
            let v = Verifier::new(key()).check(&g, 10_000_000);
            assert_ne!(v, Verdict::Accepted, "bit {bit}");
        }
        assert_eq!(
            Verifier::new(Key::from_passphrase("other")).check(&f, 10_000_000),
            Verdict::BadSignature
        );
    }

    /// Per stream: a later timestamp passes, the same or an earlier one is a replay; a
    /// forged frame leaves the stream as it was; a new stream a minute behind the clock
    /// passes, more than a minute behind does not.
    #[test]
    fn replays_and_stale_new_streams_are_dropped() {
        let local = 100_000_000;
        let mut gcs = Signer::new(key(), 0);
        let mut v = Verifier::new(key());
        let first = signed(&mut gcs, 1.0, local);
        assert_eq!(v.check(&first, local), Verdict::Accepted);
        assert_eq!(v.check(&first, local), Verdict::Replayed);
        let forged = signed(
            &mut Signer::new(Key::from_passphrase("x"), 0),
            2.0,
            local + 9,
        );
        assert_eq!(v.check(&forged, local), Verdict::BadSignature);
        let second = signed(&mut gcs, 2.0, local);
        assert_eq!(
            v.check(&second, local),
            Verdict::Accepted,
            "the forgery moved nothing"
        );
        assert_eq!(v.check(&first, local), Verdict::Replayed);
        let mut late = Signer::new(key(), 1); // another link id: a new stream
        let behind = signed(&mut late, 3.0, local - NEW_STREAM_WINDOW - 1);
        assert_eq!(v.check(&behind, local), Verdict::Stale);
        let mut edge = Signer::new(key(), 2);
        let at_edge = signed(&mut edge, 3.0, local - NEW_STREAM_WINDOW);
        assert_eq!(v.check(&at_edge, local), Verdict::Accepted);
        let mut unsigned = Vec::new();
        Encoder::new(255, 190).encode(&set(4.0), &mut unsigned);
        assert_eq!(v.check(&unsigned, local), Verdict::Unsigned);
        let c = v.counters;
        assert_eq!(
            (c.accepted, c.replayed, c.bad_signature, c.stale, c.unsigned),
            (3, 2, 1, 1, 1)
        );
        assert_eq!(c.dropped(), 5);
    }

    /// The stream's last timestamp moves with every frame accepted, so a replay of any
    /// accepted frame is dropped, the latest one included, not only a replay of the
    /// stream's first (spec, "Timestamp Handling": each must be greater than the last).
    #[test]
    fn every_accepted_frame_moves_its_streams_timestamp() {
        let local = 100_000_000;
        let mut gcs = Signer::new(key(), 0);
        let mut v = Verifier::new(key());
        let frames: Vec<Vec<u8>> = (0..3).map(|k| signed(&mut gcs, k as f32, local)).collect();
        for f in &frames {
            assert_eq!(v.check(f, local), Verdict::Accepted);
        }
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(v.check(f, local), Verdict::Replayed, "frame {k} again");
        }
    }

    #[test]
    fn new_streams_beyond_the_table_are_dropped() {
        let mut v = Verifier::new(key());
        for link in 0..=MAX_STREAMS as u8 {
            let f = signed(&mut Signer::new(key(), link), 1.0, 1_000);
            let want = if (link as usize) < MAX_STREAMS {
                Verdict::Accepted
            } else {
                Verdict::TooManyStreams
            };
            assert_eq!(v.check(&f, 1_000), want, "link {link}");
        }
    }

    #[test]
    fn only_the_loopback_address_itself_needs_no_key() {
        let gcs = |s: &str| s.parse::<SocketAddr>().unwrap();
        let lo = IpAddr::V4(Ipv4Addr::LOCALHOST);
        assert!(check_exposure(lo, gcs("127.0.0.1:14550"), false, false).is_ok());
        assert!(check_exposure("::1".parse().unwrap(), gcs("[::1]:14550"), false, false).is_ok());
        for (local, remote) in [
            ("127.0.0.2", "127.0.0.1:14550"),
            ("127.0.0.1", "127.0.0.2:14550"),
            ("0.0.0.0", "127.0.0.1:14550"),
            ("192.168.1.5", "192.168.1.9:14550"),
            ("::", "[::1]:14550"),
        ] {
            let ip: IpAddr = local.parse().unwrap();
            let e = check_exposure(ip, gcs(remote), false, false).unwrap_err();
            assert!(
                e.contains("--gcs-key") && e.contains("--gcs-insecure"),
                "{e}"
            );
            assert!(check_exposure(ip, gcs(remote), true, false).is_ok());
            assert!(check_exposure(ip, gcs(remote), false, true).is_ok());
        }
    }
}
