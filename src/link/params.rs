//! The MAVLink parameter protocol for the simulation parameters ([`crate::sim::params`]):
//! the plant, on its ground-station link, answers PARAM_REQUEST_LIST, PARAM_REQUEST_READ and
//! PARAM_SET with PARAM_VALUE, as the protocol asks (mavlink.io, "Parameter Protocol"):
//!
//! * every value is sent as `MAV_PARAM_TYPE_REAL32`, with `param_count` the registry's size
//!   and `param_index` the parameter's place in it;
//! * PARAM_REQUEST_LIST: every parameter, in index order;
//! * PARAM_REQUEST_READ: by `param_index`, or by `param_id` when the index is -1; an unknown
//!   name or index gets a STATUSTEXT (and no PARAM_VALUE, so a GCS times out as with any
//!   vehicle);
//! * PARAM_SET: a known name with a value in range is applied from the next step and
//!   echoed in a PARAM_VALUE with the new value; an unknown name gets a STATUSTEXT, a value
//!   out of range (or not whole where the parameter is a flag, choice or mask) a STATUSTEXT
//!   and a PARAM_VALUE with the unchanged value, so the GCS shows what is in force.
//!
//! Requests are for us when `target_system` is the plant's system id (or 0, broadcast).
//! Pure: messages in, messages out.
//!
//! A STATUSTEXT longer than the field's 50 bytes is sent in chunks, as MAVLink 2 defines
//! them (common.xml STATUSTEXT `id`, `chunk_seq`): every chunk 50 bytes but the last, which
//! is shorter (an empty one when the text is a multiple of 50), all with the same non-zero
//! `id` and `chunk_seq` 0, 1, ...; a GCS that reassembles (MAVProxy, QGroundControl) shows
//! the whole text, never a cut word. A text that fits goes alone, with `id` 0.
//!
//! May use: [`crate::sim`] (the parameters and the world).

use crate::sim::params::{PARAMS, Param};
use crate::sim::{Source, World};
use mavlink::dialects::common::{
    MavMessage, MavParamType, MavSeverity, PARAM_VALUE_DATA, STATUSTEXT_DATA,
};

/// What the protocol handler counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ParamCounters {
    pub lists: u64,
    pub reads: u64,
    pub sets: u64,
    /// PARAM_SETs refused (unknown name, or a value out of range).
    pub refused: u64,
    /// STATUSTEXTs sent (a chunked one once); the next chunked one's `id` follows from it.
    pub texts: u64,
}

/// Answer a parameter message addressed to `system_id`; returns false for a message that is
/// not one of the protocol's (or not for us), which the caller handles or ignores.
pub fn on_message(
    world: &mut World,
    system_id: u8,
    message: &MavMessage,
    counters: &mut ParamCounters,
    out: &mut Vec<MavMessage>,
) -> bool {
    let for_us = |target: u8| target == 0 || target == system_id;
    match message {
        MavMessage::PARAM_REQUEST_LIST(r) if for_us(r.target_system) => {
            counters.lists += 1;
            out.extend(Param::all().map(|p| value(world, p)));
        }
        MavMessage::PARAM_REQUEST_READ(r) if for_us(r.target_system) => {
            counters.reads += 1;
            let name = id_str(r.param_id.as_ref());
            let p = if r.param_index >= 0 {
                Param::from_index(r.param_index as usize)
            } else {
                Param::from_name(name)
            };
            match p {
                Some(p) => out.push(value(world, p)),
                None if r.param_index >= 0 => statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("sixdof: no parameter index {}", r.param_index),
                    counters,
                    out,
                ),
                None => statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("sixdof: no parameter {name}"),
                    counters,
                    out,
                ),
            }
        }
        MavMessage::PARAM_SET(s) if for_us(s.target_system) => {
            counters.sets += 1;
            let name = id_str(s.param_id.as_ref());
            match world.set_param_by_name(name, f64::from(s.param_value), Source::Live) {
                Ok(p) => out.push(value(world, p)),
                Err(e) => {
                    counters.refused += 1;
                    tracing::warn!("PARAM_SET refused: {e}");
                    statustext(
                        MavSeverity::MAV_SEVERITY_ERROR,
                        &format!("sixdof: {e}"),
                        counters,
                        out,
                    );
                    if let Some(p) = Param::from_name(name) {
                        out.push(value(world, p));
                    }
                }
            }
        }
        _ => return false,
    }
    true
}

/// The PARAM_VALUE of a parameter now.
fn value(world: &World, p: Param) -> MavMessage {
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: world.param(p) as f32,
        param_count: PARAMS.len() as u16,
        param_index: p.index() as u16,
        param_id: p.name().into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

/// The STATUSTEXT field's size, bytes.
const TEXT_BYTES: usize = 50;

/// Queue `text` as STATUSTEXT: one message when it fits the field, else MAVLink 2 chunks
/// (module documentation). The text is ASCII in practice; a character that would straddle
/// a chunk's end is replaced by `?` so that every chunk but the last is 50 bytes.
pub fn statustext(
    severity: MavSeverity,
    text: &str,
    counters: &mut ParamCounters,
    out: &mut Vec<MavMessage>,
) {
    counters.texts += 1;
    let ascii: String = text
        .chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect();
    let message = |chunk: &str, id: u16, chunk_seq: u8| {
        MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: chunk.into(),
            id,
            chunk_seq,
        })
    };
    if ascii.len() <= TEXT_BYTES {
        out.push(message(&ascii, 0, 0));
        return;
    }
    // 1..=65535, a new one per chunked text
    let id = (counters.texts % u64::from(u16::MAX)) as u16 + 1;
    let chunks = ascii.len() / TEXT_BYTES + 1;
    for k in 0..chunks.min(256) {
        let start = (k * TEXT_BYTES).min(ascii.len());
        let end = (start + TEXT_BYTES).min(ascii.len());
        out.push(message(&ascii[start..end], id, k as u8));
    }
}

/// A `param_id`: up to 16 bytes, NUL-terminated when shorter; not UTF-8 reads as empty.
fn id_str(raw: &[u8]) -> &str {
    let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
    std::str::from_utf8(&raw[..end]).unwrap_or("")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::{RunConfig, world_for};
    use mavlink::dialects::common::{
        PARAM_REQUEST_LIST_DATA, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA,
    };

    fn world() -> World {
        world_for(&RunConfig::default()).expect("quadx at home")
    }

    fn values(out: &[MavMessage]) -> Vec<PARAM_VALUE_DATA> {
        out.iter()
            .filter_map(|m| match m {
                MavMessage::PARAM_VALUE(v) => Some(v.clone()),
                _ => None,
            })
            .collect()
    }

    fn set(name: &str, v: f32) -> MavMessage {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 200,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    /// A text longer than the field goes in MAVLink 2 chunks that reassemble to it: 50
    /// bytes each but the last, one non-zero id, chunk_seq from 0; a text of 50 bytes or
    /// fewer goes alone with id 0; a multiple of 50 ends with an empty chunk.
    #[test]
    fn long_statustexts_go_in_chunks_that_reassemble_to_the_whole_text() {
        let chunks = |text: &str, c: &mut ParamCounters| {
            let mut out = Vec::new();
            statustext(MavSeverity::MAV_SEVERITY_ERROR, text, c, &mut out);
            out.into_iter()
                .map(|m| match m {
                    MavMessage::STATUSTEXT(t) => t,
                    _ => panic!("only STATUSTEXT"),
                })
                .collect::<Vec<_>>()
        };
        let mut c = ParamCounters::default();
        let mut w = world();
        let mut out = Vec::new();
        on_message(&mut w, 200, &set("SIM_BOGUS", 1.0), &mut c, &mut out);
        assert!(
            matches!(&out[0], MavMessage::STATUSTEXT(t) if t.chunk_seq == 0 && t.id != 0),
            "the refusal of an unknown name is long, hence chunked: {:?}",
            out[0]
        );
        let text = format!(
            "sixdof: {}",
            w.set_param_by_name("SIM_BOGUS", 1.0, Source::Live)
                .unwrap_err()
        );
        assert!(text.len() > 50, "{text}");
        let parts = chunks(&text, &mut c);
        assert!(parts.len() >= 2);
        let ids: std::collections::BTreeSet<u16> = parts.iter().map(|t| t.id).collect();
        assert_eq!(ids.len(), 1);
        assert_ne!(parts[0].id, 0);
        let mut whole = String::new();
        for (k, t) in parts.iter().enumerate() {
            assert_eq!(t.chunk_seq as usize, k);
            let piece = t.text.to_str().unwrap();
            if k + 1 < parts.len() {
                assert_eq!(piece.len(), 50, "{piece:?}");
            } else {
                assert!(piece.len() < 50, "{piece:?}");
            }
            whole.push_str(piece);
        }
        assert_eq!(whole, text);
        let next = chunks(&text, &mut c);
        assert_ne!(next[0].id, parts[0].id, "a new id per text");
        let short = chunks("sixdof: no parameter SIM_X", &mut c);
        assert_eq!((short.len(), short[0].id, short[0].chunk_seq), (1, 0, 0));
        let hundred = chunks(&"x".repeat(100), &mut c);
        assert_eq!(hundred.len(), 3);
        assert_eq!(hundred[2].text.to_str().unwrap(), "");
    }

    /// The list is the registry: every index once, in order, with the count.
    #[test]
    fn a_list_request_sends_every_parameter_in_index_order() {
        let mut w = world();
        let mut out = Vec::new();
        let mut c = ParamCounters::default();
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 0,
            target_component: 0,
        });
        assert!(on_message(&mut w, 200, &list, &mut c, &mut out));
        let v = values(&out);
        assert_eq!(v.len(), PARAMS.len());
        for (i, p) in v.iter().enumerate() {
            assert_eq!(p.param_index as usize, i);
            assert_eq!(p.param_count as usize, PARAMS.len());
            assert_eq!(id_str(p.param_id.as_ref()), PARAMS[i].name);
        }
    }

    /// A set echoes the new value; an out-of-range one is refused, says why, and echoes the
    /// unchanged value; an unknown name gets only the STATUSTEXT.
    #[test]
    fn set_applies_or_refuses_and_says_so() {
        let mut w = world();
        let mut c = ParamCounters::default();
        let mut out = Vec::new();
        on_message(&mut w, 200, &set("SIM_WIND_SPD", 8.0), &mut c, &mut out);
        assert_eq!(values(&out)[0].param_value, 8.0);
        assert_eq!(w.param(Param::WindSpd), 8.0);

        out.clear();
        on_message(&mut w, 200, &set("SIM_WIND_TURB", 7.0), &mut c, &mut out);
        assert!(matches!(out[0], MavMessage::STATUSTEXT(_)));
        assert_eq!(values(&out)[0].param_value, 0.0, "unchanged");
        assert_eq!(w.param(Param::WindTurb), 0.0);

        out.clear();
        on_message(&mut w, 200, &set("SIM_NO_SUCH", 1.0), &mut c, &mut out);
        assert!(!out.is_empty());
        assert!(
            out.iter().all(|m| matches!(m, MavMessage::STATUSTEXT(_))),
            "only the refusal (in chunks), no PARAM_VALUE: {out:?}"
        );
        assert_eq!(c.refused, 2);
    }

    /// A read by index and a read by name (index -1) give the same parameter; a request
    /// for another system is not ours.
    #[test]
    fn read_by_index_or_name_and_only_for_us() {
        let mut w = world();
        let mut c = ParamCounters::default();
        let mut out = Vec::new();
        let read = |i: i16, name: &str, target: u8| {
            MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                param_index: i,
                target_system: target,
                target_component: 1,
                param_id: name.into(),
            })
        };
        let gps = Param::GpsDisable.index() as i16;
        on_message(&mut w, 200, &read(gps, "", 200), &mut c, &mut out);
        on_message(
            &mut w,
            200,
            &read(-1, "SIM_GPS_DISABLE", 200),
            &mut c,
            &mut out,
        );
        let v = values(&out);
        assert_eq!(v.len(), 2);
        assert_eq!(v[0], v[1]);
        assert!(!on_message(&mut w, 200, &read(0, "", 1), &mut c, &mut out));
    }
}
