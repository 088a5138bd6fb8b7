//! Crash detection: a contact hitting the ground faster than the sink rate limit, a ground
//! load factor beyond its limit, the CG below the ground, or a non-finite state; and the
//! one-line message that reports it.
//!
//! May use: the validated model ([`super::GroundModel`]) and the contact output
//! ([`super::GroundOutput`]); nothing above physics.

use super::{G0_MPS2, GroundModel, GroundOutput};

/// Why the vehicle crashed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CrashReason {
    /// Contact `contact` (index into [`GroundModel::contacts`]) hit the ground too fast.
    SinkRate {
        contact: usize,
        sink_rate_mps: f64,
        limit_mps: f64,
    },
    /// The ground reaction exceeded the load factor limit.
    LoadFactor { load_factor: f64, limit: f64 },
    /// The CG is below the ground: the airframe itself is in the ground.
    BelowGround { height_agl_m: f64 },
    /// The state was not finite.
    NonFinite,
}

impl GroundModel {
    /// A crash, if the output shows one (module documentation): a contact in the ground
    /// moving down faster than the sink rate limit, a ground load factor beyond the limit,
    /// the CG below the ground, or a non-finite state.
    pub fn impact(&self, out: &GroundOutput) -> Option<CrashReason> {
        if !out.valid {
            return Some(CrashReason::NonFinite);
        }
        if out.height_agl_m < 0.0 {
            return Some(CrashReason::BelowGround {
                height_agl_m: out.height_agl_m,
            });
        }
        for (i, c) in out.contacts[..out.count].iter().enumerate() {
            let current = if c.touching { c.sink_rate_mps } else { 0.0 };
            let sink_rate_mps = current.max(c.touchdown_sink_rate_mps);
            if sink_rate_mps > self.crash_sink_rate_mps {
                return Some(CrashReason::SinkRate {
                    contact: i,
                    sink_rate_mps,
                    limit_mps: self.crash_sink_rate_mps,
                });
            }
        }
        if let Some(limit) = self.max_load_factor {
            let load_factor = out.total_normal_force_n / (self.mass_kg * G0_MPS2);
            if load_factor > limit {
                return Some(CrashReason::LoadFactor { load_factor, limit });
            }
        }
        None
    }

    /// One line describing a crash, for the one-time report.
    pub fn crash_message(&self, reason: &CrashReason) -> String {
        match *reason {
            CrashReason::SinkRate {
                contact,
                sink_rate_mps,
                limit_mps,
            } => {
                let name = self
                    .contacts
                    .get(contact)
                    .map(|c| c.name.as_str())
                    .unwrap_or("?");
                format!(
                    "contact `{name}` hit the ground sinking at {sink_rate_mps:.2} m/s \
                     (limit {limit_mps:.2} m/s)"
                )
            }
            CrashReason::LoadFactor { load_factor, limit } => {
                format!("ground load factor {load_factor:.1} g exceeds the limit {limit:.1} g")
            }
            CrashReason::BelowGround { height_agl_m } => format!(
                "the airframe is in the ground (CG {:.3} m below it)",
                -height_agl_m
            ),
            CrashReason::NonFinite => "the state is not finite".to_string(),
        }
    }
}
