//! `mudra bench`: per-call timings under the key names of `../shared/tools/peer_bench.py`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use mudra::bench;
use mudra::pipeline::PipelineConfig;
use mudra::presets;
use mudra::track::learned::Models;
use mudra::track::{HandModels, ModelSize, TrackMethod, TrackerConfig};

#[derive(Args, Debug)]
#[command(after_help = "\
Every stage is timed on one thread (the calling one), but for the holistic tracker, which tracks \
a clip's poses on a second thread ahead of its hands on the first (holistic_frame_ms with the \
lite hand model, the default, holistic_full_frame_ms with MediaPipe Holistic's own full one; \
MediaPipe's Holistic graph also runs its stages on threads of its own); \"threads\" in the JSON is rayon's pool \
in the run (RAYON_NUM_THREADS=1 for the documented figures). The trackers' keys (track_*, \
mediapipe_frame_us, hand_landmark_us, learned_detect_us and their shares) are timed on the \
shared clip ../shared/data/egogestar/videos/circlecc/2.mp4; without it (or without ffmpeg) they \
are left out with a note on stderr, and track_frame_us_synthetic / track_gesture_ms_synthetic \
time 90 synthetic frames instead. The learned and hybrid keys need scripts/fetch-models.sh. \
docs/MEASUREMENTS.md has the figures and scripts/measure.sh bench the command that stamps them.")]
pub struct BenchArgs {
    /// Print one JSON object (the peer's key names) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Video files to time end to end against `ffmpeg -i FILE -vf scale=150:140 -f null -`.
    #[arg(long = "video", value_name = "FILE")]
    pub videos: Vec<PathBuf>,
    /// Runs per video (median reported).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Seconds of generated 640x480, 30 fps stream for the live keys (live_*), pushed at full
    /// speed; 3600 (an hour) is the documented figure for memory staying flat.
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    pub live_seconds: f64,
    /// Leave out MediaPipe Hands and Holistic. By default Hands is timed on the trackers' clip, Holistic on
    /// three shared sign clips beside the holistic tracker, in the same run
    /// where scripts/fetch-models.sh installed it (or under $MUDRA_MEDIAPIPE_PYTHON), and each
    /// tracker's time is also given as a share of MediaPipe's (`track_frame_share_mediapipe*`).
    #[arg(long)]
    pub no_peer: bool,
}

pub fn run(a: &BenchArgs) -> anyhow::Result<ExitCode> {
    bench::live::check_seconds(a.live_seconds)?;
    let mut out = serde_json::Map::new();
    let mut put = |k: &str, v: f64| {
        if !a.json {
            // Shares and other small figures need more digits than microseconds do.
            let digits = if v.abs() < 1.0 { 4 } else { 2 };
            eprintln!("{k:<42} {v:>10.digits$}");
        }
        out.insert(k.to_string(), serde_json::json!(v));
    };
    put("orientation_hist_us", bench::features::orientation_hist_us());
    put("fourier_hist_us", bench::features::fourier_hist_us());
    put("bhattacharyya_us", bench::classify::bhattacharyya_us());
    put("hmm_score_us", bench::hmm::hmm_score_us());
    put("hmm_fit_ms", bench::hmm::hmm_fit_ms());
    put("dtw_us", bench::dtw::dtw_us());
    put("resize_frame_us", bench::track::resize_frame_us());
    // The trackers' figures are the bench clip's. Without it they are left out, never filled
    // with other frames' figures under the same keys: the synthetic frames' cost is named so.
    match bench::track::track_timing() {
        Ok(track) => clip_timings(a, track, &mut put)?,
        Err(e) => {
            eprintln!(
                "track_*, mediapipe_*, hand_landmark_*, learned_detect_*: left out, {e}; \
                 track_frame_us_synthetic times 90 synthetic frames instead"
            );
            let s = bench::track::synthetic_track_timing();
            put("track_frame_us_synthetic", s.frame_us);
            put("track_gesture_ms_synthetic", s.gesture_ms);
        }
    }
    holistic_timings(a, &mut put)?;
    copy_timings(&mut put)?;
    let live = bench::live::live_bench(a.live_seconds, TrackMethod::Classical)?;
    put("live_frame_us", live.frame_us);
    put("live_core_share_30fps", live.core_share_30fps);
    // JSON has no NaN: a missing figure (no /proc) is left out.
    if let Some(v) = live.rss_mb_start {
        put("live_rss_mb_start", v);
    }
    if let Some(v) = live.rss_mb_end {
        put("live_rss_mb_end", v);
    }
    put("live_stream_s", live.stream_s);
    // The same stream with the fingertip model's hybrid tracker, where the hand models are.
    if Models::locate(TrackerConfig::default().hand_models()).is_ok() {
        let hybrid = bench::live::live_bench(a.live_seconds, TrackMethod::Hybrid)?;
        put("live_frame_us_hybrid", hybrid.frame_us);
        put("live_core_share_30fps_hybrid", hybrid.core_share_30fps);
    } else {
        eprintln!("live_frame_us_hybrid: skipped, no model files (run scripts/fetch-models.sh)");
    }
    let mut videos = Vec::new();
    for v in &a.videos {
        for name in ["orientation", "fourier"] {
            let pipe = PipelineConfig::Video {
                preprocess: Default::default(),
                features: presets::video_feature(name)?,
            };
            let r = bench::video::video_end_to_end(v, &pipe, a.runs)?;
            if !a.json {
                eprintln!(
                    "video {} ({}): mudra {:.1} ms, ffmpeg decode {:.1} ms, ratio {:.2}",
                    r.file, r.features, r.mudra_ms, r.ffmpeg_ms, r.ratio
                );
            }
            videos.push(r);
        }
    }
    out.insert("video_end_to_end".into(), serde_json::to_value(&videos)?);
    // Every stage is timed on the calling thread; this is rayon's pool in this run
    // (RAYON_NUM_THREADS), which any stage that parallelises would use.
    out.insert("threads".into(), serde_json::json!(rayon::current_num_threads()));
    if a.json {
        println!("{}", serde_json::to_string_pretty(&serde_json::Value::Object(out))?);
    }
    Ok(ExitCode::SUCCESS)
}

/// The holistic tracker (its default lite hand model, then MediaPipe Holistic's full one) and
/// MediaPipe Holistic (unless `--no-peer`) on the same three shared sign clips, one after the
/// other: `holistic_frame_ms`, `holistic_full_frame_ms`, `mediapipe_holistic_frame_ms` and the
/// shares. Left out, saying why, without the clips or the models.
fn holistic_timings(a: &BenchArgs, put: &mut impl FnMut(&str, f64)) -> anyhow::Result<()> {
    let clips = match bench::holistic::sign_clips() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("holistic_*: left out, {e}");
            return Ok(());
        }
    };
    let Some((_, mudra_ms)) = bench::holistic::mudra_timing(&clips, ModelSize::Lite)? else {
        eprintln!("holistic_frame_ms: skipped, no model files (run scripts/fetch-models.sh)");
        return Ok(());
    };
    put("holistic_frame_ms", mudra_ms);
    // With MediaPipe Holistic's own hand model, the full one: the same models as the peer's.
    let full_ms = bench::holistic::mudra_timing(&clips, ModelSize::Full)?.map(|(_, ms)| ms);
    if let Some(ms) = full_ms {
        put("holistic_full_frame_ms", ms);
    }
    if a.no_peer {
        return Ok(());
    }
    match bench::holistic::holistic_timing(&clips) {
        Ok((_, peer_ms)) => {
            put("mediapipe_holistic_frame_ms", peer_ms);
            put("holistic_frame_share_mediapipe", mudra_ms / peer_ms);
            if let Some(ms) = full_ms {
                put("holistic_full_frame_share_mediapipe", ms / peer_ms);
            }
        }
        Err(e) => eprintln!("mediapipe_holistic_frame_ms: skipped, {e} (--no-peer leaves it out)"),
    }
    Ok(())
}

/// The robot copying the person live beside recognition (`copy_delay_ms_*`, at 30 fps on the
/// three sign clips); left out, saying why, without the clips or the models.
fn copy_timings(put: &mut impl FnMut(&str, f64)) -> anyhow::Result<()> {
    if let Err(e) = bench::holistic::sign_clips() {
        eprintln!("copy_*: left out, {e}");
        return Ok(());
    }
    let Some(c) = bench::copy::copy_bench()? else {
        eprintln!("copy_delay_ms_*: skipped, no model files (run scripts/fetch-models.sh)");
        return Ok(());
    };
    put("copy_delay_ms_median", c.delay_ms_median);
    put("copy_delay_ms_p95", c.delay_ms_p95);
    put("copy_dropped_share", c.dropped as f64 / c.frames as f64);
    Ok(())
}

/// The keys timed on the bench clip: the classical tracker, MediaPipe Hands (unless
/// `--no-peer`) and the hand models where they are installed.
fn clip_timings(
    a: &BenchArgs,
    track: bench::track::TrackTiming,
    put: &mut impl FnMut(&str, f64),
) -> anyhow::Result<()> {
    put("track_frame_us", track.frame_us);
    put("track_gesture_ms", track.gesture_ms);
    put("track_core_share_30fps", track.core_share_30fps());
    // MediaPipe on the same clip, next to the trackers' timings: machines drift by a third from
    // hour to hour, so a share is only meaningful within one run. It is optional: a broken
    // MediaPipe install costs its keys, not the bench.
    let peer = if a.no_peer {
        None
    } else {
        bench::peer::mediapipe_timing()
            .inspect_err(|e| eprintln!("mediapipe_frame_us: skipped, {e} (--no-peer leaves it out)"))
            .ok()
    };
    if let Some(p) = peer {
        put("mediapipe_frame_us", p.frame_us);
        put("track_frame_share_mediapipe", track.frame_us / p.frame_us);
    }
    // The default hand models (the full palm detector, the lite landmark model) under the plain
    // keys, both full (MediaPipe's default) with `_full`.
    let default = TrackerConfig::default().hand_models();
    for (sizes, suffix) in [(default, ""), (HandModels::FULL, "_full")] {
        match bench::learned::learned_timing(sizes)? {
            Some(l) => {
                if let Some(p) = peer {
                    put(&format!("track_frame_share_mediapipe_learned{suffix}"), l.frame_us / p.frame_us);
                    put(
                        &format!("track_frame_share_mediapipe_hybrid{suffix}"),
                        l.hybrid_frame_us / p.frame_us,
                    );
                }
                put(&format!("track_frame_us_learned{suffix}"), l.frame_us);
                put(&format!("track_frame_us_hybrid{suffix}"), l.hybrid_frame_us);
                put(&format!("track_gesture_ms_hybrid{suffix}"), l.hybrid_frame_us * l.frames as f64 / 1e3);
                let share = l.hybrid_landmark_runs as f64 / l.frames.max(1) as f64;
                put(&format!("hybrid_landmark_share{suffix}"), share);
                put(&format!("learned_detect_us{suffix}"), l.palm_us);
                put(&format!("hand_landmark_us{suffix}"), l.landmark_us);
            }
            None => eprintln!(
                "track_frame_us_learned{suffix}: skipped, no model files (run scripts/fetch-models.sh)"
            ),
        }
    }
    Ok(())
}
