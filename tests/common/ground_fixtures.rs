//! The vehicles and the integrator the ground-contact tests (tests/ground_*.rs) share: a
//! rigid body integrated with the crate's equations of motion (flat, non-rotating Earth,
//! constant gravity) and RK4 at 250 Hz on the ground model (src/ground/), its friction state
//! advanced once per step, as the world does.
//!
//! Two test vehicles:
//! - an Iris-like quad (mass and inertia of PX4's Gazebo `iris` model: 1.5 kg, Ixx = Iyy =
//!   0.029125, Izz = 0.055225 kg m^2) on four landing skids 10 cm below and 14 cm diagonal
//!   from the CG;
//! - a 2.5 kg tricycle-gear trainer: steerable nose wheel 35 cm ahead of the CG, main wheels
//!   5 cm behind it on a 40 cm track, wing-tip and tail skids that do not touch at rest.
//!
//! Every stiffness and damping is the model's default (2 cm static compression, damping
//! ratio 0.8), so the tests also check the defaults.

use serde::Deserialize;
use sixdof::config;
use sixdof::dynamics::eom::{self, MassProperties, Wrench};
use sixdof::dynamics::{Integrator, Method, RigidBodyState};
use sixdof::frames::Vec3;
use sixdof::ground::{
    self, ContactInput, GroundCommands, GroundConfig, GroundModel, GroundOutput, GroundState,
    RestPose,
};

pub const DT: f64 = 1.0 / 250.0;

pub const G: f64 = 9.80665;

pub const QUAD: &str = r#"
[ground]
[[ground.contacts]]
name = "front_right"
kind = "skid"
position_m = [0.1, 0.1, 0.1]
[[ground.contacts]]
name = "back_left"
kind = "skid"
position_m = [-0.1, -0.1, 0.1]
[[ground.contacts]]
name = "front_left"
kind = "skid"
position_m = [0.1, -0.1, 0.1]
[[ground.contacts]]
name = "back_right"
kind = "skid"
position_m = [-0.1, 0.1, 0.1]
"#;

pub const PLANE: &str = r#"
[ground]
[[ground.contacts]]
name = "nose"
kind = "wheel"
position_m = [0.35, 0.0, 0.16]
max_steer_deg = 30.0
steering_channel = 3
[[ground.contacts]]
name = "left_main"
kind = "wheel"
position_m = [-0.05, -0.2, 0.17]
brake_channel = 7
[[ground.contacts]]
name = "right_main"
kind = "wheel"
position_m = [-0.05, 0.2, 0.17]
brake_channel = 7
[[ground.contacts]]
name = "left_wing_tip"
kind = "skid"
position_m = [-0.05, -0.9, 0.0]
[[ground.contacts]]
name = "right_wing_tip"
kind = "skid"
position_m = [-0.05, 0.9, 0.0]
[[ground.contacts]]
name = "tail"
kind = "skid"
position_m = [-0.8, 0.0, 0.05]
"#;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct File {
    pub ground: GroundConfig,
}

pub fn parse(text: &str) -> GroundConfig {
    config::from_str::<File>("test.toml", text)
        .unwrap_or_else(|e| panic!("{e}"))
        .ground
}

pub fn quad_mass() -> MassProperties {
    MassProperties::new(1.5, 0.029125, 0.029125, 0.055225, 0.0, 0.0, 0.0).unwrap()
}

pub fn plane_mass() -> MassProperties {
    MassProperties::new(2.5, 0.2, 0.25, 0.4, 0.0, 0.01, 0.0).unwrap()
}

pub fn build(text: &str, mass: &MassProperties) -> GroundModel {
    parse(text).build(mass).unwrap_or_else(|e| panic!("{e:?}"))
}

pub fn input_of(x: &RigidBodyState) -> ContactInput {
    ContactInput {
        position_ned_m: x.position_e,
        ground_down_m: 0.0,
        attitude: x.attitude,
        velocity_b: x.velocity_b,
        omega_b: x.omega_b,
    }
}

/// A rigid body on the ground model, integrated with RK4; gravity may be tilted (a slope).
pub struct Sim {
    pub mass: MassProperties,
    pub model: GroundModel,
    pub x: RigidBodyState,
    pub ground: GroundState,
    pub integrator: Integrator,
    pub gravity_ned: Vec3,
    pub cmd: GroundCommands,
    pub steps: u64,
}

impl Sim {
    pub fn new(mass: MassProperties, model: GroundModel, x: RigidBodyState) -> Sim {
        let ground = GroundState::anchored_at(&model, &input_of(&x));
        Sim {
            mass,
            model,
            x,
            ground,
            integrator: Integrator::new(Method::Rk4),
            gravity_ned: Vec3::new(0.0, 0.0, G),
            cmd: GroundCommands::default(),
            steps: 0,
        }
    }

    /// At the rest pose under standard gravity at heading `heading_rad`, at home.
    pub fn at_rest(mass: MassProperties, model: GroundModel, heading_rad: f64) -> (Sim, RestPose) {
        let pose = model.rest_pose(mass.mass_kg, G).unwrap();
        let input = pose.input(0.0, 0.0, 0.0, heading_rad);
        let x = RigidBodyState {
            position_e: input.position_ned_m,
            velocity_b: input.velocity_b,
            attitude: input.attitude,
            omega_b: input.omega_b,
        };
        (Sim::new(mass, model, x), pose)
    }

    pub fn output(&self) -> GroundOutput {
        ground::forces(&self.model, &self.ground, &input_of(&self.x), &self.cmd)
    }

    /// One step; returns the ground output at the new state.
    pub fn step(&mut self) -> GroundOutput {
        let (model, ground, cmd, mass, g) = (
            &self.model,
            &self.ground,
            &self.cmd,
            &self.mass,
            self.gravity_ned,
        );
        let t = self.steps as f64 * DT;
        let x1 = self.integrator.step(t, &self.x.to_vector(), DT, |_, xv| {
            let s = RigidBodyState::from_vector(xv);
            let w: Wrench = ground::forces(model, ground, &input_of(&s), cmd).wrench;
            eom::derivative(&s, &w, mass, &g, &Vec3::zeros())
        });
        self.x = RigidBodyState::from_vector(&x1);
        self.steps += 1;
        self.ground
            .update(&self.model, &input_of(&self.x), &self.cmd);
        self.output()
    }

    pub fn velocity_ned(&self) -> Vec3 {
        self.x.attitude * self.x.velocity_b
    }

    /// Mechanical energy: kinetic, potential in the (possibly tilted) gravity, and the
    /// energy stored in the normal springs and the friction bristles.
    pub fn energy(&self, out: &GroundOutput) -> f64 {
        let x = &self.x;
        let kinetic = 0.5 * self.mass.mass_kg * x.velocity_b.norm_squared()
            + 0.5 * x.omega_b.dot(&(self.mass.inertia_kgm2 * x.omega_b));
        let potential = -self.mass.mass_kg * self.gravity_ned.dot(&x.position_e);
        let springs: f64 = self
            .model
            .contacts
            .iter()
            .zip(out.contacts.iter())
            .map(|(c, i)| {
                0.5 * c.stiffness_npm * i.compression_m.powi(2)
                    + 0.5 * c.tangential_stiffness_npm * i.deflection_ned_m.norm_squared()
            })
            .sum();
        kinetic + potential + springs
    }
}

/// Standard deviation of each component of a series of vectors.
pub fn std_dev(samples: &[Vec3]) -> Vec3 {
    let n = samples.len() as f64;
    let mean = samples.iter().fold(Vec3::zeros(), |a, s| a + s) / n;
    let var = samples.iter().fold(Vec3::zeros(), |a, s| {
        a + (s - mean).component_mul(&(s - mean))
    }) / n;
    var.map(f64::sqrt)
}
