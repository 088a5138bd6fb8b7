//! One recording of one vehicle: the static scene (view coordinates, ground, home, the
//! vehicle's hull and arms, the series' names, the layout) once, then each [`Sample`] and
//! [`Event`] at its time on the `sim_time` timeline ([`super::paths`] says where each goes).
//!
//! May use: [`crate::airframe`], [`crate::frames`], [`crate::sim`] (samples, events) and
//! the rest of [`crate::view`]; runs on the view's own thread, never in the plant's loop.

use super::blueprint::{self, TIMELINE};
use super::geometry::Geometry;
use super::paths::Paths;
use crate::airframe::Vehicle;
use crate::frames::Vec3;
use crate::sim::{Event, Sample, Stop};
use rerun::components::{FillMode, TextLogLevel};
use rerun::datatypes::Quaternion;
use rerun::{
    Arrows3D, Boxes3D, Color, Ellipsoids3D, LineStrips3D, Points3D, RecordingStream,
    RecordingStreamResult, Scalars, SeriesLines, TextLog, Transform3D, ViewCoordinates,
};

/// The colours, RGBA: the hull light grey, surfaces orange, rotor discs translucent blue,
/// thrust red, the trajectory yellow (tools/rrd_screenshot.py looks for the vehicle's).
const HULL: u32 = 0xCDCDD7FF;
const SURFACE: u32 = 0xFF961EFF;
const ROTOR: u32 = 0x5AAAFFB4;
const THRUST: u32 = 0xEB3C32FF;
const TRAJECTORY: u32 = 0xFADC3CFF;

fn colour(rgba: u32) -> Color {
    Color::from_u32(rgba)
}

/// What a recording needs to know of the vehicle besides its samples.
#[derive(Clone, Debug)]
pub struct Scene {
    pub paths: Paths,
    pub geometry: Geometry,
    /// `[[surfaces]]` names, then `[[propulsors]]` names.
    pub surface_names: Vec<String>,
    pub propulsor_names: Vec<String>,
    /// The vehicle, for its arms and a crash's one-line description (None: a log of an
    /// unknown vehicle, drawn as a plain box).
    pub vehicle: Option<Vehicle>,
}

impl Scene {
    pub fn of(vehicle: &Vehicle) -> Scene {
        Scene {
            paths: Paths::of(&vehicle.name),
            geometry: Geometry::of(vehicle),
            surface_names: vehicle
                .actuators
                .surfaces()
                .iter()
                .map(|s| s.name.clone())
                .collect(),
            propulsor_names: vehicle.propulsors.iter().map(|p| p.name.clone()).collect(),
            vehicle: Some(vehicle.clone()),
        }
    }

    /// A vehicle known by its name alone: a 1 m box, no effectors.
    pub fn plain(name: &str) -> Scene {
        Scene {
            paths: Paths::of(name),
            geometry: Geometry::plain(1.0),
            surface_names: Vec::new(),
            propulsor_names: Vec::new(),
            vehicle: None,
        }
    }
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn quaternion(q: &nalgebra::UnitQuaternion<f64>) -> Quaternion {
    Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// The rotation that turns body z onto `axis` (a rotor disc lies in the body's x-y plane).
fn disc_rotation(axis: &Vec3) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::rotation_between(&Vec3::z(), axis).unwrap_or_else(|| {
        nalgebra::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
    })
}

/// One recording (module documentation).
pub struct Recording {
    rec: RecordingStream,
    scene: Scene,
    last_ned: Option<[f64; 3]>,
    samples: u64,
}

impl Recording {
    /// Start a recording of `scene` on `rec`: the static scene (the layout goes with the
    /// first sample, whose pose places the 3-D view's eye).
    pub fn new(rec: RecordingStream, scene: Scene) -> RecordingStreamResult<Recording> {
        let r = Recording {
            rec,
            scene,
            last_ned: None,
            samples: 0,
        };
        r.statics()?;
        Ok(r)
    }

    /// Samples recorded.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The largest step count seen: 0 while only initial conditions were recorded.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    fn statics(&self) -> RecordingStreamResult<()> {
        let rec = &self.rec;
        let p = &self.scene.paths;
        let g = &self.scene.geometry;
        rec.log_static("/", &ViewCoordinates::FRD())?;
        let half = (200.0 * g.length_m).clamp(100.0, 5000.0) as f32;
        rec.log_static(
            "/world/ground",
            &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, 0.0]], [[half, half, 0.0]])
                .with_colors([Color::from_unmultiplied_rgba(70, 110, 60, 160)])
                .with_fill_mode(FillMode::Solid),
        )?;
        rec.log_static(
            "/world/home",
            &Points3D::new([[0.0f32, 0.0, 0.0]])
                .with_radii([(0.05 * g.length_m).max(0.05) as f32])
                .with_labels(["home"]),
        )?;
        rec.log_static(
            p.on_body("hull"),
            &Boxes3D::from_centers_and_half_sizes(
                g.hull
                    .iter()
                    .map(|h| f32s([h.center_b.x, h.center_b.y, h.center_b.z])),
                g.hull
                    .iter()
                    .map(|h| f32s([h.half_size.x, h.half_size.y, h.half_size.z])),
            )
            .with_colors([colour(HULL)])
            .with_fill_mode(FillMode::Solid),
        )?;
        if let Some(v) = &self.scene.vehicle
            && !v.propulsors.is_empty()
        {
            rec.log_static(
                p.on_body("arms"),
                &LineStrips3D::new(v.propulsors.iter().map(|q| {
                    [
                        [0.0f32; 3],
                        f32s([q.position_b.x, q.position_b.y, q.position_b.z]),
                    ]
                }))
                .with_colors([colour(HULL)]),
            )?;
        }
        let names = |path: String, names: Vec<String>| {
            rec.log_static(path, &SeriesLines::new().with_names(names))
        };
        let deg = |n: &[&str]| n.iter().map(|s| format!("{s} (deg)")).collect::<Vec<_>>();
        names(p.series("attitude"), deg(&["phi", "theta", "psi"]))?;
        names(
            p.series("rates"),
            vec!["p (deg/s)".into(), "q (deg/s)".into(), "r (deg/s)".into()],
        )?;
        names(p.series("angles"), deg(&["alpha", "beta"]))?;
        names(
            p.series("position"),
            vec!["north (m)".into(), "east (m)".into(), "down (m)".into()],
        )?;
        names(
            p.series("quaternion"),
            ["q0", "q1", "q2", "q3"].map(String::from).to_vec(),
        )?;
        let surfaces = self
            .scene
            .surface_names
            .iter()
            .map(|s| format!("{s} (deg)"))
            .collect();
        names(p.series("surfaces"), surfaces)?;
        names(p.series("motors"), self.scene.propulsor_names.clone())?;
        let thrust = self
            .scene
            .propulsor_names
            .iter()
            .map(|s| format!("{s} (N)"))
            .collect();
        names(p.series("thrust"), thrust)?;
        Ok(())
    }

    /// One sample at its time.
    pub fn sample(&mut self, s: &Sample) -> RecordingStreamResult<()> {
        let rec = &self.rec;
        let p = &self.scene.paths;
        rec.set_duration_secs(TIMELINE, s.t_s);
        if self.samples == 0 {
            let finite_or = |x: f64, or: f64| if x.is_finite() { x } else { or };
            let eye = blueprint::Eye {
                ned_m: s.ned_m.map(|x| finite_or(x, 0.0)),
                psi_rad: finite_or(s.euler_rad[2], 0.0),
                length_m: self.scene.geometry.length_m,
            };
            blueprint::send(rec, p, &eye)?;
        }
        self.samples += 1;
        if finite(&s.ned_m) && finite(&s.q_wxyz) {
            let [w, x, y, z] = s.q_wxyz;
            rec.log(
                p.body.as_str(),
                &Transform3D::from_translation_rotation(
                    f32s(s.ned_m),
                    Quaternion::from_xyzw([x as f32, y as f32, z as f32, w as f32]),
                ),
            )?;
            rec.log(p.series("position"), &Scalars::new(s.ned_m))?;
            rec.log(p.series("quaternion"), &Scalars::new(s.q_wxyz))?;
            if let Some(last) = self.last_ned {
                rec.log(
                    p.trajectory.as_str(),
                    &LineStrips3D::new([[f32s(last), f32s(s.ned_m)]])
                        .with_colors([colour(TRAJECTORY)]),
                )?;
            }
            self.last_ned = Some(s.ned_m);
        }
        self.effectors(s)?;
        self.air(s)?;
        let series = |leaf: &str, v: f64| -> RecordingStreamResult<()> {
            if v.is_finite() {
                rec.log(p.series(leaf), &Scalars::single(v))?;
            }
            Ok(())
        };
        series("altitude/true", s.alt_m)?;
        series("altitude/gps", s.gps_alt_m)?;
        series("altitude/baro", s.baro_alt_m)?;
        series("airspeed/tas", s.tas_mps)?;
        if finite(&s.gps_ned_m) {
            rec.log(
                p.at("gps"),
                &Points3D::new([f32s(s.gps_ned_m)])
                    .with_colors([Color::from_rgb(230, 80, 230)])
                    .with_radii([(0.04 * self.scene.geometry.length_m).max(0.03) as f32]),
            )?;
        }
        Ok(())
    }

    /// Attitude, rates, air data, wind.
    fn air(&self, s: &Sample) -> RecordingStreamResult<()> {
        let rec = &self.rec;
        let p = &self.scene.paths;
        let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<f64>>();
        if finite(&s.euler_rad) {
            rec.log(p.series("attitude"), &Scalars::new(deg(&s.euler_rad)))?;
        }
        if finite(&s.omega_b_rps) {
            rec.log(p.series("rates"), &Scalars::new(deg(&s.omega_b_rps)))?;
        }
        if finite(&[s.alpha_rad, s.beta_rad]) {
            rec.log(
                p.series("angles"),
                &Scalars::new(deg(&[s.alpha_rad, s.beta_rad])),
            )?;
        }
        if finite(&s.wind_ned_mps) {
            let [n, e, d] = s.wind_ned_mps;
            rec.log(p.series("wind/north"), &Scalars::single(n))?;
            rec.log(p.series("wind/east"), &Scalars::single(e))?;
            rec.log(p.series("wind/down"), &Scalars::single(d))?;
            if finite(&s.ned_m) {
                // all of it cyan, its mean dark blue
                let mut vectors = vec![f32s(s.wind_ned_mps)];
                let mut colors = vec![Color::from_rgb(60, 220, 230)];
                if finite(&s.wind_mean_ned_mps) {
                    vectors.push(f32s(s.wind_mean_ned_mps));
                    colors.push(Color::from_rgb(30, 120, 200));
                }
                let origin = f32s(s.ned_m);
                rec.log(
                    p.at("wind"),
                    &Arrows3D::from_vectors(vectors.clone())
                        .with_origins(vectors.iter().map(|_| origin))
                        .with_colors(colors),
                )?;
            }
        }
        if finite(&s.wind_mean_ned_mps) {
            let [n, e, _] = s.wind_mean_ned_mps;
            rec.log(p.series("wind/mean_speed"), &Scalars::single(n.hypot(e)))?;
        }
        Ok(())
    }

    /// Surfaces, rotors, thrust arrows, and their series.
    fn effectors(&self, s: &Sample) -> RecordingStreamResult<()> {
        let rec = &self.rec;
        let p = &self.scene.paths;
        let g = &self.scene.geometry;
        let e = &s.effectors;
        let deflections = &e.surface_rad[..e.surfaces];
        if !deflections.is_empty() && finite(deflections) {
            rec.log(
                p.series("surfaces"),
                &Scalars::new(deflections.iter().map(|d| d.to_degrees())),
            )?;
            let shapes: Vec<_> = g
                .surfaces
                .iter()
                .filter(|sh| sh.index < e.surfaces)
                .collect();
            if !shapes.is_empty() {
                let poses: Vec<(Vec3, Vec3, f64)> = shapes
                    .iter()
                    .map(|sh| sh.pose(deflections[sh.index]))
                    .collect();
                rec.log(
                    p.on_body("surfaces"),
                    &Boxes3D::from_centers_and_half_sizes(
                        poses.iter().map(|(c, _, _)| f32s([c.x, c.y, c.z])),
                        shapes.iter().map(|sh| {
                            let h = sh.half_size();
                            f32s([h.x, h.y, h.z])
                        }),
                    )
                    .with_quaternions(poses.iter().map(|(_, n, a)| {
                        quaternion(&nalgebra::UnitQuaternion::from_axis_angle(
                            &nalgebra::Unit::new_normalize(*n),
                            *a,
                        ))
                    }))
                    .with_colors([colour(SURFACE)])
                    .with_fill_mode(FillMode::Solid),
                )?;
            }
        }
        let n = e.propulsors;
        if n == 0 {
            return Ok(());
        }
        if finite(&e.command[..n]) {
            rec.log(
                p.series("motors"),
                &Scalars::new(e.command[..n].iter().copied()),
            )?;
        }
        let posed = (0..n).all(|i| finite(&e.position_b_m[i]) && finite(&e.axis_b[i]));
        if posed {
            let radius = |i: usize| g.rotor_radius_m.get(i).copied().unwrap_or(0.1);
            rec.log(
                p.on_body("rotors"),
                &Ellipsoids3D::from_centers_and_half_sizes(
                    (0..n).map(|i| f32s(e.position_b_m[i])),
                    (0..n).map(|i| {
                        let r = radius(i) as f32;
                        [r, r, 0.03 * r]
                    }),
                )
                .with_quaternions((0..n).map(|i| {
                    let [x, y, z] = e.axis_b[i];
                    quaternion(&disc_rotation(&Vec3::new(x, y, z)))
                }))
                .with_colors([colour(ROTOR)])
                .with_fill_mode(FillMode::Solid),
            )?;
        }
        if posed && finite(&e.thrust_n[..n]) {
            rec.log(
                p.series("thrust"),
                &Scalars::new(e.thrust_n[..n].iter().copied()),
            )?;
            let k = g.thrust_scale_m_per_n;
            rec.log(
                p.on_body("thrust"),
                &Arrows3D::from_vectors((0..n).map(|i| {
                    let [x, y, z] = e.axis_b[i];
                    f32s([
                        x * e.thrust_n[i] * k,
                        y * e.thrust_n[i] * k,
                        z * e.thrust_n[i] * k,
                    ])
                }))
                .with_origins((0..n).map(|i| f32s(e.position_b_m[i])))
                .with_colors([colour(THRUST)]),
            )?;
        }
        Ok(())
    }

    /// A text event at `t_s`.
    pub fn note(&self, t_s: f64, level: &str, text: &str) -> RecordingStreamResult<()> {
        self.rec.set_duration_secs(TIMELINE, t_s);
        self.rec.log(
            self.scene.paths.events.as_str(),
            &TextLog::new(text).with_level(TextLogLevel::from(level)),
        )
    }

    /// An event at `t_s`, as text.
    pub fn event(&self, t_s: f64, e: &Event) -> RecordingStreamResult<()> {
        match e {
            Event::Param(c) => self.note(
                t_s,
                TextLogLevel::INFO,
                &format!("{} = {} ({})", c.param.name(), c.value, c.source),
            ),
            Event::Connected { session } => self.note(
                t_s,
                TextLogLevel::INFO,
                &format!("autopilot connected (session {session})"),
            ),
            Event::Disconnected { session } => self.note(
                t_s,
                TextLogLevel::WARN,
                &format!("autopilot disconnected (session {session})"),
            ),
            Event::Reset => self.note(t_s, TextLogLevel::INFO, "back to the start"),
            Event::Stopped(Stop::Crashed { reason, .. }) => {
                let ground = self.scene.vehicle.as_ref().and_then(|v| v.ground.as_ref());
                let what = match ground {
                    Some(g) => g.crash_message(reason),
                    None => format!("{reason:?}"),
                };
                self.note(t_s, TextLogLevel::CRITICAL, &format!("CRASHED: {what}"))
            }
            Event::Stopped(Stop::Diverged { .. }) => self.note(
                t_s,
                TextLogLevel::CRITICAL,
                "DIVERGED: the state is no longer finite",
            ),
        }
    }
}
