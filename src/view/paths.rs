//! The entity paths of a recording: everything of a vehicle under `/vehicle/<name>/`, so
//! that several vehicles share one recording; the ground and home under `/world/`.
//!
//! | path | what |
//! |---|---|
//! | `/` | the view coordinates: X north (forward), Y east (right), Z down (NED) |
//! | `/world/ground`, `/world/home` | the ground plane through home, home |
//! | `/vehicle/<name>/body` | the pose: translation NED from home, m; rotation body -> NED |
//! | `.../body/hull` | fuselage, wing, tail (body FRD) |
//! | `.../body/surfaces` | the control surfaces, each turned by its deflection |
//! | `.../body/rotors`, `.../body/arms` | a disc per propulsor (turned by its tilt servo), the arms |
//! | `.../body/thrust` | an arrow per propulsor, its length scaled by its thrust |
//! | `/vehicle/<name>/trajectory` | one segment per sample, NED |
//! | `/vehicle/<name>/wind` | the wind at the vehicle (all of it, and its mean), 1 m per m/s |
//! | `/vehicle/<name>/gps` | the GPS fix the autopilot is told, NED |
//! | `/vehicle/<name>/series/...` | time series ([`super::blueprint::SERIES`]; `position` NED m, `quaternion` q0..q3 in full precision) |
//! | `/vehicle/<name>/events` | parameter changes, the autopilot's sessions, crashes, divergence |
//!
//! May use: nothing of the crate.

/// The paths of one vehicle (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Paths {
    /// The vehicle's name as it appears in the paths.
    pub name: String,
    pub vehicle: String,
    pub body: String,
    pub trajectory: String,
    pub events: String,
}

/// A name as one entity path part: letters, digits, `_` and `-`; anything else `_`.
fn part(name: &str) -> String {
    let p: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if p.is_empty() { "vehicle".into() } else { p }
}

impl Paths {
    pub fn of(name: &str) -> Paths {
        let name = part(name);
        let vehicle = format!("/vehicle/{name}");
        Paths {
            body: format!("{vehicle}/body"),
            trajectory: format!("{vehicle}/trajectory"),
            events: format!("{vehicle}/events"),
            vehicle,
            name,
        }
    }

    /// `/vehicle/<name>/<leaf>`.
    pub fn at(&self, leaf: &str) -> String {
        format!("{}/{leaf}", self.vehicle)
    }

    /// `/vehicle/<name>/series/<leaf>`.
    pub fn series(&self, leaf: &str) -> String {
        format!("{}/series/{leaf}", self.vehicle)
    }

    /// `/vehicle/<name>/body/<leaf>`.
    pub fn on_body(&self, leaf: &str) -> String {
        format!("{}/{leaf}", self.body)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_becomes_one_path_part() {
        assert_eq!(Paths::of("quadx").body, "/vehicle/quadx/body");
        assert_eq!(Paths::of("my plane/2").vehicle, "/vehicle/my_plane_2");
        assert_eq!(Paths::of("").name, "vehicle");
    }
}
