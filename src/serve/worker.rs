//! One connection's engine, on a thread of its own: JPEG frames decoded and pushed to a live
//! [`Engine`], commands carried out, every answer sent back as a [`ToPage`] message.
//!
//! The connection hands jobs over a bounded channel and counts what it could not hand over, so a
//! page that sends faster than the engine keeps up loses frames, never memory.

use std::io::Cursor;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::Receiver;
use std::time::Instant;

use tokio::sync::mpsc::Sender;

use super::copying::Copying;
use super::limits::Limits;
use super::protocol::{EventReport, FrameReport, FromPage, Hello, ToPage};
use super::robot::Motions;
use super::store::ModelStore;
use super::teach::Teacher;
use crate::classify::Classifier;
use crate::frame::RgbFrame;
use crate::live::{Engine, Phase, Seen, Spotter};
use crate::model::Model;
use crate::track::TrackerConfig;
use crate::{Error, Result};

/// Work for a connection's engine.
pub enum Job {
    /// A binary message: a JPEG frame, numbered among those received, and when it arrived.
    Frame { seq: u64, bytes: axum::body::Bytes, arrived: Instant },
    /// A command from the page.
    Command(FromPage),
}

/// Counters the connection and its worker share.
#[derive(Default)]
pub struct Counters {
    /// Frames waiting for the worker.
    pub in_flight: AtomicUsize,
    /// Frames dropped because the worker was busy.
    pub dropped: AtomicU64,
    /// Messages refused by the rate limit.
    pub limited: AtomicU64,
}

/// Decodes a JPEG message into an RGB frame, refusing anything else and frames over the limits.
pub fn decode_jpeg(bytes: &[u8], limits: &Limits) -> Result<RgbFrame> {
    if !bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        return Err(Error::data(
            "a binary message must be one JPEG image (it does not start with a JPEG marker)",
        ));
    }
    let mut reader = image::ImageReader::with_format(Cursor::new(bytes), image::ImageFormat::Jpeg);
    let mut l = image::Limits::default();
    l.max_image_width = Some(limits.max_side);
    l.max_image_height = Some(limits.max_side);
    l.max_alloc = Some(64 << 20);
    reader.limits(l);
    let img = reader
        .decode()
        .map_err(|e| Error::data(format!("the frame is not a JPEG image that can be decoded: {e}")))?;
    let rgb = img.into_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    Ok(RgbFrame { width: w, height: h, data: rgb.into_raw() })
}

/// What the engine made of one frame, for its report.
struct Sight {
    phase: Phase,
    cue: (f64, f64),
    seen: Seen,
    size: (usize, usize),
}

/// A connection's engine and everything it answers with.
pub struct Worker {
    store: ModelStore,
    motions: Motions,
    limits: Limits,
    counters: Arc<Counters>,
    out: Sender<String>,
    name: String,
    model: Option<Arc<Model>>,
    engine: Option<Engine>,
    size: Option<(usize, usize)>,
    started: Instant,
    last_t: f64,
    teacher: Teacher,
    copying: Copying,
}

impl Worker {
    /// A worker recognising with the store's model `name` (none when it has no such model).
    pub fn new(
        store: ModelStore,
        motions: Motions,
        limits: Limits,
        counters: Arc<Counters>,
        out: Sender<String>,
        name: &str,
        pointing_tracker: TrackerConfig,
    ) -> Worker {
        let model = store.get(name);
        Worker {
            store,
            motions,
            limits,
            counters,
            out,
            name: name.to_string(),
            model,
            engine: None,
            size: None,
            started: Instant::now(),
            last_t: -1.0,
            teacher: Teacher::new(pointing_tracker),
            copying: Copying::new(),
        }
    }

    /// Serves jobs until the connection drops its end of the channel.
    pub fn run(mut self, jobs: Receiver<Job>) {
        self.hello();
        while let Ok(job) = jobs.recv() {
            let ok = match job {
                Job::Frame { seq, bytes, arrived } => {
                    self.counters.in_flight.fetch_sub(1, Ordering::AcqRel);
                    self.frame(seq, &bytes, arrived)
                }
                Job::Command(c) => self.command(c),
            };
            if !ok {
                break;
            }
        }
        // The page has gone: a gesture under way has nobody to be told to.
    }

    /// Sends `m`; false when the connection has gone.
    fn send(&self, m: ToPage) -> bool {
        self.out.blocking_send(m.to_text()).is_ok()
    }

    fn error(&self, message: &str) -> bool {
        self.send(ToPage::error(message))
    }

    fn hello(&self) -> bool {
        let model = self.model.as_deref();
        self.send(ToPage::Hello(Hello {
            models: self.store.names(),
            model: self.name.clone(),
            classes: model.map(|m| m.classes.clone()).unwrap_or_default(),
            tracks_hand: model.is_some_and(|m| m.pipeline.tracker().is_some()),
            rest_pose: self.motions.rest_pose(),
            copies: self.copying.available(),
            copying: self.copying.on(),
        }))
    }

    fn frame(&mut self, seq: u64, bytes: &[u8], arrived: Instant) -> bool {
        let frame = match decode_jpeg(bytes, &self.limits) {
            Ok(f) => f,
            Err(e) => return self.error(&e.to_string()),
        };
        let mut t = arrived.duration_since(self.started).as_secs_f64();
        if t <= self.last_t {
            t = self.last_t + 1e-6;
        }
        self.last_t = t;
        let size = (frame.width, frame.height);
        // The copy first, so that it works while the engine does.
        if let Err(e) = self.copying.offer(&frame, t) {
            let _ = self.copying.set(false);
            if !self.error(&e.to_string()) {
                return false;
            }
        }
        if self.teacher.recording() {
            if let Err(e) = self.teacher.push(frame, t) {
                return self.error(&e.to_string());
            }
            let sight = Sight { phase: Phase::Moving, cue: (0.0, 0.0), seen: Seen::default(), size };
            let report = self.report(seq, t, sight, arrived);
            return self.send(report);
        }
        if self.size != Some(size) {
            // One engine stream has one frame size: a new size starts a new stream.
            self.engine = None;
            self.size = Some(size);
        }
        let Some(model) = self.model.clone() else {
            return self.error(&format!("there is no model called {:?}: choose one of the list", self.name));
        };
        if self.engine.is_none() {
            match Engine::new((*model).clone()) {
                Ok(e) => self.engine = Some(e),
                Err(e) => return self.error(&e.to_string()),
            }
        }
        let Some(engine) = self.engine.as_mut() else { return true };
        let events = match engine.push(&frame, t) {
            Ok(ev) => ev,
            Err(e) => return self.error(&e.to_string()),
        };
        let cue = engine.last_cue();
        let phase = if events.is_empty() { engine.watch().phase() } else { Phase::Recognising };
        let stats = engine.stats();
        let seen = engine.last_seen();
        let sight = Sight { phase, cue: (cue.motion, cue.away), seen, size };
        let report = self.report(seq, t, sight, arrived);
        if !self.send(report) {
            return false;
        }
        for e in &events {
            let robot = self.motions.answer(e.label.as_deref(), e.path.as_ref(), &model.motions);
            let lower = model.classifier.kind().lower_is_better();
            if !self.send(ToPage::Event(EventReport::new(e, lower, robot, stats))) {
                return false;
            }
        }
        true
    }

    fn report(&mut self, seq: u64, t: f64, sight: Sight, arrived: Instant) -> ToPage {
        let Sight { phase, cue, seen, size } = sight;
        ToPage::Frame(FrameReport {
            seq,
            t,
            phase,
            motion: cue.0,
            away: cue.1,
            width: size.0,
            height: size.1,
            region: seen.region,
            tip: seen.tip,
            tip_followed: seen.followed,
            ms: arrived.elapsed().as_secs_f64() * 1e3,
            dropped: self.counters.dropped.load(Ordering::Relaxed),
            limited: self.counters.limited.load(Ordering::Relaxed),
            recording: self.teacher.recording(),
            robot_pose: self.copying.latest(),
        })
    }

    fn command(&mut self, c: FromPage) -> bool {
        match c {
            FromPage::Model { name } => match self.store.get(&name) {
                Some(m) => {
                    self.model = Some(m);
                    self.name = name;
                    self.engine = None;
                    self.hello()
                }
                None => self.error(&format!("there is no model called {name:?}: choose one of the list")),
            },
            FromPage::Teach { kind } => match self.teacher.set_kind(kind) {
                Ok(v) => self.send(ToPage::Take(v)),
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::TakeStart { gesture } => match self.teacher.start(&gesture) {
                Ok(()) => true,
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::TakeEnd => match self.teacher.end() {
                Ok(v) => self.send(ToPage::Take(v)),
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::TakeDelete { gesture, index } => match self.teacher.delete(&gesture, index) {
                Ok(v) => self.send(ToPage::Take(v)),
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::Train => match self.teacher.train() {
                Ok((model, v)) => {
                    let model = Arc::new(model);
                    self.model = Some(model);
                    self.name = "taught (unsaved)".into();
                    self.engine = None;
                    self.send(ToPage::Trained(v))
                }
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::Copy { on } => match self.copying.set(on) {
                Ok(()) => self.hello(),
                Err(e) => self.error(&e.to_string()),
            },
            FromPage::Save { name } => {
                if let Err(e) = super::store::check_name(&name) {
                    return self.error(&e.to_string());
                }
                let Some(model) = self.teacher.trained() else {
                    return self.error("nothing to save: record takes of two gestures and train first");
                };
                match self.store.save(&name, model.clone()) {
                    Ok(_) => {
                        self.name = name.clone();
                        let download = format!("/api/models/{name}");
                        self.send(ToPage::Saved { name, download }) && self.hello()
                    }
                    Err(e) => self.error(&e.to_string()),
                }
            }
        }
    }
}
