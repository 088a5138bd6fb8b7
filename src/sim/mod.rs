//! The simulation: the world that owns time and the step, scenario files and their control
//! schedules, headless flight and CSV output, and the probe that shows the world to a
//! front end ([`probe`]: fixed-rate samples and events for a viewer, through a sink the
//! front end gives, so that nothing here knows of it).
//!
//! May use: the physics modules ([`crate::actuators`], [`crate::aero`],
//! [`crate::airframe`], [`crate::atmosphere`], [`crate::channels`], [`crate::config`],
//! [`crate::dynamics`], [`crate::earth`], [`crate::frames`], [`crate::ground`],
//! [`crate::launcher`], [`crate::propulsion`], [`crate::sensors`], [`crate::units`]);
//! nothing above the simulation.

pub mod builder;
pub mod fly;
pub mod hover;
pub mod interrupt;
pub mod linearize;
pub mod machine;
pub mod modes;
pub mod output;
pub mod params;
pub mod probe;
pub mod scenario;
pub mod schedule;
pub mod solve;
pub mod trim;
pub mod world;

pub use crate::dynamics::DEFAULT_DT_S;
pub use builder::WorldBuilder;
pub use fly::{FlightSummary, fly, fly_observed};
pub use params::{Param, ParamChange, ParamError, Source};
pub use probe::{Event, Observer, Probe, Sample, Sink, SinkFactory};
pub use scenario::{Scenario, WorldFile};
pub use world::{CHANNELS, ChannelCommands, Environment, Stop, World};
