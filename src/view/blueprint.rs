//! The layout sent with a recording, so the viewer opens readable without a click: the 3-D
//! view of the world (left, its eye behind the vehicle's first pose and following it, the
//! trajectory drawn from the start to the time cursor) beside the vehicle in its own axes
//! (the camera riding with it: surfaces, tilting rotors, thrust), over the events; on the right the time series of tools/plot_log.py's pages
//! (altitude with the GPS and the barometer against the truth, airspeed, alpha and beta,
//! attitude, rates, surfaces, motors and thrust, wind), one view each.
//!
//! Written with Rerun's blueprint archetypes (views, containers, the viewport, per-view
//! properties) into a blueprint store of its own and sent with the recording, as Rerun's
//! `Blueprint::send` does; the views' ids are fixed, so two recordings of one vehicle carry
//! the same layout.
//!
//! May use: the rest of [`crate::view`] (the entity paths); nothing else of the crate.

use super::paths::Paths;
use rerun::datatypes::{Bool, Float32, TimeInt, TimeRange, TimeRangeBoundary};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, PanelBlueprint, TimePanelBlueprint, ViewBlueprint,
    ViewContents, ViewportBlueprint, VisibleTimeRanges,
};
use rerun::external::re_sdk_types::blueprint::components::{
    ActiveTab, AutoLayout, AutoViews, ColumnShare, ContainerKind, IncludedContent, PanelState,
    PlayState, RootContainer, RowShare, VisibleTimeRange,
};
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

/// The timeline of every sample and event.
pub const TIMELINE: &str = "sim_time";

/// The time series views: title and the series entity under `/vehicle/<name>/series/`.
pub const SERIES: &[(&str, &str)] = &[
    ("altitude: true, GPS, baro (m)", "altitude"),
    ("airspeed (m/s)", "airspeed"),
    ("alpha, beta (deg)", "angles"),
    ("attitude (deg)", "attitude"),
    ("body rates (deg/s)", "rates"),
    ("surfaces (deg)", "surfaces"),
    ("motor commands", "motors"),
    ("thrust (N)", "thrust"),
    ("wind (m/s)", "wind"),
];

fn id(n: u128) -> uuid::Uuid {
    uuid::Uuid::from_u128(0x5d0f_0000_0000_4000_8000_0000_0000_0000 | n)
}

fn view_path(n: u128) -> String {
    format!("view/{}", id(n))
}

fn container_path(n: u128) -> String {
    format!("container/{}", id(n))
}

/// One view: its archetype and its contents.
fn log_view(
    bp: &RecordingStream,
    n: u128,
    class: &str,
    name: &str,
    origin: &str,
    contents: &[String],
) -> RecordingStreamResult<String> {
    let path = view_path(n);
    bp.log(
        format!("{path}/ViewContents"),
        &ViewContents::new(contents.iter().map(String::as_str)),
    )?;
    bp.log(
        path.as_str(),
        &ViewBlueprint::new(class)
            .with_display_name(name)
            .with_space_origin(origin),
    )?;
    Ok(path)
}

fn log_container(
    bp: &RecordingStream,
    n: u128,
    (kind, name): (ContainerKind, &str),
    contents: &[String],
    shares: &[f32],
) -> RecordingStreamResult<String> {
    let path = container_path(n);
    let mut c = ContainerBlueprint::new(kind)
        .with_display_name(name)
        .with_contents(contents.iter().map(|p| IncludedContent(p.as_str().into())));
    match kind {
        ContainerKind::Horizontal => {
            c = c.with_col_shares(shares.iter().map(|&s| ColumnShare(Float32(s))))
        }
        ContainerKind::Vertical => {
            c = c.with_row_shares(shares.iter().map(|&s| RowShare(Float32(s))))
        }
        ContainerKind::Tabs => {
            if let Some(first) = contents.first() {
                c = c.with_active_tab(ActiveTab(first.as_str().into()));
            }
        }
        _ => {}
    }
    bp.log(path.as_str(), &c)?;
    Ok(path)
}

/// Where the 3-D view's eye starts: behind, left of and above the vehicle's first pose
/// (its position NED, heading `psi_rad`), 6, 3 and 2.5 vehicle lengths `length_m` away,
/// looking at it, NED's up (-z) up; the view then follows the vehicle.
#[derive(Clone, Copy, Debug)]
pub struct Eye {
    pub ned_m: [f64; 3],
    pub psi_rad: f64,
    pub length_m: f64,
}

impl Eye {
    fn position(&self) -> [f32; 3] {
        let (s, c) = self.psi_rad.sin_cos();
        let l = self.length_m.max(0.3);
        let (back, left, up) = (6.0 * l, 3.0 * l, 2.5 * l);
        let [n, e, d] = self.ned_m;
        [
            (n - back * c + left * s) as f32,
            (e - back * s - left * c) as f32,
            (d - up) as f32,
        ]
    }
}

/// Send the layout of the vehicle at `paths` with `rec` (module documentation).
pub fn send(rec: &RecordingStream, paths: &Paths, eye: &Eye) -> RecordingStreamResult<()> {
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .unwrap_or_else(|| "sixdof".into());
    let (bp, storage) = RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);

    let v = &paths.vehicle;
    let scene = log_view(
        &bp,
        1,
        "3D",
        &format!("{} (local NED at home)", paths.name),
        "/",
        &[
            "+ /**".into(),
            format!("- {v}/series/**"),
            format!("- {v}/events"),
        ],
    )?;
    let [n, e, d] = eye.ned_m.map(|x| x as f32);
    bp.log(
        format!("{scene}/EyeControls3D"),
        &EyeControls3D::new()
            .with_position(eye.position())
            .with_look_target([n, e, d])
            .with_eye_up([0.0f32, 0.0, -1.0])
            .with_tracking_entity(paths.body.as_str()),
    )?;
    // the trajectory: every segment from the start to the time cursor
    let from_start = VisibleTimeRange(rerun::datatypes::VisibleTimeRange {
        timeline: TIMELINE.into(),
        range: TimeRange {
            start: TimeRangeBoundary::Infinite,
            end: TimeRangeBoundary::CursorRelative(TimeInt(0)),
        },
    });
    bp.log(
        ViewContents::blueprint_base_visualizer_path_for_entity(
            id(1),
            &paths.trajectory.as_str().into(),
        ),
        &VisibleTimeRanges::new([from_start]),
    )?;
    // the vehicle in its own axes: the camera rides with it, the surfaces, the tilting
    // rotors and the thrust up close
    let body = log_view(
        &bp,
        8,
        "3D",
        &format!("{} (body axes)", paths.name),
        &paths.body,
        &["$origin/**".into()],
    )?;
    let events = log_view(
        &bp,
        2,
        "TextLog",
        "events",
        &paths.events,
        &["$origin".into()],
    )?;
    let views = log_container(
        &bp,
        9,
        (ContainerKind::Horizontal, "3-D"),
        &[scene, body],
        &[3.0, 2.0],
    )?;
    let left = log_container(
        &bp,
        3,
        (ContainerKind::Vertical, "vehicle"),
        &[views, events],
        &[4.0, 1.0],
    )?;

    let mut series = Vec::new();
    for (k, (title, leaf)) in SERIES.iter().enumerate() {
        let origin = format!("{v}/series/{leaf}");
        series.push(log_view(
            &bp,
            10 + k as u128,
            "TimeSeries",
            title,
            &origin,
            &["$origin/**".into()],
        )?);
    }
    let (top, bottom) = series.split_at(5);
    let upper = log_container(&bp, 4, (ContainerKind::Vertical, "flight"), top, &[1.0; 5])?;
    let lower = log_container(
        &bp,
        5,
        (ContainerKind::Vertical, "effectors and wind"),
        bottom,
        &[1.0; 4],
    )?;
    let right = log_container(
        &bp,
        6,
        (ContainerKind::Tabs, "series"),
        &[upper, lower],
        &[],
    )?;
    log_container(
        &bp,
        7,
        (ContainerKind::Horizontal, "sixdof"),
        &[left, right],
        &[3.0, 2.0],
    )?;
    // the 3-D view as wide as it can be: the entity tree and selection folded away
    bp.log(
        "blueprint_panel",
        &PanelBlueprint::new().with_state(PanelState::Collapsed),
    )?;
    bp.log(
        "selection_panel",
        &PanelBlueprint::new().with_state(PanelState::Collapsed),
    )?;
    // the time controls without the stream tree; following the latest data (a live flight
    // as it comes, a file at its end)
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TIMELINE)
            .with_play_state(PlayState::Following),
    )?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(id(7).into()))
            .with_auto_layout(AutoLayout(Bool(false)))
            .with_auto_views(AutoViews(Bool(false))),
    )?;
    let _ = bp.flush_blocking(); // a memory sink: nothing can fail
    let msgs: Vec<LogMsg> = storage.take();
    let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
