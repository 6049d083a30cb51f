//! Frame sources and preprocessing, end to end: videos made with the `ffmpeg` program in a
//! temporary folder (skipped when ffmpeg is absent, unless MUDRA_REQUIRE_FFMPEG=1), image
//! folders, every error case, and background subtraction on a synthetic clip.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::have_ffmpeg;
use mudra::frame::PixelFormat;
use mudra::frame::{GrayFrame, RgbFrame};
use mudra::preprocess::temporal::sample_indices;
use mudra::preprocess::{BackgroundMode, PreprocessConfig, load_clip, load_clip_rgb, preprocess_frames};
use mudra::source::{self, Input, Resizer, SourceOptions};

/// Runs ffmpeg with `args` to write `dir/name`.
fn make(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-nostdin"])
        .args(args)
        .arg(&out)
        .status()
        .expect("run ffmpeg");
    assert!(status.success(), "ffmpeg could not make {name}");
    out
}

/// A 2 s, 30 fps (60 frames) 320x240 test pattern in H.264, header first when `faststart`.
/// Written under a private name and renamed, so that concurrent test runs never see half a file.
fn test_video(dir: &Path, name: &str, faststart: bool) -> PathBuf {
    let mut args = vec![
        "-f",
        "lavfi",
        "-i",
        "testsrc=duration=2:size=320x240:rate=30",
        "-c:v",
        "libx264",
        "-preset",
        "ultrafast",
        "-pix_fmt",
        "yuv420p",
    ];
    if faststart {
        args.extend(["-movflags", "+faststart"]);
    }
    let tmp = make(dir, &format!("{}.{name}", std::process::id()), &args);
    let out = dir.join(name);
    std::fs::rename(&tmp, &out).unwrap();
    out
}

/// The two 60-frame test videos, made once per test run: (header last, header first).
fn shared_videos() -> &'static (PathBuf, PathBuf) {
    static VIDEOS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    VIDEOS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mudra-source-videos");
        std::fs::create_dir_all(&dir).unwrap();
        (test_video(&dir, "slow.mp4", false), test_video(&dir, "fast.mp4", true))
    })
}

/// The header-last test video as an input; `None` (skipping) without ffmpeg.
fn slow_video() -> Option<Input> {
    have_ffmpeg().then(|| Input::File(shared_videos().0.clone()))
}

fn read_all_gray(input: &Input, size: (usize, usize)) -> Vec<GrayFrame> {
    let mut src =
        source::open(input, &SourceOptions { size: Some(size), format: PixelFormat::Gray }).unwrap();
    let mut frames = Vec::new();
    let mut f = GrayFrame::new(1, 1);
    while src.read_gray(&mut f).unwrap() {
        frames.push(f.clone());
    }
    frames
}

fn cut_in_half(src: &Path, dst: &Path) {
    let bytes = std::fs::read(src).unwrap();
    std::fs::write(dst, &bytes[..bytes.len() / 2]).unwrap();
}

fn err_text<T>(r: mudra::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn cfg(frames: usize, width: usize, height: usize) -> PreprocessConfig {
    PreprocessConfig { frames, width, height, background: BackgroundMode::None }
}

#[test]
fn video_probe_open_and_read_in_both_formats() {
    let Some(input) = slow_video() else { return };
    let info = source::probe(&input).unwrap();
    assert_eq!((info.width, info.height, info.frame_count), (320, 240, Some(60)));
    assert!((info.fps.unwrap() - 30.0).abs() < 1e-9);

    let gray = read_all_gray(&input, (64, 48));
    assert_eq!(gray.len(), 60);
    assert!(gray.iter().all(|f| (f.width, f.height, f.data.len()) == (64, 48, 64 * 48)));
    // The pattern moves: consecutive frames differ.
    assert_ne!(gray[0].data, gray[1].data);

    let mut src =
        source::open(&input, &SourceOptions { size: Some((40, 30)), format: PixelFormat::Rgb }).unwrap();
    assert_eq!(src.info().frame_count, Some(60));
    let mut rgb = RgbFrame::new(1, 1);
    assert!(src.read_rgb(&mut rgb).unwrap());
    assert_eq!((rgb.width, rgb.height, rgb.data.len()), (40, 30, 40 * 30 * 3));
    let mut g = GrayFrame::new(40, 30);
    assert!(src.read_gray(&mut g).unwrap());
    assert!(src.skip().unwrap());
    // Dropped mid-stream: the child is killed and reaped, nothing hangs.
    drop(src);

    // Native size when no size is asked.
    let src = source::open(&input, &SourceOptions::default()).unwrap();
    assert_eq!((src.info().width, src.info().height), (320, 240));
}

#[test]
fn load_clip_picks_the_sampled_frames_exactly() {
    let Some(input) = slow_video() else { return };
    let all = read_all_gray(&input, (150, 140));
    let clip = load_clip(&input, &PreprocessConfig::default()).unwrap();
    assert_eq!(clip.source_frames, 60);
    assert!(clip.exact);
    assert_eq!(clip.indices, sample_indices(60, 30));
    assert_eq!(clip.frames.len(), 30);
    for (f, &i) in clip.frames.iter().zip(&clip.indices) {
        assert_eq!(f.data, all[i].data, "frame {i}");
    }

    // More frames asked than the video has: repeats.
    let clip = load_clip(&input, &cfg(100, 150, 140)).unwrap();
    assert_eq!(clip.frames.len(), 100);
    assert_eq!(clip.indices, sample_indices(60, 100));

    let rgb = load_clip_rgb(&input, &cfg(7, 20, 10)).unwrap();
    assert_eq!(rgb.frames.len(), 7);
    assert!(rgb.frames.iter().all(|f| f.data.len() == 20 * 10 * 3));
}

#[test]
fn long_file_path_selects_inside_ffmpeg() {
    // 1024x1024 frames: the 16 MiB buffer holds 16 of the 60, so the load probes the count and
    // decodes again with ffmpeg's select filter.
    let Some(input) = slow_video() else { return };
    let c = cfg(5, 1024, 1024);
    let clip = load_clip(&input, &c).unwrap();
    assert_eq!(clip.indices, sample_indices(60, 5));
    assert_eq!((clip.source_frames, clip.exact), (60, true));
    let mut src =
        source::open(&input, &SourceOptions { size: Some((1024, 1024)), format: PixelFormat::Gray }).unwrap();
    let mut f = GrayFrame::new(1, 1);
    let mut k = 0;
    for i in 0..60 {
        assert!(src.read_gray(&mut f).unwrap());
        while k < clip.indices.len() && clip.indices[k] == i {
            assert_eq!(clip.frames[k].data, f.data, "frame {i}");
            k += 1;
        }
    }
    assert_eq!(k, 5);
}

#[test]
fn decode_indices_gives_the_frames_at_those_numbers() {
    if !have_ffmpeg() {
        return;
    }
    let input = Input::File(shared_videos().0.clone());
    let all = read_all_gray(&input, (32, 24));
    let opts = SourceOptions { size: Some((32, 24)), format: PixelFormat::Gray };
    let got: Vec<GrayFrame> = source::decode_indices(&input, &opts, &[0, 7, 7, 59]).unwrap();
    assert_eq!(got.len(), 4);
    for (f, i) in got.iter().zip([0, 7, 7, 59]) {
        assert_eq!(f.data, all[i].data, "frame {i}");
    }
    let msg = err_text(source::decode_indices::<GrayFrame>(&input, &opts, &[3, 60]));
    assert!(msg.contains("slow.mp4") && msg.contains("ends before frame 60"), "{msg}");
    assert!(matches!(
        source::decode_indices::<GrayFrame>(&input, &opts, &[5, 2]),
        Err(mudra::Error::Config(_))
    ));
    assert!(matches!(source::decode_indices::<GrayFrame>(&input, &opts, &[]), Err(mudra::Error::Config(_))));
}

#[test]
fn truncated_files_use_what_decodes_or_fail() {
    if !have_ffmpeg() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Header first: the second half is missing, the first half decodes.
    let whole = &shared_videos().1;
    let half = dir.path().join("fast_half.mp4");
    cut_in_half(whole, &half);
    let input = Input::File(half.clone());
    let decodable = read_all_gray(&input, (32, 24)).len();
    assert!(decodable > 0 && decodable < 60, "{decodable}");
    assert_eq!(source::probe(&input).unwrap().frame_count, Some(60), "the header still says 60");
    let clip = load_clip(&input, &cfg(10, 32, 24)).unwrap();
    assert_eq!(clip.source_frames, decodable);
    assert_eq!(clip.indices, sample_indices(decodable, 10));
    // The same through the probe-and-select path: the header's 60 is wrong, the load recounts.
    let clip = load_clip(&input, &cfg(5, 1024, 1024)).unwrap();
    assert_eq!((clip.source_frames, clip.exact), (decodable, true));
    assert_eq!(clip.indices, sample_indices(decodable, 5));

    // Header last (ffmpeg's default): half a file has no header, nothing decodes.
    let whole = &shared_videos().0;
    let half = dir.path().join("slow_half.mp4");
    cut_in_half(whole, &half);
    let msg = err_text(load_clip(&Input::File(half), &PreprocessConfig::default()));
    assert!(msg.contains("slow_half.mp4") && msg.contains("moov atom not found"), "{msg}");
}

#[test]
fn bad_video_inputs_are_errors_that_name_the_file() {
    if !have_ffmpeg() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = cfg(30, 150, 140);

    let missing = Input::File(dir.path().join("nope.mp4"));
    let msg = err_text(load_clip(&missing, &d));
    assert!(msg.contains("nope.mp4") && msg.contains("no such file"), "{msg}");
    assert!(err_text(source::probe(&missing)).contains("no such file"));

    let empty = dir.path().join("empty.mp4");
    std::fs::write(&empty, b"").unwrap();
    let msg = err_text(load_clip(&Input::File(empty), &d));
    assert!(msg.contains("empty.mp4") && msg.contains("0 bytes"), "{msg}");

    let text = dir.path().join("x.mp4");
    std::fs::write(&text, "this is not a video\n").unwrap();
    let msg = err_text(load_clip(&Input::File(text.clone()), &d));
    assert!(msg.contains("x.mp4") && msg.contains("Invalid data"), "{msg}");
    assert!(err_text(source::probe(&Input::File(text))).contains("x.mp4"));

    // A video stream with no frame in it.
    let zero = make(
        dir.path(),
        "zero.avi",
        &["-f", "lavfi", "-i", "testsrc=size=64x48:rate=30", "-frames:v", "0", "-c:v", "mpeg4"],
    );
    let msg = err_text(load_clip(&Input::File(zero), &d));
    assert!(msg.contains("zero.avi") && msg.contains("no frame"), "{msg}");

    // Audio only.
    let audio = make(dir.path(), "audio.m4a", &["-f", "lavfi", "-i", "anullsrc", "-t", "0.5"]);
    let msg = err_text(source::probe(&Input::File(audio.clone())));
    assert!(msg.contains("audio.m4a") && msg.contains("no video stream"), "{msg}");
    let msg = err_text(load_clip(&Input::File(audio), &d));
    assert!(msg.contains("audio.m4a") && msg.contains("no video stream"), "{msg}");

    assert!(matches!(load_clip(&missing, &cfg(0, 150, 140)), Err(mudra::Error::Config(_))));
}

/// Runs only inside the child process started by `missing_ffmpeg_is_explained`, with the
/// program overrides pointing nowhere (environment changes in a threaded test binary are unsound).
#[test]
#[ignore = "run by missing_ffmpeg_is_explained in a child process"]
fn missing_ffmpeg_child() {
    if std::env::var("MUDRA_TEST_CHILD").as_deref() != Ok("1") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("clip.mp4");
    std::fs::write(&file, b"not empty").unwrap();
    let input = Input::File(file);
    for msg in [err_text(load_clip(&input, &PreprocessConfig::default())), err_text(source::probe(&input))] {
        assert!(msg.contains("clip.mp4") && msg.contains("apt-get install ffmpeg"), "{msg}");
    }
    let lavfi = Input::parse("lavfi:testsrc");
    assert!(err_text(load_clip(&lavfi, &PreprocessConfig::default())).contains("MUDRA_FFMPEG"));
}

#[test]
fn missing_ffmpeg_is_explained() {
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "source::missing_ffmpeg_child", "--include-ignored", "--nocapture"])
        .env("MUDRA_TEST_CHILD", "1")
        .env("MUDRA_FFMPEG", "/nonexistent/ffmpeg")
        .env("MUDRA_FFPROBE", "/nonexistent/ffprobe")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("1 passed"),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn lavfi_streams_exact_when_short_decimated_when_long() {
    if !have_ffmpeg() {
        return;
    }
    let input = Input::parse("lavfi:testsrc=duration=1:size=64x48:rate=30");
    let clip = load_clip(&input, &cfg(10, 32, 24)).unwrap();
    assert_eq!((clip.source_frames, clip.exact), (30, true));
    assert_eq!(clip.indices, sample_indices(30, 10));

    // 1024x1024 frames: the buffer holds 16, the stream has 60, so it decimates (final stride 4).
    let input = Input::parse("-f lavfi testsrc=duration=2:size=64x48:rate=30");
    let clip = load_clip(&input, &cfg(5, 1024, 1024)).unwrap();
    assert_eq!((clip.source_frames, clip.exact, clip.frames.len()), (60, false, 5));
    let exact = sample_indices(60, 5);
    for (a, b) in clip.indices.iter().zip(&exact) {
        assert!(a.abs_diff(*b) <= 4, "{:?} vs {exact:?}", clip.indices);
    }
}

#[test]
fn rust_resize_matches_ffmpeg_area_scaling() {
    let Some(input) = slow_video() else { return };
    let native = read_all_gray(&input, (320, 240));
    let scaled = read_all_gray(&input, (150, 140));
    let mut r = Resizer::new((320, 240), (150, 140), 1);
    let mut mine = vec![0u8; 150 * 140];
    r.resize(&native[10].data, &mut mine);
    let mean: f64 =
        mine.iter().zip(&scaled[10].data).map(|(&a, &b)| (a as f64 - b as f64).abs()).sum::<f64>()
            / mine.len() as f64;
    assert!(mean < 1.5, "mean absolute difference {mean}");
}

fn write_gray_png(path: &Path, w: u32, h: u32, v: u8) {
    image::GrayImage::from_pixel(w, h, image::Luma([v])).save(path).unwrap();
}

#[test]
fn image_folders_in_natural_order_gray_and_rgb() {
    let dir = tempfile::tempdir().unwrap();
    for i in [1u8, 2, 10, 3, 20] {
        write_gray_png(&dir.path().join(format!("frame{i}.png")), 8, 6, i * 10);
    }
    std::fs::write(dir.path().join("notes.txt"), "ignored").unwrap();
    let input = Input::parse(dir.path().to_str().unwrap());
    assert!(matches!(input, Input::Images(_)));
    let info = source::probe(&input).unwrap();
    assert_eq!((info.width, info.height, info.frame_count, info.fps), (8, 6, Some(5), None));

    let mut src =
        source::open(&input, &SourceOptions { size: Some((4, 3)), format: PixelFormat::Gray }).unwrap();
    let mut f = GrayFrame::new(1, 1);
    let mut seen = Vec::new();
    while src.read_gray(&mut f).unwrap() {
        assert_eq!(f.data.len(), 12);
        seen.push(f.data[0]);
    }
    assert_eq!(seen, vec![10, 20, 30, 100, 200]);

    let mut src = source::open(&input, &SourceOptions { size: None, format: PixelFormat::Rgb }).unwrap();
    let mut rgb = RgbFrame::new(1, 1);
    assert!(src.skip().unwrap());
    assert!(src.read_rgb(&mut rgb).unwrap());
    assert_eq!((rgb.width, rgb.height, rgb.data.len()), (8, 6, 8 * 6 * 3));
    assert_eq!(&rgb.data[..3], &[20, 20, 20]);

    let picked: Vec<GrayFrame> =
        source::decode_indices(&input, &SourceOptions { size: None, format: PixelFormat::Gray }, &[1, 1, 4])
            .unwrap();
    assert_eq!(
        picked.iter().map(|f| (f.width, f.data[0])).collect::<Vec<_>>(),
        vec![(8, 20), (8, 20), (8, 200)]
    );
    assert!(
        err_text(source::decode_indices::<GrayFrame>(&input, &SourceOptions::default(), &[5]))
            .contains("ends before frame 5")
    );

    let clip = load_clip(&input, &cfg(3, 5, 5)).unwrap();
    assert_eq!(clip.indices, vec![0, 2, 4]);
    assert_eq!(clip.frames.iter().map(|f| f.data[0]).collect::<Vec<_>>(), vec![10, 30, 200]);
    let clip = load_clip_rgb(&input, &cfg(8, 5, 5)).unwrap();
    assert_eq!(clip.frames.len(), 8);
    assert!(clip.frames.iter().all(|f| f.data.len() == 75));
}

#[test]
fn colour_images_use_bt601_gray() {
    let dir = tempfile::tempdir().unwrap();
    image::RgbImage::from_pixel(2, 2, image::Rgb([255, 0, 0])).save(dir.path().join("1.png")).unwrap();
    let clip = load_clip(&Input::Images(dir.path().into()), &cfg(1, 2, 2)).unwrap();
    assert_eq!(clip.frames[0].data, vec![76; 4]);
}

#[test]
fn bad_image_folders_are_errors_that_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let empty = Input::Images(dir.path().into());
    let msg = err_text(load_clip(&empty, &PreprocessConfig::default()));
    assert!(msg.contains("no image files"), "{msg}");
    assert!(err_text(source::probe(&empty)).contains("no image files"));

    for i in 1..=5 {
        write_gray_png(&dir.path().join(format!("{i}.png")), 4, 4, 100);
    }
    std::fs::write(dir.path().join("3.png"), b"\x89PNG garbage").unwrap();
    let msg = err_text(load_clip(&Input::Images(dir.path().into()), &cfg(5, 4, 4)));
    assert!(msg.contains("3.png") && msg.contains("cannot decode"), "{msg}");
    // Only the sampled images are decoded: 2 of 5 skips the broken one.
    load_clip(&Input::Images(dir.path().into()), &cfg(2, 4, 4)).unwrap();

    std::fs::write(dir.path().join("1.png"), b"").unwrap();
    let msg = err_text(source::probe(&Input::Images(dir.path().into())));
    assert!(msg.contains("1.png"), "{msg}");
}

#[test]
fn median_background_leaves_only_the_moving_square() {
    let (w, h, n) = (40usize, 30usize, 9usize);
    let scene: Vec<u8> = (0..w * h).map(|p| ((p % w) * 3 + (p / w)) as u8).collect();
    let square = |k: usize| (4 * k, 10usize); // top-left corner of the 6x6 square in frame k
    let frames: Vec<GrayFrame> = (0..n)
        .map(|k| {
            let mut data = scene.clone();
            let (x0, y0) = square(k);
            for y in y0..y0 + 6 {
                for x in x0..x0 + 6 {
                    data[y * w + x] = 250;
                }
            }
            GrayFrame::from_vec(w, h, data)
        })
        .collect();
    let c = PreprocessConfig { frames: n, width: w, height: h, background: BackgroundMode::Median };
    let clip = preprocess_frames(&frames, &c).unwrap();
    for (k, f) in clip.frames.iter().enumerate() {
        let (x0, y0) = square(k);
        for y in 0..h {
            for x in 0..w {
                let inside = (x0..x0 + 6).contains(&x) && (y0..y0 + 6).contains(&y);
                let want = if inside { 250 - scene[y * w + x] } else { 0 };
                assert_eq!(f.data[y * w + x], want, "frame {k} at ({x}, {y})");
            }
        }
    }
}
