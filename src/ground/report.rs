//! The ground's figures for `sixdof check`: per contact its stiffness, damping, friction,
//! and its load, compression and frequency at rest.
//!
//! May use: the validated model ([`super::GroundModel`]) and its rest pose; nothing above
//! physics.

use super::{ContactKind, G0_MPS2, GroundModel};

impl GroundModel {
    /// Per-contact figures for `sixdof check`: stiffness, damping, friction, and load,
    /// compression and frequency (from the weight share) at rest under standard gravity.
    pub fn report_into(&self, out: &mut String) {
        use std::fmt::Write;
        let pose = self.rest_pose(self.mass_kg, G0_MPS2);
        match &pose {
            Ok(p) => {
                let _ = writeln!(
                    out,
                    "ground: rests with CG {:.4} m above ground, pitch {:.3} deg, roll {:.3} deg",
                    p.height_agl_m,
                    p.pitch_rad.to_degrees(),
                    p.roll_rad.to_degrees()
                );
            }
            Err(e) => {
                let _ = writeln!(out, "ground: {}", e.message);
            }
        }
        for (i, c) in self.contacts.iter().enumerate() {
            let (load, d) = match &pose {
                Ok(p) => (p.normal_forces_n[i], p.compressions_m[i]),
                Err(_) => (0.0, 0.0),
            };
            let _ = write!(
                out,
                "  {} ({:?}): k {:.1} N/m, c {:.2} N s/m, mu_s {} mu_k {}",
                c.name,
                c.kind,
                c.stiffness_npm,
                c.damping_nspm,
                c.static_friction,
                c.dynamic_friction
            );
            if c.kind == ContactKind::Wheel {
                let _ = write!(
                    out,
                    " mu_r {} mu_b {}",
                    c.rolling_friction, c.brake_friction
                );
            }
            if load > 0.0 {
                let m_i = load / G0_MPS2;
                let wn = (c.stiffness_npm / m_i).sqrt();
                let _ = write!(
                    out,
                    "; at rest {:.2} N, {:.1} mm, w_n {:.1} rad/s (weight share)",
                    load,
                    d * 1e3,
                    wn
                );
            }
            let _ = writeln!(out);
        }
    }
}
