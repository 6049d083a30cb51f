//! Shared by the server tests: `mudra serve` started on a free loopback port, a WebSocket
//! client, plain HTTP requests, JPEG frames.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

/// A running `mudra serve`, killed when dropped.
pub struct Server {
    child: Child,
    /// `http://127.0.0.1:PORT`, no trailing slash.
    pub base: String,
    /// `127.0.0.1:PORT`.
    pub host: String,
    /// The models folder it saves into.
    pub models_dir: PathBuf,
    /// Its process id.
    pub pid: u32,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `mudra serve --port 0` with `args`, saving models under `dir/models`; waits for the
/// address it prints.
pub fn start(dir: &Path, args: &[&str]) -> Server {
    let models_dir = dir.join("models");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mudra"))
        .args(["serve", "--port", "0", "--models-dir"])
        .arg(&models_dir)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("mudra serve starts");
    let stdout = child.stdout.take().expect("stdout");
    let mut lines = BufReader::new(stdout).lines();
    let line = loop {
        match lines.next() {
            Some(Ok(l)) if l.contains("http://") => break l,
            Some(Ok(_)) => continue,
            _ => panic!("mudra serve ended before printing its address"),
        }
    };
    // Keep draining stdout so the server never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    let url =
        line.split_whitespace().find(|w| w.starts_with("http://")).expect("an address").trim_end_matches('/');
    let host = url.trim_start_matches("http://").to_string();
    let pid = child.id();
    Server { child, base: url.to_string(), host, models_dir, pid }
}

/// Trains System A's demo model once per test binary and returns `--model` arguments for it,
/// so that every server of the binary starts at once, on one model file (in Cargo's scratch
/// folder for tests, written again by each test binary: the model follows the code under test).
pub fn demo_model_args() -> Vec<String> {
    static TRAINED: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let a = TRAINED.get_or_init(|| {
        let models =
            mudra::serve::store::demo_models(1, mudra::synth::Protocol::A).expect("demo models train");
        let (_, model) = models.into_iter().find(|(n, _)| n == "system-a").expect("System A's model");
        // The server names a model after its file.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("serve-demo");
        std::fs::create_dir_all(&dir).expect("scratch folder");
        let path = dir.join("system-a.json");
        model.save(&path).expect("model saved");
        path
    });
    vec!["--model".into(), a.to_string_lossy().into_owned()]
}

pub type Ws = WebSocket<TcpStream>;

/// Opens the WebSocket with `origin` (`None`: no Origin header). Err: the HTTP status refused.
pub fn connect(server: &Server, origin: Option<&str>, query: &str) -> Result<Ws, u16> {
    let mut req = format!("ws://{}/ws{query}", server.host).into_client_request().expect("request");
    if let Some(o) = origin {
        req.headers_mut().insert("Origin", o.parse().expect("header"));
    }
    let stream = TcpStream::connect(&server.host).expect("tcp");
    stream.set_read_timeout(Some(Duration::from_secs(20))).expect("timeout");
    match tungstenite::client(req, stream) {
        Ok((ws, _)) => Ok(ws),
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(r))) => Err(r.status().as_u16()),
        Err(e) => panic!("handshake: {e}"),
    }
}

/// Opens the WebSocket as the server's own page would.
pub fn connect_ok(server: &Server) -> Ws {
    let origin = server.base.clone();
    connect(server, Some(&origin), "").expect("the server's own origin is accepted")
}

/// The next JSON text message whose `type` is `kind`, within `timeout`; `None` when the socket
/// closed or the time ran out. Other messages are skipped.
pub fn next_of(ws: &mut Ws, kind: &str, timeout: Duration) -> Option<serde_json::Value> {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(&t).expect("JSON from the server");
                if v["type"] == kind {
                    return Some(v);
                }
            }
            Ok(Message::Close(_)) | Err(_) => return None,
            Ok(_) => {}
        }
    }
    None
}

/// A `w` x `h` JPEG of a gray level with a bright square at `x`.
pub fn jpeg(w: u32, h: u32, level: u8, x: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |px, py| {
        if px >= x && px < x + w / 6 && py > h / 3 && py < h / 2 {
            image::Rgb([250, 250, 250])
        } else {
            image::Rgb([level; 3])
        }
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg).expect("jpeg");
    out.into_inner()
}

/// A plain HTTP/1.1 request; returns the status and the body.
pub fn http(
    server: &Server,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> (u16, String) {
    let mut s = TcpStream::connect(&server.host).expect("tcp");
    s.set_read_timeout(Some(Duration::from_secs(120))).expect("timeout");
    let mut req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nContent-Length: {}\r\n",
        server.host,
        body.len()
    );
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).expect("request");
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let text = String::from_utf8_lossy(&raw).into_owned();
    let status = text.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body = text.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default();
    (status, body)
}
pub mod cdp;
