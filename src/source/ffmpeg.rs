//! Frames decoded by the external `ffmpeg` program, read from a pipe.
//!
//! ffmpeg does all the pixel work (decoding, the area-filter downscale, the conversion to `gray`
//! or `rgb24`) and writes raw frames to its stdout; this side reads one frame at a time into a
//! buffer the caller reuses, so memory does not grow with the input's length. The command is
//!
//! ```text
//! ffmpeg -nostdin -hide_banner -loglevel error -threads 1 [-f FORMAT] -i INPUT -map 0:v:0
//!        -an -sn -dn -fps_mode passthrough -vf [select=...,]scale=W:H:flags=area,format=gray
//!        -f rawvideo -pix_fmt gray -
//! ```
//!
//! Memory does not grow with the input's resolution beyond what the decoder itself must hold:
//! only frames of the output size cross the pipe, and `-threads 1` keeps ffmpeg to one decoding
//! thread (each frame thread would hold its own native-size frames). The decoder's reference
//! frames are at the native size whatever is asked (H.264 has no reduced-resolution decoding):
//! about 85 MB more for a 3840x2160 H.264 video than for a 640x480 one.
//!
//! `-fps_mode passthrough` (ffmpeg 5.1 and later) delivers every decoded frame once: the default
//! could duplicate or drop frames to keep a constant rate, which would move the sampled indices.
//!
//! The programs are `ffmpeg` and `ffprobe` from `PATH`, or the paths in the environment variables
//! `MUDRA_FFMPEG` and `MUDRA_FFPROBE`. ffmpeg's stderr is drained by a thread (a full stderr pipe
//! would otherwise stall it and this reader with it) and its last lines go into error messages.
//! The child is killed and reaped when the source is dropped.

use std::ffi::OsString;
use std::io::{ErrorKind, Read};
use std::path::PathBuf;
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::thread::JoinHandle;

use super::{FrameSource, Input, SourceOptions, VideoInfo, check_size, fit, gray_to_rgb, rgb_to_gray};
use crate::frame::{GrayFrame, PixelFormat, RgbFrame};
use crate::{Error, Result};

/// Environment variable naming the ffmpeg program to run instead of `ffmpeg` from `PATH`.
pub const FFMPEG_ENV: &str = "MUDRA_FFMPEG";
/// Environment variable naming the ffprobe program to run instead of `ffprobe` from `PATH`.
pub const FFPROBE_ENV: &str = "MUDRA_FFPROBE";

/// Only this much of ffmpeg's stderr is kept: the end is what explains a failure.
const STDERR_KEEP: usize = 16 * 1024;

/// The ffmpeg program: `$MUDRA_FFMPEG`, else `ffmpeg` from `PATH`.
pub fn ffmpeg_program() -> PathBuf {
    program(FFMPEG_ENV, "ffmpeg")
}

/// The ffprobe program: `$MUDRA_FFPROBE`, else `ffprobe` from `PATH`.
pub fn ffprobe_program() -> PathBuf {
    program(FFPROBE_ENV, "ffprobe")
}

fn program(var: &str, default: &str) -> PathBuf {
    match std::env::var_os(var) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(default),
    }
}

/// A video, stream or camera decoded by ffmpeg, delivered at a fixed size and pixel format.
pub struct FfmpegSource {
    input: Input,
    info: VideoInfo,
    format: PixelFormat,
    child: Option<Child>,
    stdout: Option<ChildStdout>,
    stderr: Option<JoinHandle<Vec<u8>>>,
    // One frame in the opened format, for `skip` and for conversions to the other format.
    raw: Vec<u8>,
    done: bool,
}

impl FfmpegSource {
    /// Opens `input` (a file or a stream; not an image folder). Runs `ffprobe` once to fill
    /// [`VideoInfo`] (and to learn the size when `opts.size` is `None`), then starts `ffmpeg`.
    pub fn open(input: &Input, opts: &SourceOptions) -> Result<FfmpegSource> {
        let probed = probe(input)?;
        let size = opts.size.unwrap_or((probed.width, probed.height));
        let mut source = FfmpegSource::spawn(input, size, opts.format, None)?;
        source.info.fps = probed.fps;
        source.info.frame_count = probed.frame_count;
        Ok(source)
    }

    /// Starts ffmpeg without probing. `size` is the output size; with `select`, a sorted list of
    /// distinct frame numbers, ffmpeg's `select` filter drops every other decoded frame before
    /// scaling, so only those frames (the ones that exist) come through, in order.
    pub(crate) fn spawn(
        input: &Input,
        size: (usize, usize),
        format: PixelFormat,
        select: Option<&[usize]>,
    ) -> Result<FfmpegSource> {
        check_size(input, size)?;
        check_file(input)?;
        let (w, h) = size;
        let args = command_args(input, size, format, select)?;

        let program = ffmpeg_program();
        let mut child = Command::new(&program)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| missing_program(&program, FFMPEG_ENV, input, &e))?;
        let stdout = child.stdout.take();
        let stderr = child.stderr.take().map(|mut pipe| {
            std::thread::spawn(move || {
                let mut kept = Vec::new();
                let mut buf = [0u8; 4096];
                loop {
                    match pipe.read(&mut buf) {
                        Ok(0) | Err(_) => break,
                        Ok(n) => {
                            kept.extend_from_slice(&buf[..n]);
                            if kept.len() > 2 * STDERR_KEEP {
                                kept.drain(..kept.len() - STDERR_KEEP);
                            }
                        }
                    }
                }
                kept
            })
        });
        Ok(FfmpegSource {
            input: input.clone(),
            info: VideoInfo { width: w, height: h, fps: None, frame_count: None },
            format,
            child: Some(child),
            stdout,
            stderr,
            raw: vec![0; w * h * format.channels()],
            done: false,
        })
    }

    /// Fills `buf` with the next frame from the pipe. `Ok(false)` at a clean end of stream; an
    /// error if ffmpeg failed or stopped in the middle of a frame.
    fn fill(&mut self, buf: &mut [u8]) -> Result<bool> {
        if self.done {
            return Ok(false);
        }
        let Some(stdout) = self.stdout.as_mut() else {
            return Ok(false);
        };
        let mut got = 0;
        while got < buf.len() {
            match stdout.read(&mut buf[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::io(self.input.path(), e)),
            }
        }
        if got == buf.len() {
            return Ok(true);
        }
        self.done = true;
        let (status, stderr) = self.finish();
        match status {
            Some(s) if s.success() && got == 0 => Ok(false),
            Some(s) if s.success() => Err(Error::input(
                self.input.path(),
                format!(
                    "ffmpeg stopped in the middle of a frame ({got} of {} bytes): {}",
                    buf.len(),
                    explain(&self.input, &stderr)
                ),
            )),
            _ => Err(decode_failure(&self.input, status, &stderr)),
        }
    }

    /// Closes the pipe, reaps ffmpeg and returns its exit status and the end of its stderr.
    fn finish(&mut self) -> (Option<ExitStatus>, String) {
        self.stdout = None;
        let status = self.child.take().and_then(|mut c| c.wait().ok());
        let stderr = self.stderr.take().and_then(|t| t.join().ok()).unwrap_or_default();
        (status, String::from_utf8_lossy(&stderr).into_owned())
    }
}

impl FrameSource for FfmpegSource {
    fn info(&self) -> VideoInfo {
        self.info
    }

    fn read_gray(&mut self, frame: &mut GrayFrame) -> Result<bool> {
        fit(frame, self.info.width, self.info.height);
        match self.format {
            PixelFormat::Gray => self.fill(&mut frame.data),
            PixelFormat::Rgb => {
                let mut raw = std::mem::take(&mut self.raw);
                let more = self.fill(&mut raw);
                if let Ok(true) = more {
                    rgb_to_gray(&raw, &mut frame.data);
                }
                self.raw = raw;
                more
            }
        }
    }

    fn read_rgb(&mut self, frame: &mut RgbFrame) -> Result<bool> {
        fit(frame, self.info.width, self.info.height);
        match self.format {
            PixelFormat::Rgb => self.fill(&mut frame.data),
            PixelFormat::Gray => {
                let mut raw = std::mem::take(&mut self.raw);
                let more = self.fill(&mut raw);
                if let Ok(true) = more {
                    gray_to_rgb(&raw, &mut frame.data);
                }
                self.raw = raw;
                more
            }
        }
    }

    fn skip(&mut self) -> Result<bool> {
        let mut raw = std::mem::take(&mut self.raw);
        let more = self.fill(&mut raw);
        self.raw = raw;
        more
    }
}

impl Drop for FfmpegSource {
    fn drop(&mut self) {
        // Closing stdout first makes ffmpeg stop on a broken pipe; the kill covers a child that
        // is blocked elsewhere (a camera, a network read). Waiting reaps it: no zombie.
        self.stdout = None;
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        if let Some(t) = self.stderr.take() {
            let _ = t.join();
        }
    }
}

/// ffmpeg's arguments for [`FfmpegSource::spawn`] (see the module documentation).
fn command_args(
    input: &Input,
    size: (usize, usize),
    format: PixelFormat,
    select: Option<&[usize]>,
) -> Result<Vec<OsString>> {
    let (w, h) = size;
    let pix_fmt = match format {
        PixelFormat::Gray => "gray",
        PixelFormat::Rgb => "rgb24",
    };
    let mut filters = String::new();
    if let Some(frames) = select {
        let terms: Vec<String> = frames.iter().map(|n| format!("eq(n,{n})")).collect();
        // Quoted so that the commas inside the expression do not split the filter chain.
        filters.push_str(&format!("select='{}',", terms.join("+")));
    }
    // An explicit size always, even when keeping the source's: the pipe must carry exactly
    // w*h pixels a frame whatever rotation metadata or odd sizes the input has.
    filters.push_str(&format!("scale={w}:{h}:flags=area,format={pix_fmt}"));

    let mut args: Vec<OsString> =
        ["-nostdin", "-hide_banner", "-loglevel", "error"].iter().map(Into::into).collect();
    // One decoding thread. Each of ffmpeg's frame threads holds its own frames at the input's
    // native size, so the automatic count (cores + 1, up to 16) multiplies a 4K video's memory;
    // mudra decodes short clips, which one thread decodes as fast, and runs clips in parallel
    // itself. The decoded frames are the same whatever the thread count.
    args.extend(["-threads", "1"].map(OsString::from));
    match input {
        Input::File(path) => {
            args.push("-i".into());
            args.push(path.clone().into_os_string());
        }
        Input::Stream { url, format } => {
            if let Some(f) = format {
                args.push("-f".into());
                args.push(f.into());
            }
            args.push("-i".into());
            args.push(url.into());
        }
        Input::Images(dir) => {
            return Err(Error::input(dir, "is an image folder, not a video: open it as an image folder"));
        }
    }
    for a in ["-map", "0:v:0", "-an", "-sn", "-dn", "-fps_mode", "passthrough", "-vf"] {
        args.push(a.into());
    }
    args.push(filters.into());
    for a in ["-f", "rawvideo", "-pix_fmt", pix_fmt, "-"] {
        args.push(a.into());
    }
    Ok(args)
}

/// Size, frame rate and frame count of a video file or stream, from `ffprobe`. The count is the
/// container's `nb_frames` when stated; otherwise, for a local file only, `-count_packets`, which
/// reads the file but does not decode it; a stream gets `None`.
pub fn probe(input: &Input) -> Result<VideoInfo> {
    check_file(input)?;
    let info = run_probe(input, false)?;
    if info.frame_count.is_none() && matches!(input, Input::File(_)) {
        return run_probe(input, true);
    }
    Ok(info)
}

fn run_probe(input: &Input, count_packets: bool) -> Result<VideoInfo> {
    let mut cmd = Command::new(ffprobe_program());
    cmd.args(["-v", "error", "-select_streams", "v:0"]);
    if count_packets {
        cmd.arg("-count_packets");
    }
    cmd.args([
        "-show_entries",
        "stream=width,height,avg_frame_rate,r_frame_rate,nb_frames,nb_read_packets:stream_side_data=rotation",
        "-of",
        "json",
    ]);
    match input {
        Input::File(path) => {
            cmd.arg("-i").arg(path);
        }
        Input::Stream { url, format } => {
            if let Some(f) = format {
                cmd.args(["-f", f]);
            }
            cmd.args(["-i", url]);
        }
        Input::Images(dir) => {
            return Err(Error::input(dir, "is an image folder, not a video: open it as an image folder"));
        }
    }
    let program = ffprobe_program();
    let out =
        cmd.stdin(Stdio::null()).output().map_err(|e| missing_program(&program, FFPROBE_ENV, input, &e))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(decode_failure(input, Some(out.status), &stderr));
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| Error::Ffmpeg(format!("ffprobe printed something that is not JSON for {input}: {e}")))?;
    let Some(stream) = json.get("streams").and_then(|s| s.get(0)) else {
        return Err(Error::input(
            input.path(),
            "has no video stream: give a video file (ffprobe found none)",
        ));
    };
    let int = |key: &str| -> Option<usize> {
        let v = stream.get(key)?;
        v.as_u64().map(|n| n as usize).or_else(|| v.as_str()?.parse().ok())
    };
    let (mut width, mut height) = match (int("width"), int("height")) {
        (Some(w), Some(h)) if w > 0 && h > 0 => (w, h),
        _ => {
            return Err(Error::input(
                input.path(),
                "video stream has no frame size: the file may be damaged; re-encode it",
            ));
        }
    };
    // ffmpeg rotates phone videos upright before scaling; a quarter turn swaps the sides.
    let rotation = stream
        .get("side_data_list")
        .and_then(|l| l.as_array())
        .and_then(|l| l.iter().find_map(|d| d.get("rotation").and_then(|r| r.as_i64())))
        .unwrap_or(0);
    if rotation.rem_euclid(180) == 90 {
        std::mem::swap(&mut width, &mut height);
    }
    let rate = |key: &str| -> Option<f64> {
        let s = stream.get(key)?.as_str()?;
        let (n, d) = s.split_once('/').unwrap_or((s, "1"));
        let (n, d): (f64, f64) = (n.parse().ok()?, d.parse().ok()?);
        let r = n / d;
        (r.is_finite() && r > 0.0).then_some(r)
    };
    let fps = rate("avg_frame_rate").or_else(|| rate("r_frame_rate"));
    // ffprobe leaves nb_read_packets out when it counted none.
    let frame_count = if count_packets {
        Some(int("nb_read_packets").unwrap_or(0))
    } else {
        int("nb_frames").filter(|&n| n > 0)
    };
    Ok(VideoInfo { width, height, fps, frame_count })
}

/// Catches the input problems that ffmpeg reports badly before starting it.
fn check_file(input: &Input) -> Result<()> {
    let Input::File(path) = input else {
        return Ok(());
    };
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == ErrorKind::NotFound => {
            return Err(Error::input(path, "no such file: check the path"));
        }
        Err(e) => return Err(Error::io(path, e)),
    };
    if meta.is_dir() {
        return Err(Error::input(path, "is a folder, not a video file: pass it as an image folder"));
    }
    if meta.len() == 0 {
        return Err(Error::input(
            path,
            "is an empty file (0 bytes): the video was not written; record or copy it again",
        ));
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    Ok(())
}

fn missing_program(program: &std::path::Path, var: &str, input: &Input, e: &std::io::Error) -> Error {
    if e.kind() == ErrorKind::NotFound {
        Error::MissingProgram(format!(
            "cannot read {input}: the program `{}` was not found; install ffmpeg (apt-get install ffmpeg) \
             or set {var} to the program's path",
            program.display()
        ))
    } else {
        Error::MissingProgram(format!(
            "cannot read {input}: could not run `{}`: {e}; check {var} and PATH",
            program.display()
        ))
    }
}

fn decode_failure(input: &Input, status: Option<ExitStatus>, stderr: &str) -> Error {
    let why = explain(input, stderr);
    // The commonest failures get a plain statement first; ffmpeg's own words follow.
    let advice = if stderr.contains("matches no streams") {
        "has no video stream: give a video file"
    } else if stderr.contains("after EOF") {
        "has a video stream but no frame decodes: give a video with at least one frame"
    } else if stderr.contains("moov atom not found") {
        "is not a readable MP4/MOV video (not a video at all, or cut short before its index was written): record or copy it again"
    } else {
        "ffmpeg could not decode it: check that it is a video ffmpeg can play (`ffmpeg -i` it)"
    };
    let status = match status.and_then(|s| s.code()) {
        Some(code) => format!("exit code {code}"),
        None => "killed".to_string(),
    };
    Error::input(input.path(), format!("{advice} (ffmpeg, {status}: {why})"))
}

/// The last two meaningful lines of ffmpeg's stderr, without the `[demuxer @ 0x...]` and
/// `INPUT: ` prefixes (the message names the input already).
pub(crate) fn explain(input: &Input, stderr: &str) -> String {
    let prefix = match input {
        Input::File(p) | Input::Images(p) => format!("{}: ", p.display()),
        Input::Stream { url, .. } => format!("{url}: "),
    };
    let mut lines: Vec<String> = Vec::new();
    for line in stderr.lines().rev() {
        let mut l = line.trim();
        if l.starts_with('[')
            && let Some(end) = l.find("] ")
        {
            l = l[end + 2..].trim();
        }
        if let Some(rest) = l.strip_prefix(&prefix) {
            l = rest;
        }
        if l.is_empty()
            || l.starts_with("Conversion failed")
            || l.starts_with("Exiting normally")
            || lines.iter().any(|x| x == l)
        {
            continue;
        }
        lines.push(l.to_string());
        if lines.len() == 2 {
            break;
        }
    }
    if lines.is_empty() {
        return "ffmpeg printed no reason".to_string();
    }
    lines.reverse();
    lines.join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ffmpeg's arguments as text, and the position of `a` among them.
    fn args_of(
        input: &Input,
        size: (usize, usize),
        format: PixelFormat,
        select: Option<&[usize]>,
    ) -> Vec<String> {
        let args = command_args(input, size, format, select).unwrap();
        args.iter().map(|a| a.to_string_lossy().into_owned()).collect()
    }

    fn at(args: &[String], a: &str) -> usize {
        args.iter().position(|x| x == a).unwrap_or_else(|| panic!("no {a} in {args:?}"))
    }

    #[test]
    fn ffmpeg_decodes_on_one_thread_and_sends_scaled_frames() {
        // Memory must not grow with the input's resolution: one decoding thread (an option of
        // the input, so before -i), and frames scaled inside ffmpeg to the asked size.
        let args = args_of(&Input::File("clip.mp4".into()), (150, 140), PixelFormat::Gray, None);
        assert_eq!(args[at(&args, "-threads") + 1], "1");
        assert!(at(&args, "-threads") < at(&args, "-i"), "{args:?}");
        assert_eq!(args[at(&args, "-vf") + 1], "scale=150:140:flags=area,format=gray");
        assert_eq!(&args[args.len() - 3..], ["-pix_fmt", "gray", "-"]);

        let args = args_of(&Input::parse("lavfi:testsrc"), (20, 10), PixelFormat::Rgb, Some(&[0, 4, 9]));
        assert_eq!(args[at(&args, "-threads") + 1], "1");
        assert!(at(&args, "-threads") < at(&args, "-f"), "{args:?}");
        assert_eq!(
            args[at(&args, "-vf") + 1],
            "select='eq(n,0)+eq(n,4)+eq(n,9)',scale=20:10:flags=area,format=rgb24"
        );
    }

    #[test]
    fn explain_keeps_the_last_two_meaningful_lines() {
        let err = "[mov,mp4,m4a,3gp,3g2,mj2 @ 0x55ddcaa95900] moov atom not found\n\
                   a.mp4: Invalid data found when processing input\nConversion failed!\n\n";
        let input = Input::File("a.mp4".into());
        assert_eq!(explain(&input, err), "moov atom not found; Invalid data found when processing input");
        assert_eq!(explain(&input, ""), "ffmpeg printed no reason");
    }
}
