//! Propulsion: rotors, propellers and jets, each placed at a body position with a thrust
//! axis, so that its moments about the CG follow from the geometry.
//!
//! An airframe file lists its propulsors as an array of tables, `[[propulsors]]`, one per
//! propulsor, tagged by `kind`; [`config`] has the format, with an example of every kind.
//!
//! | module | owns |
//! |---|---|
//! | this one | [`Propulsor`], its flight condition, state and output, the dispatch to the models, the reaction, gyroscopic and spin-up moments every shaft adds |
//! | [`config`] | the `[[propulsors]]` entries as written: the format, `kind`, the common keys, how an entry's keys are read and typed |
//! | `keys` | typing the written keys by a struct, each error under its key path; the structs' lists of keys |
//! | `rotor` | `kind = "rotor"`, its keys: Gazebo's multicopter motor model with the density ratio |
//! | `propeller` | `kind = "propeller"`, its keys: CT(J), CP(J) tables, a speed command or an engine |
//! | `engine`, `shaft` | a propeller driven by shaft power: the engine's torque and its keys, the shaft equation and its equilibrium |
//! | `electric_prop` | `kind = "electric_prop"`, its keys: Beard & McLain's DC motor and propeller |
//! | `jet` | `kind = "jet"`, its keys: Stengel's FLIGHT thrust with its density lapse and ceiling |
//! | `lag` | the speed command and first-order lag of rotors and speed-commanded propellers |
//! | [`tilt`] | a servo turning a propulsor's thrust axis about a hinge (tiltrotors) |
//! | `table`, `roots`, `validate` | piecewise-linear tables, the shaft solves' root finders, the checks of single values |
//!
//! May use: [`crate::frames`], the US-1976 constants of [`crate::atmosphere`],
//! [`crate::dynamics::Wrench`], [`crate::config::ValidationError`] and
//! [`crate::channels::CHANNELS`]; nothing above physics.
//!
//! # Conventions
//!
//! * **Thrust axis** `a` (unit, body FRD): the direction of the thrust force on the
//!   airframe. A multirotor rotor pushing up has `a = [0, 0, -1]`; a tractor or pusher
//!   propeller pulling forward has `a = [1, 0, 0]`.
//! * **Spin** is the sense of rotation seen from the tip of the thrust axis, looking back at
//!   the rotor (the thrust points at the viewer): a multirotor rotor seen from above, a
//!   forward-thrusting propeller seen from ahead of the aircraft. `"ccw"` is then a
//!   right-handed rotation about `a`: the rotor's angular velocity is `+w a`; `"cw"` is
//!   `-w a`. Write `s = +1` for ccw and `s = -1` for cw. (PX4 and Gazebo name multirotor
//!   rotors the same way, seen from above; a propeller turning clockwise *as the pilot sees
//!   it*, the usual direction of American engines, is `"ccw"` here.)
//! * **Reaction torque.** To keep the rotor turning against its aerodynamic torque `Q`, the
//!   motor applies `+s Q a` to the rotor and, by Newton's third law, `-s Q a` to the
//!   airframe: the airframe is twisted opposite to the rotor's rotation. A ccw rotor (from
//!   above) with `a = -z` gives `+Q` about body z: positive yaw, nose right. This is PX4's
//!   control-allocation convention (`CA_ROTORn_KM` positive for a ccw rotor gives a positive
//!   yaw moment) and Gazebo's `GazeboMotorModel` (drag torque `-turningDirection kM T` about
//!   the rotor's up axis, turningDirection = +1 for ccw). A propeller turning clockwise as
//!   the pilot sees it rolls the airplane left.
//! * **Moments about the CG**: `M = r x F + (reaction torque) + (gyroscopic and spin-up
//!   terms)`, with `r` = `position_m` and `F` = thrust plus rotor drag, in body axes.
//! * **Local air velocity** at the propulsor: `v_p = v_air_b + omega_b x r`.
//!
//! Every model is density-correct: `propeller` and `electric_prop` through `rho` in their
//! coefficient forms (at a given shaft speed and advance ratio thrust and torque are
//! proportional to `rho`; where the speed is set by a torque balance it moves with `rho`
//! too), `rotor` through `sigma = rho / rho0`, `jet` through its lapse `sigma^0.7`.
//!
//! # Commands and speed dynamics
//!
//! [`Propulsor::advance`] takes the normalised command `u` in 0..1 (from
//! [`crate::actuators::Actuators`], which has already sanitised it). Rotors and propellers
//! (unless in power mode) command the speed `w_cmd = w_idle + u (w_max - w_idle)` when
//! armed (PX4 Gazebo: `(u + input_offset) input_scaling + zero_position_armed` with offset
//! 0, scaling `w_max - w_idle`, zero_position_armed `w_idle`) and 0 when disarmed; jets and
//! `electric_prop` command the throttle `u` (0 disarmed). The state follows the command
//! with a first-order lag, discretised exactly for a command held over the step:
//! `x(t + dt) = x_cmd + (x(t) - x_cmd) exp(-dt / tau)` (Gazebo's `FirstOrderFilter`);
//! rotors use `time_constant_up_s` when the command is above the state and
//! `time_constant_down_s` otherwise. `tau = 0` follows the command at once. A disarmed
//! motor runs down with its lag to 0 (and then stays stopped); an `electric_prop` produces
//! nothing while disarmed (its motor is braked), and windmills as the book's model says at
//! zero throttle when armed. A power-driven propeller's speed follows its shaft equation
//! instead (`shaft`).
//!
//! A non-finite command, or a non-finite or non-positive `dt_s`, leaves the state unchanged
//! (nothing panics); so does a non-finite flight condition in [`Propulsor::advance_at`].
//! Non-finite flight conditions in [`PropulsionInput`] give non-finite outputs of
//! [`Propulsor::wrench`], never a panic.

pub mod config;
mod electric_prop;
mod engine;
mod jet;
mod keys;
mod lag;
mod propeller;
mod roots;
mod rotor;
mod shaft;
mod spin;
mod table;
pub mod tilt;
mod validate;

pub use config::{CommonConfig, KindConfig, PropulsorConfig, PropulsorKind, Spin};
pub use electric_prop::ElectricPropConfig;
pub use engine::{PowerCurveConfig, ThrottleCurveConfig};
pub use jet::JetConfig;
pub use propeller::{AdvanceRatioTableConfig, PropellerConfig};
pub use rotor::RotorConfig;
pub use tilt::{Tilt, TiltConfig};

use crate::atmosphere::us1976::RHO0_KGPM3;
use crate::config::ValidationError;
use crate::dynamics::Wrench;
use crate::frames::Vec3;
use electric_prop::ElectricProp;
use engine::Engine;
use jet::Jet;
use propeller::{Drive, Propeller};
use rotor::Rotor;
use validate::{axis, channel, vector};

/// Reference density of a quasi-static state's `value`, kg/m^3 (US-1976 sea level).
const REFERENCE_DENSITY_KGPM3: f64 = RHO0_KGPM3;

/// The flight condition a propulsor sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropulsionInput {
    /// Velocity of the CG relative to the air, body axes, m/s.
    pub v_air_b: Vec3,
    /// Body angular rate, rad/s (relative to the air; the Earth rate is negligible here).
    pub omega_b: Vec3,
    pub density_kgpm3: f64,
    /// Geometric altitude, m (used only by a jet's ceiling factor).
    pub altitude_m: f64,
}

/// Dynamic state of one propulsor. Copy, no heap.
///
/// | kind | `value` | `target` |
/// |---|---|---|
/// | rotor, propeller (speed command) | shaft speed, rad/s | commanded speed, rad/s |
/// | propeller (power mode) | shaft speed, rad/s | command `u` (0 disarmed) |
/// | electric_prop | lagged throttle (fraction of `max_voltage_v`) | commanded throttle |
/// | jet | spool (fraction of full thrust) | commanded throttle |
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PropulsorState {
    pub value: f64,
    /// What `value` approaches: the command of the last [`Propulsor::advance`].
    pub target: f64,
    /// Whether the last [`Propulsor::advance`] was armed (an `electric_prop` produces
    /// nothing while disarmed).
    pub armed: bool,
    /// Power-mode propeller only: the speed is the torque-balance equilibrium at the flight
    /// condition of each [`Propulsor::wrench`] (set by [`Propulsor::steady_state`] and
    /// [`Propulsor::advance`], cleared by [`Propulsor::advance_at`]); `value` then holds
    /// the equilibrium in still air at rho0 (US-1976 sea level), for reference only.
    pub quasi_static: bool,
}

/// Force and moment of one propulsor about the CG, and what produced them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PropulsorOutput {
    /// Body axes, about the CG.
    pub wrench: Wrench,
    /// Thrust along the axis, N (negative if the propeller brakes).
    pub thrust_n: f64,
    /// Aerodynamic shaft torque, N m (the airframe receives `-s torque a`); 0 for a jet.
    pub torque_nm: f64,
    /// Shaft speed, rad/s; 0 for a jet.
    pub speed_radps: f64,
    /// Shaft power, W (`torque * speed`); 0 for a jet.
    pub power_w: f64,
    /// Motor current, A (electric_prop only; 0 otherwise).
    pub current_a: f64,
}

/// A validated propulsor.
#[derive(Clone, Debug, PartialEq)]
pub struct Propulsor {
    pub name: String,
    /// Autopilot output channel, 0..15.
    pub channel: usize,
    /// Position from the CG, body FRD, m.
    pub position_b: Vec3,
    /// Thrust direction, unit, body (with a tilt: at the servo's 0 rad).
    pub axis_b: Vec3,
    /// The servo turning the axis, if any.
    pub tilt: Option<Tilt>,
    model: Model,
}

#[derive(Clone, Debug, PartialEq)]
enum Model {
    Rotor(Rotor),
    Propeller(Propeller),
    ElectricProp(ElectricProp),
    Jet(Jet),
}

/// The air at a propulsor: its thrust axis, the local air velocity `v_p` and its part
/// along the axis, the density and the altitude.
struct Flow {
    axis: Vec3,
    v_p: Vec3,
    v_axial: f64,
    rho: f64,
    altitude_m: f64,
}

/// What a model gives at its propulsor: its force and own moment (body axes) and its
/// shaft, to which [`Propulsor::wrench`] adds for every kind the moment of the force about
/// the CG and the shaft's reaction, spin-up and gyroscopic moments.
struct Load {
    force_b: Vec3,
    /// Besides `r x F` and the shaft terms (a rotor's rolling moment).
    moment_b: Vec3,
    thrust_n: f64,
    torque_nm: f64,
    speed_radps: f64,
    current_a: f64,
    /// None for a jet and a disarmed `electric_prop`.
    shaft: Option<Shaft>,
}

/// A turning shaft, for the reaction, spin-up and gyroscopic moments.
struct Shaft {
    /// `s`: +1 ccw, -1 cw.
    spin: f64,
    /// About the spin axis, kg m^2.
    inertia: f64,
    /// dw/dt, rad/s^2.
    acceleration: f64,
}

/// Build every `[[propulsors]]` entry; errors name `propulsors[i].key`. Names must be unique
/// (they label logs). `surfaces` are the airframe's `[[surfaces]]` names, in order, which a
/// `tilt.servo` refers to.
pub fn build_propulsors(
    configs: &[PropulsorConfig],
    surfaces: &[&str],
) -> Result<Vec<Propulsor>, ValidationError> {
    let mut out: Vec<Propulsor> = Vec::with_capacity(configs.len());
    for (i, cfg) in configs.iter().enumerate() {
        let prefix = format!("{}[{i}]", PropulsorConfig::ARRAY);
        let (common, kind) = cfg.typed(&prefix)?;
        if out.iter().any(|p| p.name == common.name) {
            return Err(ValidationError::new(
                format!("{prefix}.name"),
                format!("duplicate propulsor name `{}`", common.name),
            ));
        }
        out.push(Propulsor::build(&common, &kind, &prefix, surfaces)?);
    }
    Ok(out)
}

impl Propulsor {
    /// Validate one entry; `index` is its place in `[[propulsors]]`, so errors name
    /// `propulsors[index].key`.
    ///
    /// Rules: the entry's keys are those of its kind, typed by its structs
    /// ([`PropulsorConfig::typed`]); channel 0..15; position finite; axis finite and
    /// non-zero; then each kind's own (its `build`: kF, max speed, D, KV, KQ, R, V_max,
    /// C_Q0, rho0 and the ceiling decay finite and > 0; kM, idle speed (<= max speed),
    /// time constants, drag and rolling coefficients, inertia, i0, static thrust and the
    /// lapse exponent finite and >= 0; polynomial coefficients and the ceiling finite;
    /// tables with >= 1 point, as many values as breakpoints, all finite, strictly
    /// increasing J; a power-mode propeller's engine, its speed-command keys, and a
    /// speed-command propeller's engine keys, are errors). A propulsor built alone has no
    /// surfaces to tilt it: a `tilt` is an error here ([`build_propulsors`] takes them).
    pub fn from_config(cfg: &PropulsorConfig, index: usize) -> Result<Propulsor, ValidationError> {
        let prefix = format!("{}[{index}]", PropulsorConfig::ARRAY);
        let (common, kind) = cfg.typed(&prefix)?;
        Propulsor::build(&common, &kind, &prefix, &[])
    }

    /// The propulsor of entry `prefix`, typed.
    fn build(
        common: &CommonConfig,
        kind: &KindConfig,
        prefix: &str,
        surfaces: &[&str],
    ) -> Result<Propulsor, ValidationError> {
        let k = |key: &str| format!("{prefix}.{key}");
        let model = match kind {
            KindConfig::Rotor(c) => Model::Rotor(Rotor::build(c, prefix)?),
            KindConfig::Propeller(c) => Model::Propeller(Propeller::build(c, prefix)?),
            KindConfig::ElectricProp(c) => Model::ElectricProp(ElectricProp::build(c, prefix)?),
            KindConfig::Jet(c) => Model::Jet(Jet::build(c, prefix)?),
        };
        let position_b = vector(k("position_m"), common.position_m)?;
        let tilt = match &common.tilt {
            Some(_)
                if matches!(
                    &model,
                    Model::Propeller(Propeller {
                        drive: Drive::Power(_),
                        ..
                    })
                ) =>
            {
                return Err(ValidationError::new(
                    k("tilt"),
                    "a propeller driven by shaft power integrates its speed with the inflow \
                     along its fixed axis: it cannot tilt (give it a speed command instead)",
                ));
            }
            Some(t) => Some(Tilt::build(t, prefix, surfaces, position_b)?),
            None => None,
        };
        Ok(Propulsor {
            name: common.name.clone(),
            channel: channel(k("channel"), common.channel)?,
            position_b,
            axis_b: axis(k("axis"), common.axis)?,
            tilt,
            model,
        })
    }

    /// The commanded value for a normalised command (see [`PropulsorState`] for its unit).
    /// Out-of-range commands are clamped to 0..1; a NaN command gives `None`.
    fn target(&self, command: f64, armed: bool) -> Option<f64> {
        if command.is_nan() {
            return None;
        }
        let u = command.clamp(0.0, 1.0);
        Some(match &self.model {
            Model::Rotor(r) => r.lag.target(u, armed),
            Model::Propeller(Propeller {
                drive: Drive::Speed(lag),
                ..
            }) => lag.target(u, armed),
            Model::Propeller(_) | Model::ElectricProp(_) | Model::Jet(_) => {
                if armed {
                    u
                } else {
                    0.0
                }
            }
        })
    }

    /// The engine of a power-mode propeller, with the propeller.
    fn power_mode(&self) -> Option<(&Propeller, &Engine)> {
        match &self.model {
            Model::Propeller(
                p @ Propeller {
                    drive: Drive::Power(e),
                    ..
                },
            ) => Some((p, e)),
            _ => None,
        }
    }

    /// Inflow along the thrust axis at the propulsor, `(v_air_b + omega_b x r) . a`, m/s.
    fn axial_inflow(&self, input: &PropulsionInput) -> f64 {
        (input.v_air_b + input.omega_b.cross(&self.position_b)).dot(&self.axis_b)
    }

    /// Advance the motor (speed, spool or throttle lag) over one step of `dt_s` with the
    /// normalised `command` (0..1) held over the step. Exact discretisation of the first-order
    /// lag (module documentation). Disarmed: the command is 0 (motor stopped, running down).
    /// A power-mode propeller, which needs the flight condition to integrate its speed
    /// ([`Propulsor::advance_at`]), is left quasi-static at the new command.
    pub fn advance(&self, state: &mut PropulsorState, command: f64, armed: bool, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let Some(target) = self.target(command, armed) else {
            return;
        };
        if self.power_mode().is_some() {
            *state = self.steady_state(target, armed);
            return;
        }
        state.target = target;
        state.armed = armed;
        let tau = match &self.model {
            Model::Rotor(r) => r.lag.time_constant(state),
            Model::Propeller(Propeller {
                drive: Drive::Speed(lag),
                ..
            }) => lag.time_constant(state),
            Model::Propeller(_) => 0.0,
            Model::ElectricProp(e) => e.tau,
            Model::Jet(j) => j.tau,
        };
        state.value = if tau > 0.0 && state.value == target && target.is_finite() {
            // at the target: (value - target) is +0, and so is its product with the
            // decay factor, whatever that is
            target + 0.0
        } else if tau > 0.0 {
            target + (state.value - target) * (-dt_s / tau).exp()
        } else {
            target
        };
    }

    /// As [`Propulsor::advance`], in the flight condition `input` (held over the step). A
    /// power-mode propeller integrates its shaft equation `I_r dw/dt = Q_e - Q_p` by
    /// backward Euler in substeps sized by its time constant (`shaft`), starting from
    /// the equilibrium at `input` if the state was quasi-static; every other kind ignores
    /// `input` and does what [`Propulsor::advance`] does. A non-finite inflow or density
    /// leaves a power-mode state unchanged.
    pub fn advance_at(
        &self,
        state: &mut PropulsorState,
        command: f64,
        armed: bool,
        dt_s: f64,
        input: &PropulsionInput,
    ) {
        let Some((prop, engine)) = self.power_mode() else {
            self.advance(state, command, armed, dt_s);
            return;
        };
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let Some(target) = self.target(command, armed) else {
            return;
        };
        let v = self.axial_inflow(input);
        let rho = input.density_kgpm3;
        if !(v.is_finite() && rho.is_finite()) {
            return;
        }
        let rho = rho.max(0.0);
        let w0 = if state.quasi_static {
            prop.equilibrium(engine, state.target, state.armed, v, rho)
        } else if state.value.is_finite() {
            state.value.max(0.0)
        } else {
            0.0
        };
        let w = prop.integrate(engine, w0, target, armed, dt_s, v, rho);
        *state = PropulsorState {
            value: w,
            target,
            armed,
            quasi_static: false,
        };
    }

    /// The state reached after holding `command` for a long time (for trim and start-up).
    /// For a power-mode propeller, whose steady speed depends on the airspeed and density,
    /// the state is quasi-static (see [`PropulsorState::quasi_static`]);
    /// [`Propulsor::steady_state_at`] gives the speed itself.
    pub fn steady_state(&self, command: f64, armed: bool) -> PropulsorState {
        let target = self.target(command, armed).unwrap_or(0.0);
        match self.power_mode() {
            Some((prop, engine)) => PropulsorState {
                value: prop.equilibrium(engine, target, armed, 0.0, REFERENCE_DENSITY_KGPM3),
                target,
                armed,
                quasi_static: true,
            },
            None => PropulsorState {
                value: target,
                target,
                armed,
                quasi_static: false,
            },
        }
    }

    /// As [`Propulsor::steady_state`], in the flight condition `input`: a power-mode
    /// propeller gets the equilibrium speed `Q_e = Q_p` at that inflow and density (the
    /// lowest such speed; module documentation), not quasi-static. Other kinds: the same as
    /// [`Propulsor::steady_state`]. A non-finite inflow or density gives the quasi-static
    /// state of [`Propulsor::steady_state`].
    pub fn steady_state_at(
        &self,
        command: f64,
        armed: bool,
        input: &PropulsionInput,
    ) -> PropulsorState {
        let quasi = self.steady_state(command, armed);
        let Some((prop, engine)) = self.power_mode() else {
            return quasi;
        };
        let w = prop.equilibrium(
            engine,
            quasi.target,
            armed,
            self.axial_inflow(input),
            input.density_kgpm3,
        );
        if !w.is_finite() {
            return quasi;
        }
        PropulsorState {
            value: w,
            quasi_static: false,
            ..quasi
        }
    }

    /// Force and moment about the CG, body axes, at `state` in the flight condition `input`,
    /// with the propulsor where the airframe file puts it (a tilting one at its servo's
    /// 0 rad; [`Propulsor::wrench_tilted`] turns it).
    pub fn wrench(&self, state: &PropulsorState, input: &PropulsionInput) -> PropulsorOutput {
        self.wrench_posed(state, input, self.position_b, self.axis_b)
    }

    /// As [`Propulsor::wrench`], a tilting propulsor turned by its servo's deflection in
    /// `surface_rad` (every surface's deflection, rad, in `[[surfaces]]` order).
    #[inline]
    pub fn wrench_tilted(
        &self,
        state: &PropulsorState,
        input: &PropulsionInput,
        surface_rad: &[f64],
    ) -> PropulsorOutput {
        match &self.tilt {
            None => self.wrench(state, input),
            Some(_) => {
                let (r, a) = self.pose(surface_rad);
                self.wrench_posed(state, input, r, a)
            }
        }
    }

    /// Where the propulsor is and its thrust axis (body FRD), a tilting one turned by its
    /// servo's deflection in `surface_rad` (every surface's deflection, rad, in
    /// `[[surfaces]]` order).
    #[inline]
    pub fn pose(&self, surface_rad: &[f64]) -> (Vec3, Vec3) {
        match &self.tilt {
            None => (self.position_b, self.axis_b),
            Some(t) => {
                let theta = surface_rad.get(t.surface).copied().unwrap_or(0.0);
                t.pose(&self.position_b, &self.axis_b, theta)
            }
        }
    }

    /// The pose of the propulsor (position `r` and thrust axis `a`) given.
    fn wrench_posed(
        &self,
        state: &PropulsorState,
        input: &PropulsionInput,
        r: Vec3,
        a: Vec3,
    ) -> PropulsorOutput {
        let v_p = input.v_air_b + input.omega_b.cross(&r);
        let v_axial = v_p.dot(&a);
        let rho = input.density_kgpm3;
        let flow = Flow {
            axis: a,
            v_p,
            v_axial,
            rho,
            altitude_m: input.altitude_m,
        };
        let load = match &self.model {
            Model::Rotor(m) => m.load(state, &flow),
            Model::Propeller(m) => m.load(state, &flow),
            Model::ElectricProp(m) => m.load(state, &flow),
            Model::Jet(m) => m.load(state, &flow),
        };
        let mut out = PropulsorOutput {
            thrust_n: load.thrust_n,
            torque_nm: load.torque_nm,
            speed_radps: load.speed_radps,
            current_a: load.current_a,
            ..PropulsorOutput::default()
        };
        // Summed from zero, term by term.
        let mut force = Vec3::zeros();
        let mut moment = Vec3::zeros();
        force += load.force_b;
        moment += load.moment_b;
        moment += r.cross(&force);
        if let Some(Shaft {
            spin: s,
            inertia,
            acceleration: w_dot,
        }) = load.shaft
        {
            // Reaction of the aerodynamic shaft torque and of spinning the rotor up, and the
            // gyroscopic moment -omega x h of the rotor's angular momentum h = I s w a.
            let h = a * (inertia * s * out.speed_radps);
            moment += a * (-s * (out.torque_nm + inertia * w_dot)) - input.omega_b.cross(&h);
        }
        out.power_w = out.torque_nm * out.speed_radps;
        out.wrench = Wrench {
            force_b: force,
            moment_b: moment,
        };
        out
    }

    /// Which model this is.
    pub fn kind(&self) -> PropulsorKind {
        match &self.model {
            Model::Rotor(_) => PropulsorKind::Rotor,
            Model::Propeller(_) => PropulsorKind::Propeller,
            Model::ElectricProp(_) => PropulsorKind::ElectricProp,
            Model::Jet(_) => PropulsorKind::Jet,
        }
    }

    /// The upward part (against body z, with the propulsor where the airframe file puts it)
    /// of [`Propulsor::max_static_thrust_n`], N: what it can lift in a hover.
    pub fn max_static_lift_n(&self, density_kgpm3: f64) -> f64 {
        self.max_static_thrust_n(density_kgpm3) * (-self.axis_b.z).max(0.0)
    }

    /// The thrust at full command, armed, steady, in still air at `density_kgpm3` and
    /// altitude 0 (for `sixdof check` reports: thrust-to-weight).
    pub fn max_static_thrust_n(&self, density_kgpm3: f64) -> f64 {
        let state = self.steady_state(1.0, true);
        self.wrench(
            &state,
            &PropulsionInput {
                v_air_b: Vec3::zeros(),
                omega_b: Vec3::zeros(),
                density_kgpm3,
                altitude_m: 0.0,
            },
        )
        .thrust_n
    }
}
