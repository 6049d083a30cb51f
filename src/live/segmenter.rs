//! Where movements start and end, from the per-frame [`Cue`] alone: a state machine with
//! hysteresis (start above one level for some frames, go on above a lower one), an end after a
//! quiet spell (and, for whole-frame gestures, back at rest), a refractory time after each event,
//! and the shortest and longest durations. It sees no pixels, so every rule is tested on numbers.

use super::config::LiveConfig;
use super::motion::Cue;

/// What the engine is doing, for a status line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Nothing moves.
    Idle,
    /// A movement is under way.
    Moving,
    /// A movement has ended and its frames are being recognised.
    Recognising,
}

/// What one frame changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Nothing new.
    Nothing,
    /// A movement started at `start` (the first of its `start_frames` moving frames).
    Started { start: f64 },
    /// A movement of a usable length ended: it moved from `start` to `end`.
    Ended { start: f64, end: f64 },
    /// A movement ended too soon after it started to be a gesture.
    TooShort { start: f64, end: f64 },
    /// A movement has gone on longer than `max_s` (from `start` to `now`); what follows until the
    /// scene is quiet again belongs to it.
    Overlong { start: f64, now: f64 },
}

/// What to do with the rest background after this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rest {
    /// Leave it.
    Keep,
    /// Move it towards this frame (the scene is idle).
    Learn,
    /// Replace it with this frame (a cut, or a still scene that is not the old rest).
    Reset,
}

/// One frame's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub step: Step,
    pub rest: Rest,
    /// The frame moves enough to extend a movement under way (its arrival is the latency's origin).
    pub active: bool,
    /// The frame is a cut: earlier frames show another scene.
    pub cut: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    // `low_since`: the first frame of the current run above `stop_motion`, where a confirmed
    // movement is taken to have begun (the lower hysteresis level, backwards as forwards).
    Idle { run: usize, onset: f64, low_since: Option<f64> },
    Moving { start: f64, last_active: f64, peak_away: f64 },
    Overlong { last_active: f64 },
}

/// The segmentation state of one stream.
#[derive(Clone, Debug)]
pub struct Segmenter {
    cfg: LiveConfig,
    state: State,
    refractory_until: f64,
    last_t: Option<f64>,
}

impl Segmenter {
    /// A segmenter with validated settings, idle.
    pub fn new(cfg: LiveConfig) -> Segmenter {
        Segmenter {
            cfg,
            state: State::Idle { run: 0, onset: 0.0, low_since: None },
            refractory_until: f64::NEG_INFINITY,
            last_t: None,
        }
    }

    /// The phase, as far as segmentation knows (never `Recognising`).
    pub fn phase(&self) -> Phase {
        match self.state {
            State::Idle { .. } => Phase::Idle,
            State::Moving { .. } | State::Overlong { .. } => Phase::Moving,
        }
    }

    /// The start of the movement under way, if any (not an overlong one).
    pub fn moving_since(&self) -> Option<(f64, f64)> {
        match self.state {
            State::Moving { start, last_active, .. } => Some((start, last_active)),
            _ => None,
        }
    }

    /// Makes the movement under way overlong (its frames no longer fit): what follows until the
    /// scene is quiet belongs to it.
    pub fn force_overlong(&mut self) {
        if let State::Moving { last_active, .. } = self.state {
            self.state = State::Overlong { last_active };
        }
    }

    /// True when the frame at `t` with `cue` leaves the movement under way waiting for its rest:
    /// still for `quiet_s`, not back at the rest background, not yet held `hold_max_s`. Only
    /// then is the pose worth asking ([`Segmenter::step`]).
    pub fn awaits_rest(&self, t: f64, cue: &Cue) -> bool {
        let c = &self.cfg;
        match self.state {
            State::Moving { last_active, peak_away, .. } => {
                let quiet = t - last_active;
                c.rest_check
                    && cue.motion < c.stop_motion
                    && cue.jump < c.cut_motion
                    && quiet >= c.quiet_s
                    && quiet < c.hold_max_s.max(c.quiet_s)
                    && cue.away > c.rest_share * peak_away.max(cue.away)
            }
            _ => false,
        }
    }

    /// Feeds the cue of the frame at time `t` (seconds, increasing), and whether the body is
    /// seen at rest in it (the signer's hands down; false when not asked): a movement waiting
    /// for its rest then ends as if the frame were back at it.
    pub fn step(&mut self, t: f64, cue: Cue, body_rests: bool) -> Outcome {
        let c = &self.cfg;
        let dt = self.last_t.map_or(0.0, |l| t - l);
        self.last_t = Some(t);
        let cut = cue.jump >= c.cut_motion;
        let active = cue.motion >= c.stop_motion;
        let mut out = Outcome { step: Step::Nothing, rest: Rest::Keep, active, cut };
        match &mut self.state {
            State::Idle { run, onset, low_since } => {
                if cut {
                    // A new scene is no movement's onset: learn it as the rest.
                    (*run, *low_since) = (0, None);
                    out.rest = Rest::Reset;
                    return out;
                }
                let refractory = t < self.refractory_until;
                *low_since = if active && !refractory { low_since.or(Some(t)) } else { None };
                if cue.motion < c.start_motion || refractory {
                    *run = 0;
                    out.rest = if cut { Rest::Reset } else { Rest::Learn };
                    return out;
                }
                if *run == 0 {
                    *onset = t;
                }
                *run += 1;
                if *run >= c.start_frames {
                    // Back to where the low level was crossed, at most a pre-roll earlier.
                    let start = low_since.map_or(*onset, |l| l.max(*onset - c.preroll_s).min(*onset));
                    self.state = State::Moving { start, last_active: t, peak_away: cue.away };
                    out.step = Step::Started { start };
                }
            }
            State::Moving { start, last_active, peak_away } => {
                if cut {
                    // Another scene: the movement ended on the frame before it.
                    let (start, last) = (*start, *last_active);
                    out.rest = Rest::Reset;
                    out.active = false;
                    out.step = self.end_movement(t, start, last);
                    return out;
                }
                *peak_away = peak_away.max(cue.away);
                if active {
                    *last_active = t;
                }
                let (start, last) = (*start, *last_active);
                if t - start > c.max_s {
                    self.state = State::Overlong { last_active: last };
                    out.step = Step::Overlong { start, now: t };
                    return out;
                }
                let quiet = t - last;
                let scene_rests = !c.rest_check || cue.away <= c.rest_share * *peak_away;
                let at_rest = scene_rests || body_rests;
                if (quiet >= c.quiet_s && at_rest) || quiet >= c.hold_max_s.max(c.quiet_s) {
                    // A rest the scene does not show (the body's) is the new rest background.
                    out.rest = if scene_rests { Rest::Learn } else { Rest::Reset };
                    // Change over a lag of several frames goes on for that long after the hand
                    // stops: the movement ended that much (less one frame) before its last
                    // active frame.
                    let back = c.motion_lag_s - dt;
                    let last = if back > 1e-6 { (last - back).max(start) } else { last };
                    out.step = self.end_movement(t, start, last);
                }
            }
            State::Overlong { last_active } => {
                if active {
                    *last_active = t;
                }
                if t - *last_active >= c.quiet_s {
                    self.state = State::Idle { run: 0, onset: t, low_since: None };
                    out.rest = Rest::Reset;
                }
            }
        }
        out
    }

    /// The movement from `start` to `end` is over at `t`: idle again, and `Ended` (with the
    /// refractory time) if it lasted long enough to be a gesture, `TooShort` if not.
    fn end_movement(&mut self, t: f64, start: f64, end: f64) -> Step {
        self.state = State::Idle { run: 0, onset: t, low_since: None };
        if end - start < self.cfg.min_s {
            return Step::TooShort { start, end };
        }
        self.refractory_until = t + self.cfg.refractory_s;
        Step::Ended { start, end }
    }

    /// Ends the stream: the movement under way, if it is long enough, as `Ended`.
    pub fn finish(&mut self) -> Step {
        let step = match self.state {
            State::Moving { start, last_active, .. } if last_active - start >= self.cfg.min_s => {
                Step::Ended { start, end: last_active }
            }
            State::Moving { start, last_active, .. } => Step::TooShort { start, end: last_active },
            _ => Step::Nothing,
        };
        self.state = State::Idle { run: 0, onset: 0.0, low_since: None };
        step
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `cues` at 30 fps and returns the steps that are not `Nothing`, with their frame. The
    /// cues are frame to frame (a lag of one frame), unless `cfg` says otherwise.
    fn run(cfg: LiveConfig, cues: &[(f64, f64)]) -> Vec<(usize, Step)> {
        run_lagged(LiveConfig { motion_lag_s: 1.0 / 30.0, ..cfg }, cues)
    }

    fn run_lagged(cfg: LiveConfig, cues: &[(f64, f64)]) -> Vec<(usize, Step)> {
        let mut s = Segmenter::new(cfg);
        let mut out = Vec::new();
        for (i, &(motion, away)) in cues.iter().enumerate() {
            let o = s.step(i as f64 / 30.0, Cue { motion, away, jump: motion }, false);
            if o.step != Step::Nothing {
                out.push((i, o.step));
            }
        }
        if let f @ (Step::Ended { .. } | Step::TooShort { .. }) = s.finish() {
            out.push((cues.len(), f));
        }
        out
    }

    fn burst(rest: usize, moving: usize, away_after: f64) -> Vec<(f64, f64)> {
        let mut v = vec![(0.0, 0.0); rest];
        v.extend(vec![(0.05, 0.1); moving]);
        v.extend(vec![(0.0, away_after); rest]);
        v
    }

    #[test]
    fn one_burst_gives_one_event_with_its_bounds() {
        let steps = run(LiveConfig::default(), &burst(10, 30, 0.0));
        let (start, end) = (10.0 / 30.0, 39.0 / 30.0);
        assert_eq!(steps.len(), 2, "{steps:?}");
        assert_eq!(steps[0], (11, Step::Started { start }));
        // Ended once quiet_s (0.15 s: 5 frames) of stillness has passed after the last moving frame.
        assert_eq!(steps[1], (44, Step::Ended { start, end }));
    }

    #[test]
    fn change_over_a_lag_ends_the_movement_a_lag_earlier() {
        // Measured over 0.2 s (6 frames), motion lasts 5 frames past the hand's last move.
        let cfg = LiveConfig { motion_lag_s: 0.2, ..LiveConfig::default() };
        let steps = run_lagged(cfg, &burst(10, 30, 0.0));
        assert_eq!(steps[1].1, Step::Ended { start: 10.0 / 30.0, end: 34.0 / 30.0 }, "{steps:?}");
    }

    #[test]
    fn a_single_flash_and_a_twitch_are_no_gesture() {
        let mut cues = vec![(0.0, 0.0); 10];
        cues.push((0.9, 0.9));
        cues.extend(vec![(0.0, 0.0); 10]);
        assert!(run(LiveConfig::default(), &cues).is_empty());
        let steps = run(LiveConfig::default(), &burst(10, 6, 0.0));
        assert!(matches!(steps[1].1, Step::TooShort { .. }), "{steps:?}");
    }

    #[test]
    fn a_hold_away_from_rest_does_not_cut_a_sign() {
        // Moving, a 0.4 s hold with the arm up (away), moving again, back at rest.
        let mut cues = vec![(0.0, 0.0); 10];
        cues.extend(vec![(0.05, 0.1); 20]);
        cues.extend(vec![(0.0, 0.1); 12]);
        cues.extend(vec![(0.05, 0.1); 20]);
        cues.extend(vec![(0.0, 0.01); 10]);
        let steps = run(LiveConfig::default(), &cues);
        assert_eq!(steps.len(), 2, "{steps:?}");
        assert_eq!(steps[1].1, Step::Ended { start: 10.0 / 30.0, end: 61.0 / 30.0 });
        // Without the rest check the hold ends the movement.
        let steps = run(LiveConfig { rest_check: false, ..LiveConfig::default() }, &cues);
        assert_eq!(steps.iter().filter(|s| matches!(s.1, Step::Ended { .. })).count(), 2, "{steps:?}");
        // A still scene that never returns to rest ends after hold_max_s.
        let mut cues = burst(10, 30, 0.1);
        cues.extend(vec![(0.0, 0.1); 40]);
        let steps = run(LiveConfig::default(), &cues);
        let hold_frames = (LiveConfig::default().hold_max_s * 30.0).round() as usize;
        assert!((39 + hold_frames..=40 + hold_frames).contains(&steps[1].0), "{steps:?}");
    }

    #[test]
    fn a_hold_ends_when_the_body_rests_and_not_before() {
        // Moving, then still with the scene away from its rest background (the signer sat back
        // a little differently): the whole-frame check alone waits hold_max_s.
        let cfg = LiveConfig { motion_lag_s: 1.0 / 30.0, ..LiveConfig::default() };
        let mut cues = vec![(0.0, 0.0); 10];
        cues.extend(vec![(0.05, 0.1); 30]);
        cues.extend(vec![(0.0, 0.1); 50]);
        let quiet_frames = (cfg.quiet_s * 30.0).round() as usize;
        // The pose says the hands rest from frame `down` on.
        let ends = |down: usize| -> (Vec<usize>, Vec<usize>) {
            let mut s = Segmenter::new(cfg.clone());
            let (mut asked, mut ended) = (Vec::new(), Vec::new());
            for (i, &(motion, away)) in cues.iter().enumerate() {
                let (t, cue) = (i as f64 / 30.0, Cue { motion, away, jump: motion });
                let waits = s.awaits_rest(t, &cue);
                if waits {
                    asked.push(i);
                }
                let o = s.step(t, cue, waits && i >= down);
                if let Step::Ended { end, .. } = o.step {
                    assert!((end - 39.0 / 30.0).abs() < 1e-9, "{o:?}");
                    assert_eq!(o.rest, Rest::Reset, "the body's rest is the new background");
                    ended.push(i);
                }
            }
            (asked, ended)
        };
        // Asked from quiet_s after the last moving frame; the first yes ends the movement.
        let (asked, ended) = ends(0);
        assert_eq!(asked, vec![39 + quiet_frames], "{asked:?}");
        assert_eq!(ended, vec![39 + quiet_frames]);
        // Hands still raised for a while (a hold in the sign): asked each frame, ended when down.
        let (asked, ended) = ends(55);
        assert_eq!(asked, (39 + quiet_frames..=55).collect::<Vec<_>>());
        assert_eq!(ended, vec![55]);
        // Never down: hold_max_s ends it, and the pose is not asked past it.
        let (asked, ended) = ends(usize::MAX);
        let hold_frames = (cfg.hold_max_s * 30.0).round() as usize;
        assert!((39 + hold_frames..=40 + hold_frames).contains(&ended[0]), "{ended:?}");
        assert!(asked.iter().all(|&i| i < ended[0]), "{asked:?}");
        // Back at the rest background by itself: nothing to ask.
        let mut s = Segmenter::new(cfg.clone());
        let mut asked = 0;
        for (i, &(motion, _)) in cues.iter().enumerate() {
            let cue = Cue { motion, away: if i < 40 { 0.1 } else { 0.0 }, jump: motion };
            asked += usize::from(s.awaits_rest(i as f64 / 30.0, &cue));
            s.step(i as f64 / 30.0, cue, false);
        }
        assert_eq!(asked, 0);
    }

    #[test]
    fn refractory_and_overlong() {
        // A second burst right after the first is its tail; after the refractory time it counts.
        let mut cues = burst(10, 30, 0.0);
        cues.truncate(45);
        cues.extend(vec![(0.05, 0.1); 20]);
        cues.extend(vec![(0.0, 0.0); 10]);
        let starts = run(LiveConfig::default(), &cues)
            .into_iter()
            .filter(|s| matches!(s.1, Step::Started { .. }))
            .map(|s| s.0)
            .collect::<Vec<_>>();
        // Ended at 44, refractory 0.2 s = 6 frames: a start confirmed at frame 51 (52 if the
        // refractory's end rounds past frame 50).
        assert_eq!(starts.len(), 2, "{starts:?}");
        assert!(starts[0] == 11 && (51..=52).contains(&starts[1]), "{starts:?}");

        let cfg = LiveConfig { max_s: 1.0, ..LiveConfig::default() };
        let steps = run(cfg, &burst(5, 100, 0.0));
        assert!(matches!(steps[1].1, Step::Overlong { .. }), "{steps:?}");
        assert_eq!(steps.len(), 2, "{steps:?}");
    }

    #[test]
    fn a_cut_ends_a_movement_on_the_frame_before_it_and_starts_none() {
        // Moving, then another scene at frame 40 (most pixels change at once), then still.
        let mut cues = vec![(0.0, 0.0); 10];
        cues.extend(vec![(0.05, 0.1); 30]);
        cues.push((0.8, 0.8));
        cues.extend(vec![(0.0, 0.0); 20]);
        let steps = run(LiveConfig::default(), &cues);
        assert_eq!(
            steps,
            vec![
                (11, Step::Started { start: 10.0 / 30.0 }),
                (40, Step::Ended { start: 10.0 / 30.0, end: 39.0 / 30.0 })
            ]
        );
        // A cut while idle is no movement either.
        let mut s = Segmenter::new(LiveConfig::default());
        s.step(0.0, Cue::default(), false);
        let o = s.step(1.0 / 30.0, Cue { motion: 0.8, away: 0.8, jump: 0.8 }, false);
        assert!(o.cut && o.rest == Rest::Reset && o.step == Step::Nothing, "{o:?}");
        let o = s.step(2.0 / 30.0, Cue { motion: 0.8, away: 0.0, jump: 0.0 }, false);
        assert!(!o.cut && s.phase() == Phase::Idle, "one frame over the lag is no start: {o:?}");
    }

    #[test]
    fn the_stream_ending_mid_movement_ends_it() {
        let steps = run(LiveConfig::default(), &vec![(0.05, 0.1); 30]);
        assert_eq!(steps.last().unwrap(), &(30, Step::Ended { start: 0.0, end: 29.0 / 30.0 }));
    }
}
