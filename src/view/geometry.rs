//! The shape a viewer draws of a vehicle, built from its airframe file: plates and boxes in
//! body FRD about the CG, m. The airframe files carry no drawing, so the shape is
//! derived from what they do give (our choices, not a source's):
//!
//! * the reference length `L`: 0.75 of the wing span `b_ref_m` (the Cessna 172's 8.28 m
//!   over 10.97 m); without a span, the largest extent of the propulsors from the CG
//!   times 2.4 (a quad-X's body and arms); with neither, the length of the body below;
//! * the fuselage: a box `L` long, `L/8` wide and high; a vehicle with neither span nor
//!   propulsors (the NESC sphere and brick) is the uniform box of its mass and inertia
//!   (`a_x^2 = 6 (Iyy + Izz - Ixx) / m` and so on, the sides of the box with those
//!   moments);
//! * the wing: a plate of the span and the mean chord `s_ref / b_ref` at the CG;
//! * the tail: a horizontal plate of 0.36 `b` and 0.6 chord 0.42 `L` behind the CG when a
//!   surface moves pitch alone (elevator, stabilator), a fin of 0.16 `b` above it when
//!   one moves yaw (rudder);
//! * each control surface ([`crate::airframe::Vehicle`]'s `[[surfaces]]` with an
//!   aerodynamic mix) a plate a quarter of its carrier's chord, hinged at the carrier's
//!   trailing edge and turned by its deflection (positive trailing edge down, a rudder's
//!   trailing edge left, [`crate::actuators`]): ailerons and elevons on the outer wing,
//!   flaps on the inner, on the side its name says (`left`, `right`); elevators on the
//!   tail, rudders on the fin. A servo with no mix (a tilt servo) turns its rotor instead;
//! * each propulsor a disc at its position, normal to its thrust axis (both turned by its
//!   tilt servo, [`crate::sim::World::propulsor_poses`]), of radius 0.45 of the distance to
//!   the nearest other propulsor (0.15 `L` for a single one), with an arm from the CG;
//! * thrust arrows `L / (m g)` long per newton: a hover's thrust, summed, is one `L`.
//!
//! May use: [`crate::airframe`] (the vehicle) and [`crate::frames`]; nothing else of the
//! crate.

use crate::airframe::Vehicle;
use crate::frames::Vec3;

/// A box in body FRD: centre, half sizes, m.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    pub name: String,
    pub center_b: Vec3,
    pub half_size: Vec3,
}

/// A control surface: its plate hinged on a line, turned by its deflection.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceShape {
    /// Index in the airframe's `[[surfaces]]` (and in a sample's deflections).
    pub index: usize,
    pub name: String,
    /// The middle of the hinge line, body FRD, m.
    pub hinge_b: Vec3,
    /// The hinge direction: +y (body right) for surfaces on a wing or tail, so that a
    /// positive angle puts the trailing edge down; +z (down) for a rudder, trailing edge
    /// left.
    pub hinge_axis_b: Vec3,
    /// Chord (behind the hinge), span along the hinge, thickness, m.
    pub chord_m: f64,
    pub span_m: f64,
}

impl SurfaceShape {
    /// Centre and rotation (axis, angle) of the plate at deflection `delta_rad`.
    pub fn pose(&self, delta_rad: f64) -> (Vec3, Vec3, f64) {
        let n = self.hinge_axis_b;
        let rot =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(n), delta_rad);
        let centre = self.hinge_b + rot * Vec3::new(-0.5 * self.chord_m, 0.0, 0.0);
        (centre, n, delta_rad)
    }

    /// Half sizes of the plate in its own (unturned) axes.
    pub fn half_size(&self) -> Vec3 {
        let t = 0.04 * self.chord_m;
        if self.hinge_axis_b.z.abs() > 0.5 {
            Vec3::new(0.5 * self.chord_m, t, 0.5 * self.span_m)
        } else {
            Vec3::new(0.5 * self.chord_m, 0.5 * self.span_m, t)
        }
    }
}

/// The drawing of a vehicle (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// The reference length `L`, m.
    pub length_m: f64,
    /// Fuselage, wing and tail: fixed to the body.
    pub hull: Vec<Plate>,
    pub surfaces: Vec<SurfaceShape>,
    /// Each propulsor's disc radius, m, in the airframe's order.
    pub rotor_radius_m: Vec<f64>,
    /// Arrow length per newton of thrust, m/N.
    pub thrust_scale_m_per_n: f64,
}

/// Pitch-only, yaw-only and roll columns of a surface's mix ([aileron, elevator, rudder,
/// flap, stabilator]).
fn role(mix: &[f64; 5]) -> Role {
    let [ail, elev, rud, flap, stab] = mix.map(|m| m != 0.0);
    if ail && !rud {
        Role::OuterWing
    } else if flap && !ail {
        Role::InnerWing
    } else if (elev || stab) && !rud {
        Role::Tail
    } else if rud && !(elev || stab) {
        Role::Fin
    } else if rud {
        Role::Tail // a ruddervator
    } else {
        Role::None
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    OuterWing,
    InnerWing,
    Tail,
    Fin,
    None,
}

/// -1 for a surface whose name says left, +1 right, 0 neither.
fn side(name: &str) -> f64 {
    let n = name.to_ascii_lowercase();
    if n.contains("left") {
        -1.0
    } else if n.contains("right") {
        1.0
    } else {
        0.0
    }
}

impl Geometry {
    /// The drawing of `vehicle` (module documentation).
    pub fn of(vehicle: &Vehicle) -> Geometry {
        let span = vehicle.aero.as_ref().and_then(|a| a.b_ref_m());
        let chord = match (&vehicle.aero, span) {
            (Some(a), Some(b)) => Some(a.s_ref_m2() / b),
            _ => None,
        };
        let reach = vehicle
            .propulsors
            .iter()
            .map(|p| p.position_b.x.abs().max(p.position_b.y.abs()))
            .fold(0.0_f64, f64::max);
        let m = vehicle.mass.mass_kg;
        let box_sides = inertia_box(vehicle);
        let length_m = match span {
            Some(b) => 0.75 * b,
            None if reach > 0.0 => 2.4 * reach,
            None => box_sides.x.max(box_sides.y).max(box_sides.z),
        };
        let l = length_m;
        let mut hull = Vec::new();
        if span.is_none() && reach == 0.0 {
            hull.push(Plate {
                name: "body".into(),
                center_b: Vec3::zeros(),
                half_size: box_sides * 0.5,
            });
        } else {
            let w = if span.is_some() { l / 8.0 } else { l / 5.0 };
            hull.push(Plate {
                name: "fuselage".into(),
                center_b: Vec3::zeros(),
                half_size: Vec3::new(0.5 * l, 0.5 * w, 0.5 * w),
            });
        }
        let mut surfaces = Vec::new();
        let tail_x = -0.42 * l;
        if let (Some(b), Some(c)) = (span, chord) {
            hull.push(Plate {
                name: "wing".into(),
                center_b: Vec3::zeros(),
                half_size: Vec3::new(0.5 * c, 0.5 * b, 0.03 * c),
            });
            let roles: Vec<Role> = vehicle
                .actuators
                .surfaces()
                .iter()
                .map(|s| role(&s.mix))
                .collect();
            let tail_c = 0.6 * c;
            if roles.contains(&Role::Tail) {
                hull.push(Plate {
                    name: "tailplane".into(),
                    center_b: Vec3::new(tail_x, 0.0, 0.0),
                    half_size: Vec3::new(0.5 * tail_c, 0.18 * b, 0.03 * tail_c),
                });
            }
            if roles.contains(&Role::Fin) {
                hull.push(Plate {
                    name: "fin".into(),
                    center_b: Vec3::new(tail_x, 0.0, -0.08 * b),
                    half_size: Vec3::new(0.5 * tail_c, 0.03 * tail_c, 0.08 * b),
                });
            }
            for (index, (s, r)) in vehicle.actuators.surfaces().iter().zip(&roles).enumerate() {
                let y = side(&s.name);
                let y = if y == 0.0 { 1.0 } else { y };
                let (carrier_c, x, centre_y, length, axis) = match r {
                    Role::OuterWing => (c, 0.0, y * 0.375 * b, 0.2 * b, Vec3::y()),
                    Role::InnerWing => (c, 0.0, y * 0.17 * b, 0.16 * b, Vec3::y()),
                    Role::Tail => (
                        tail_c,
                        tail_x,
                        side(&s.name) * 0.09 * b,
                        0.36 * b,
                        Vec3::y(),
                    ),
                    Role::Fin => (tail_c, tail_x, 0.0, 0.16 * b, Vec3::z()),
                    Role::None => continue,
                };
                let length = if *r == Role::Tail && side(&s.name) != 0.0 {
                    0.18 * b
                } else {
                    length
                };
                let z = if *r == Role::Fin { -0.08 * b } else { 0.0 };
                surfaces.push(SurfaceShape {
                    index,
                    name: s.name.clone(),
                    hinge_b: Vec3::new(x - 0.5 * carrier_c, centre_y, z),
                    hinge_axis_b: axis,
                    chord_m: 0.25 * carrier_c,
                    span_m: length,
                });
            }
        }
        let rotor_radius_m = rotor_radii(vehicle, l);
        let weight = m * 9.80665;
        Geometry {
            length_m,
            hull,
            surfaces,
            rotor_radius_m,
            thrust_scale_m_per_n: if weight > 0.0 { l / weight } else { 0.0 },
        }
    }
}

impl Geometry {
    /// A box `length_m` long (a vehicle whose airframe is unknown).
    pub fn plain(length_m: f64) -> Geometry {
        Geometry {
            length_m,
            hull: vec![Plate {
                name: "body".into(),
                center_b: Vec3::zeros(),
                half_size: Vec3::new(0.5, 0.25, 0.1) * length_m,
            }],
            surfaces: Vec::new(),
            rotor_radius_m: Vec::new(),
            thrust_scale_m_per_n: 0.0,
        }
    }
}

/// The sides of the uniform box with the vehicle's mass and principal moments of
/// inertia: `I_x = m (b^2 + c^2) / 12`, ..., so `a^2 = 6 (I_y + I_z - I_x) / m`.
fn inertia_box(vehicle: &Vehicle) -> Vec3 {
    let i = vehicle.mass.inertia_kgm2;
    let m = vehicle.mass.mass_kg.max(1e-9);
    let (ix, iy, iz) = (i[(0, 0)], i[(1, 1)], i[(2, 2)]);
    let side = |a: f64| (6.0 * a / m).max(1e-6).sqrt();
    Vec3::new(side(iy + iz - ix), side(ix + iz - iy), side(ix + iy - iz))
}

/// 0.45 of the distance to the nearest other propulsor; 0.15 `l` for a single one.
fn rotor_radii(vehicle: &Vehicle, l: f64) -> Vec<f64> {
    let ps = &vehicle.propulsors;
    ps.iter()
        .enumerate()
        .map(|(i, p)| {
            let nearest = ps
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| (q.position_b - p.position_b).norm())
                .filter(|d| *d > 1e-6)
                .fold(f64::INFINITY, f64::min);
            if nearest.is_finite() {
                (0.45 * nearest).min(0.15 * l.max(nearest))
            } else {
                0.15 * l
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn built_in(name: &str) -> Vehicle {
        crate::airframe::resolve(name, std::path::Path::new(".")).expect("built in")
    }

    /// The Cessna 172: 10.912 m span, so an 8.18 m fuselage (the aircraft's is 8.28 m); a
    /// tailplane and a fin, each surface on its carrier, ailerons on opposite sides.
    #[test]
    fn a_fixed_wing_gets_a_fuselage_wing_tail_and_its_surfaces() {
        let g = Geometry::of(&built_in("cessna172"));
        assert!((g.length_m - 0.75 * 10.912).abs() < 1e-9);
        let names: Vec<&str> = g.hull.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["fuselage", "wing", "tailplane", "fin"]);
        assert!(!g.surfaces.is_empty());
        for s in &g.surfaces {
            assert!(s.hinge_b.x < 0.0, "{} hinged behind the CG", s.name);
        }
    }

    /// A quad-X: no wing; its rotors 0.45 of their spacing, arrows one length per weight.
    #[test]
    fn a_multirotor_gets_a_body_and_a_disc_per_rotor() {
        let v = built_in("quadx");
        let g = Geometry::of(&v);
        assert_eq!(g.hull.len(), 1);
        assert_eq!(g.rotor_radius_m.len(), 4);
        assert!(g.rotor_radius_m.iter().all(|r| *r > 0.05 && *r < 0.2));
        let weight = v.mass.mass_kg * 9.80665;
        assert!((g.thrust_scale_m_per_n * weight - g.length_m).abs() < 1e-9);
    }

    /// A plate turned by +0.2 rad about +y puts its trailing edge down (+z, FRD).
    #[test]
    fn a_positive_deflection_puts_the_trailing_edge_down() {
        let s = SurfaceShape {
            index: 0,
            name: "elevator".into(),
            hinge_b: Vec3::zeros(),
            hinge_axis_b: Vec3::y(),
            chord_m: 1.0,
            span_m: 1.0,
        };
        let (centre, _, _) = s.pose(0.2);
        assert!(centre.z > 0.09 && centre.x < 0.0);
    }

    /// The NESC sphere (no aero span, no propulsors) is the box of its inertia: equal sides.
    #[test]
    fn a_vehicle_without_span_or_propulsors_is_its_inertia_box() {
        let g = Geometry::of(&built_in("sphere"));
        let h = g.hull[0].half_size;
        assert!((h.x - h.y).abs() < 1e-9 && (h.y - h.z).abs() < 1e-9 && h.x > 0.0);
    }
}
