//! The view's side of the probe: the bounded queue the plant's samples and events go into
//! ([`Queue`], a [`Sink`] that never blocks), the thread that takes them out, a recording
//! per autopilot session ([`Sessions`]), the sinks each recording writes to (the `.rrd`
//! file, the viewer) and the viewer's health ([`Watched`]).
//!
//! May use: [`crate::sim`] (the sink, samples, events, the log's numbering) and the rest
//! of [`crate::view`].

use super::record::{Recording, Scene};
use super::{QUEUE, ViewConfig, ViewError, Viewer};
use crate::sim::output::numbered;
use crate::sim::{Event, Observer, Sample, Sink, World};
use rerun::sink::{FileSink, GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

/// What the plant hands the view's thread. A sample is copied into the queue's slots,
/// allocated once with the queue: boxing it would allocate at every sample.
#[allow(clippy::large_enum_variant)]
enum Msg {
    Sample(Sample),
    Event(f64, Event),
}

/// The plant's end of the queue (module documentation).
pub struct Queue {
    tx: Option<SyncSender<Msg>>,
    /// Wait for room instead of dropping ([`ViewConfig::wait`]).
    wait: bool,
    dropped: u64,
    thread: Option<JoinHandle<()>>,
}

impl Queue {
    fn put(&mut self, m: Msg) {
        let Some(tx) = &self.tx else { return };
        if self.wait {
            if tx.send(m).is_err() {
                self.dropped += 1;
            }
            return;
        }
        match tx.try_send(m) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                if self.dropped == 0 {
                    eprintln!(
                        "view: the view's queue is full (it cannot keep up): samples are \
                         dropped and counted; the plant runs on"
                    );
                }
                self.dropped += 1;
            }
        }
    }
}

impl Sink for Queue {
    fn sample(&mut self, sample: &Sample) {
        self.put(Msg::Sample(*sample));
    }

    fn event(&mut self, t_s: f64, event: &Event) {
        self.put(Msg::Event(t_s, *event));
    }

    fn finish(&mut self) {
        // closing the queue ends the thread once it has logged what is queued
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        if self.dropped > 0 {
            eprintln!(
                "view: {} samples and events dropped (queue full)",
                self.dropped
            );
            self.dropped = 0;
        }
    }
}

impl Drop for Queue {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The front end of `cfg`: the viewer spawned now (a missing `rerun` is an error here,
/// before the flight), the rest when the flight's world is known.
pub fn observer(cfg: &ViewConfig) -> Result<Observer, ViewError> {
    let targets = Targets::of(cfg)?;
    let wait = cfg.wait;
    let make = move |world: &World| -> Box<dyn Sink> {
        let scene = Scene::of(world.vehicle());
        Box::new(start(scene, targets, wait))
    };
    Ok(Observer {
        make: Box::new(make),
        rate_hz: cfg.rate_hz,
    })
}

/// Spawn `rerun` with its gRPC server on loopback at `port` (or find one there); its URL.
fn spawn(port: u16) -> Result<String, ViewError> {
    let opts = rerun::SpawnOptions {
        port,
        wait_for_bind: true,
        extra_args: vec!["--bind".into(), "127.0.0.1".into()],
        hide_welcome_screen: true,
        ..Default::default()
    };
    match rerun::spawn(&opts) {
        Ok(info) => Ok(format!("rerun+http://127.0.0.1:{}/proxy", info.port)),
        Err(e) => Err(ViewError(format!(
            "--view: cannot start the Rerun viewer ({e}); install it with \
             `pip install -r tools/requirements.txt` (the `rerun` of rerun-sdk, put on the \
             PATH), or give --view HOST:PORT of a running one"
        ))),
    }
}

/// Where each recording goes.
#[derive(Clone, Debug)]
pub(super) struct Targets {
    pub(super) rrd: Option<PathBuf>,
    /// The viewer's `rerun+http://` URL.
    pub(super) url: Option<String>,
}

impl Targets {
    /// The targets of `cfg`: the viewer spawned (or found), the file created.
    pub(super) fn of(cfg: &ViewConfig) -> Result<Targets, ViewError> {
        let url = match &cfg.viewer {
            None => None,
            Some(Viewer::Connect(url)) => Some(url.clone()),
            Some(Viewer::Spawn { port }) => Some(spawn(*port)?),
        };
        if let Some(p) = &cfg.rrd
            && let Err(e) = std::fs::File::create(p)
        {
            return Err(ViewError(format!("--rrd {}: {e}", p.display())));
        }
        Ok(Targets {
            rrd: cfg.rrd.clone(),
            url,
        })
    }
}

/// Start the view's thread for `scene`; the plant's end of its queue.
fn start(scene: Scene, targets: Targets, wait: bool) -> Queue {
    let (tx, rx) = sync_channel(QUEUE);
    let thread = std::thread::Builder::new()
        .name("sixdof-view".into())
        .spawn(move || serve(rx, Sessions::new(scene, targets)));
    match thread {
        Ok(t) => Queue {
            tx: Some(tx),
            wait,
            dropped: 0,
            thread: Some(t),
        },
        Err(e) => {
            eprintln!("view: cannot start its thread ({e}); the flight goes on unseen");
            Queue {
                tx: None,
                wait,
                dropped: 0,
                thread: None,
            }
        }
    }
}

fn serve(rx: Receiver<Msg>, mut sessions: Sessions) {
    while let Ok(m) = rx.recv() {
        match m {
            Msg::Sample(s) => sessions.sample(&s),
            Msg::Event(t, e) => sessions.event(t, &e),
        }
    }
    sessions.close();
}

/// Whether a viewer answers at an address ([`Watched`]).
const CHECKING: u8 = 0;
const ANSWERED: u8 = 1;
const DEAD: u8 = 2;

/// Whether an HTTP/2 server answers at `addr` (`host:port`): it must open with a SETTINGS
/// frame after the client's connection preface (RFC 9113, 3.4), which Rerun's gRPC server
/// (tonic, h2 over cleartext) does at once. Tried until `deadline`.
fn greets(addr: &str, deadline: std::time::Instant) -> bool {
    use std::io::{Read, Write};
    use std::net::ToSocketAddrs;
    while std::time::Instant::now() < deadline {
        let target = addr.to_socket_addrs().ok().and_then(|mut a| a.next());
        if let Some(target) = target
            && let Ok(mut s) = std::net::TcpStream::connect_timeout(&target, Duration::from_secs(1))
        {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            let _ = s.set_read_timeout(Some(left.max(Duration::from_millis(10))));
            let mut hello = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n".to_vec();
            hello.extend_from_slice(&[0, 0, 0, 4, 0, 0, 0, 0, 0]); // an empty SETTINGS frame
            let mut frame = [0u8; 9];
            if s.write_all(&hello).is_ok() && s.read_exact(&mut frame).is_ok() {
                return frame[3] == 4;
            }
            return false;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    false
}

/// The viewer's side of a recording (module documentation of [`super`]). Messages go into
/// a bounded queue ([`Watched::QUEUE`]) that a thread of its own hands to Rerun's gRPC
/// client once the viewer has answered ([`greets`], within 5 s); a full queue drops, a
/// viewer that never answers or goes away has its messages dropped. None of it waits:
/// Rerun's client blocks when its viewer does not read, and only that thread waits then.
/// Said once per run on stderr.
pub(super) struct Watched {
    tx: std::sync::Mutex<Option<SyncSender<rerun::external::re_log_types::LogMsg>>>,
    queued: Arc<AtomicU64>,
    state: Arc<std::sync::atomic::AtomicU8>,
    grpc: Arc<std::sync::OnceLock<GrpcSink>>,
    url: String,
    said: Arc<AtomicBool>,
}

fn say_once(said: &AtomicBool, url: &str, what: &str) {
    if !said.swap(true, Ordering::Relaxed) {
        eprintln!(
            "view: {what} at {url}: the plant runs on; what was meant for the viewer is \
             dropped (the recording file, if any, goes on)"
        );
    }
}

impl Watched {
    /// Messages held for the viewer (the batcher sends a few per second).
    const QUEUE: usize = 1024;

    fn new(url: &str, said: Arc<AtomicBool>) -> Result<Watched, String> {
        let uri: rerun::external::re_uri::ProxyUri = url
            .parse()
            .map_err(|e| format!("--view {url}: not a Rerun proxy URL: {e}"))?;
        let addr = format!("{}:{}", uri.origin.format_host(), uri.origin.port);
        let (tx, rx) = sync_channel::<rerun::external::re_log_types::LogMsg>(Self::QUEUE);
        let queued = Arc::new(AtomicU64::new(0));
        let state = Arc::new(std::sync::atomic::AtomicU8::new(CHECKING));
        let grpc = Arc::new(std::sync::OnceLock::new());
        let w = Watched {
            tx: std::sync::Mutex::new(Some(tx)),
            queued: queued.clone(),
            state: state.clone(),
            grpc: grpc.clone(),
            url: url.to_string(),
            said: said.clone(),
        };
        let url = url.to_string();
        // detached: it may wait inside Rerun's client as long as the viewer does
        let spawned = std::thread::Builder::new()
            .name("sixdof-viewer".into())
            .spawn(move || {
                let deadline = std::time::Instant::now() + Duration::from_secs(5);
                if !greets(&addr, deadline) {
                    state.store(DEAD, Ordering::Relaxed);
                    say_once(&said, &url, "no viewer answered within 5 s");
                    for _ in rx {
                        queued.fetch_sub(1, Ordering::Relaxed);
                    }
                    return;
                }
                let sink = grpc.get_or_init(|| GrpcSink::new(uri));
                state.store(ANSWERED, Ordering::Relaxed);
                for msg in rx {
                    sink.send(msg);
                    queued.fetch_sub(1, Ordering::Relaxed);
                }
            });
        spawned.map_err(|e| format!("cannot start the viewer's thread: {e}"))?;
        Ok(w)
    }
}

impl LogSink for Watched {
    fn send(&self, msg: rerun::external::re_log_types::LogMsg) {
        if let Some(g) = self.grpc.get()
            && let GrpcSinkConnectionState::Disconnected(_) = g.status()
        {
            say_once(&self.said, &self.url, "the viewer went away");
            return;
        }
        if self.state.load(Ordering::Relaxed) == DEAD {
            return;
        }
        let tx = self.tx.lock().ok().and_then(|t| t.clone());
        if let Some(tx) = tx {
            self.queued.fetch_add(1, Ordering::Relaxed);
            if tx.try_send(msg).is_err() {
                self.queued.fetch_sub(1, Ordering::Relaxed);
                say_once(
                    &self.said,
                    &self.url,
                    "the viewer takes no data (no viewer answered, or it cannot keep up)",
                );
            }
        }
    }

    /// Waits for the queue to reach a viewer that answered, at most `timeout` and never
    /// over 2 s; returns at once while the viewer has not answered yet (Rerun flushes every
    /// new set of sinks, on the view's thread: waiting there for a viewer that may never
    /// answer would fill the plant's queue).
    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        if self.state.load(Ordering::Relaxed) != ANSWERED {
            return Ok(());
        }
        let until = std::time::Instant::now() + timeout.min(Duration::from_secs(2));
        while self.state.load(Ordering::Relaxed) != DEAD
            && self.queued.load(Ordering::Relaxed) > 0
            && std::time::Instant::now() < until
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        match self.grpc.get() {
            Some(g) if self.state.load(Ordering::Relaxed) == ANSWERED => {
                let left = until.saturating_duration_since(std::time::Instant::now());
                g.flush_blocking(left).or(Ok(()))
            }
            _ => Ok(()),
        }
    }
}

impl Drop for Watched {
    fn drop(&mut self) {
        if self.state.load(Ordering::Relaxed) == CHECKING {
            say_once(
                &self.said,
                &self.url,
                "no viewer answered before the flight ended",
            );
        }
        if let Ok(mut tx) = self.tx.lock() {
            *tx = None;
        }
    }
}

/// The next session's start and events, held until its first step.
#[derive(Default)]
struct Pending {
    start: Option<Sample>,
    events: Vec<(f64, Event)>,
}

/// A recording per autopilot session (module documentation of [`super`]).
pub(super) struct Sessions {
    scene: Scene,
    targets: Targets,
    number: u32,
    current: Option<Recording>,
    /// Whether the current recording holds a stepped sample (not only a start).
    stepped: bool,
    /// After a reset of a stepped recording: the next session's start and events, held
    /// until its first step opens its recording.
    pending: Option<Pending>,
    said: Arc<AtomicBool>,
    failed: bool,
}

impl Sessions {
    pub(super) fn new(scene: Scene, targets: Targets) -> Sessions {
        let mut s = Sessions {
            scene,
            targets,
            number: 0,
            current: None,
            stepped: false,
            pending: None,
            said: Arc::new(AtomicBool::new(false)),
            failed: false,
        };
        s.open_next();
        s
    }

    fn fail(&mut self, what: &str, e: impl std::fmt::Display) {
        if !self.failed {
            eprintln!("view: {what}: {e}; the view stops, the plant runs on");
        }
        self.failed = true;
        self.current = None;
    }

    /// The sinks of recording `n`.
    fn stream(&self, n: u32) -> Result<RecordingStream, String> {
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        if let Some(p) = &self.targets.rrd {
            let path = numbered(p, n);
            let f = FileSink::new(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            sinks.push(Box::new(f));
        }
        if let Some(url) = &self.targets.url {
            sinks.push(Box::new(Watched::new(url, self.said.clone())?));
        }
        let rec = RecordingStreamBuilder::new("sixdof")
            .recording_name(format!("{} session {n}", self.scene.paths.name))
            .buffered()
            .map_err(|e| e.to_string())?;
        rec.set_sinks(sinks);
        Ok(rec)
    }

    fn open_next(&mut self) {
        self.close_current();
        self.number += 1;
        self.stepped = false;
        match self.stream(self.number) {
            Ok(rec) => match Recording::new(rec, self.scene.clone()) {
                Ok(r) => self.current = Some(r),
                Err(e) => self.fail("cannot start the recording", e),
            },
            Err(e) => self.fail("cannot open the recording", e),
        }
    }

    fn close_current(&mut self) {
        if let Some(r) = self.current.take() {
            let _ = r.stream().flush_with_timeout(Duration::from_secs(10));
        }
    }

    pub(super) fn sample(&mut self, s: &Sample) {
        if let Some(pending) = &mut self.pending {
            if s.steps == 0 {
                pending.start = Some(*s);
                return;
            }
            let Pending { start, events } = self.pending.take().unwrap_or_default();
            self.open_next();
            for (t, e) in events {
                self.event(t, &e);
            }
            if let Some(s0) = start {
                self.sample(&s0);
            }
        }
        if !self.stepped && s.steps == 0 && self.current.as_ref().is_some_and(|r| r.samples() > 0) {
            return; // the start again (a reset before any step): recorded already
        }
        self.stepped |= s.steps > 0;
        if let Some(r) = &mut self.current
            && let Err(e) = r.sample(s)
        {
            self.fail("logging a sample", e);
        }
    }

    pub(super) fn event(&mut self, t_s: f64, e: &Event) {
        if let Some(pending) = &mut self.pending {
            pending.events.push((t_s, *e));
            return;
        }
        if *e == Event::Reset {
            if self.stepped {
                self.pending = Some(Pending::default());
            }
            return;
        }
        if let Some(r) = &self.current
            && let Err(err) = r.event(t_s, e)
        {
            self.fail("logging an event", err);
        }
    }

    /// A text event at `t_s` (a level of Rerun's `TextLogLevel`).
    pub(super) fn note(&mut self, t_s: f64, level: &str, text: &str) {
        if let Some(r) = &self.current
            && let Err(e) = r.note(t_s, level, text)
        {
            self.fail("logging an event", e);
        }
    }

    pub(super) fn close(&mut self) {
        self.close_current();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plant's end of the queue with a view's thread that never takes anything out:
    /// `put` returns at once, the queue holds [`QUEUE`], the rest is dropped and counted.
    #[test]
    fn a_full_queue_drops_and_counts_instead_of_waiting() {
        let (tx, rx) = sync_channel(QUEUE);
        let mut q = Queue {
            tx: Some(tx),
            wait: false,
            dropped: 0,
            thread: None,
        };
        for i in 0..QUEUE + 10 {
            q.sample(&Sample {
                steps: i as u64,
                ..Sample::default()
            });
        }
        q.event(1.0, &Event::Reset);
        assert_eq!(q.dropped, 11);
        assert_eq!(rx.try_iter().count(), QUEUE);
    }
}
