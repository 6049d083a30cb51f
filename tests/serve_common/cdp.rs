//! Just enough of the Chrome DevTools protocol to drive one page: evaluate JavaScript, take a
//! screenshot, spoken over the page's own WebSocket with `tungstenite`.
#![allow(dead_code)]

use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::{Message, WebSocket};

/// A headless Chromium with a fake camera playing `clip` (y4m), killed when dropped.
pub struct Browser {
    child: Child,
    page: WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next_id: u64,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Browser {
    /// Starts Chromium on `url` with the camera playing `clip`, profile in `profile`.
    pub fn start(binary: &Path, url: &str, clip: Option<&Path>, profile: &Path) -> Browser {
        let mut cmd = Command::new(binary);
        cmd.args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--no-default-browser-check",
            "--use-fake-ui-for-media-stream",
            "--use-fake-device-for-media-stream",
            "--autoplay-policy=no-user-gesture-required",
            "--window-size=1280,1000",
            "--remote-debugging-port=0",
        ]);
        if let Some(c) = clip {
            cmd.arg(format!("--use-file-for-fake-video-capture={}", c.display()));
        }
        cmd.arg(format!("--user-data-dir={}", profile.display())).arg(url);
        let child = cmd.stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("chromium starts");
        // Chromium writes its DevTools port to the profile folder.
        let port_file = profile.join("DevToolsActivePort");
        let end = Instant::now() + Duration::from_secs(60);
        let port: u16 = loop {
            if let Ok(text) = std::fs::read_to_string(&port_file)
                && let Some(p) = text.lines().next().and_then(|l| l.trim().parse().ok())
            {
                break p;
            }
            assert!(Instant::now() < end, "chromium did not open its DevTools port");
            std::thread::sleep(Duration::from_millis(100));
        };
        let ws_url = loop {
            let list = http_get(port, "/json/list");
            let pages: Value = serde_json::from_str(&list).unwrap_or(Value::Null);
            if let Some(u) = pages
                .as_array()
                .and_then(|a| {
                    a.iter().find(|p| {
                        p["type"] == "page" && p["url"].as_str().is_some_and(|u| u.starts_with(url))
                    })
                })
                .and_then(|p| p["webSocketDebuggerUrl"].as_str())
            {
                break u.to_string();
            }
            assert!(Instant::now() < end, "chromium shows no page at {url}: {list}");
            std::thread::sleep(Duration::from_millis(200));
        };
        let (page, _) = tungstenite::connect(ws_url.as_str()).expect("DevTools WebSocket");
        Browser { child, page, next_id: 1 }
    }

    /// Sends a DevTools command and waits for its result.
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let msg = json!({"id": id, "method": method, "params": params}).to_string();
        self.page.send(Message::text(msg)).expect("DevTools send");
        loop {
            match self.page.read().expect("DevTools read") {
                Message::Text(t) => {
                    let v: Value = serde_json::from_str(&t).expect("DevTools JSON");
                    if v["id"] == id {
                        assert!(v.get("error").is_none(), "{method}: {v}");
                        return v["result"].clone();
                    }
                }
                _ => continue,
            }
        }
    }

    /// Evaluates `expr` in the page and returns its value (as JSON).
    pub fn eval(&mut self, expr: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
        );
        r["result"]["value"].clone()
    }

    /// Polls `expr` until it is true (JavaScript truthiness via `!!`), or panics after `timeout`
    /// with `describe`'s value.
    pub fn wait_for(&mut self, expr: &str, timeout: Duration, describe: &str) {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if self.eval(&format!("!!({expr})")) == Value::Bool(true) {
                return;
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        panic!("timed out waiting for {expr}: {}", self.eval(describe));
    }

    /// A PNG screenshot of the page.
    pub fn screenshot(&mut self) -> Vec<u8> {
        let r = self.call("Page.captureScreenshot", json!({"format": "png", "captureBeyondViewport": true}));
        use base64::Engine as _;
        let data = r["data"].as_str().expect("screenshot data");
        base64::engine::general_purpose::STANDARD.decode(data).expect("a base64 screenshot")
    }
}

fn http_get(port: u16, path: &str) -> String {
    use std::io::{Read, Write};
    let Ok(mut s) = TcpStream::connect(("127.0.0.1", port)) else { return String::new() };
    let _ = s.write_all(
        format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n").as_bytes(),
    );
    // DevTools may keep the connection open: read what comes within the timeout.
    let _ = s.set_read_timeout(Some(Duration::from_millis(1500)));
    let mut bytes = Vec::new();
    let _ = s.read_to_end(&mut bytes);
    let raw = String::from_utf8_lossy(&bytes).into_owned();
    raw.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default()
}
