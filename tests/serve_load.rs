//! A bounded load test of `mudra serve` on loopback (ignored by default; run with
//! `cargo test --release --test integration serve_load -- --ignored --nocapture`): 8 clients streaming
//! 320x240 JPEG at 30 frames a second for `MUDRA_LOAD_SECONDS` (60 by default). Prints the frames
//! answered and dropped per client, the p95 time from a frame's arrival at the server to its
//! result for one client, and the server's memory.

use crate::serve_common;

use std::time::{Duration, Instant};

use serve_common::{connect_ok, demo_model_args, jpeg, start};
use tungstenite::Message;

fn rss_mb(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

#[derive(Default, Debug)]
struct ClientResult {
    sent: u64,
    answered: u64,
    dropped: u64,
    limited: u64,
    events: u64,
    errors: u64,
    server_ms: Vec<f64>,
}

#[test]
#[ignore]
fn eight_clients_at_30_fps() {
    let seconds: f64 = std::env::var("MUDRA_LOAD_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let clients: usize = std::env::var("MUDRA_LOAD_CLIENTS").ok().and_then(|s| s.parse().ok()).unwrap_or(8);
    let dir = tempfile::tempdir().unwrap();
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = std::sync::Arc::new(start(dir.path(), &args));
    // A square sweeping across the picture and resting, 4 s a cycle.
    let frames: Vec<Vec<u8>> = (0..120)
        .map(|i| {
            let x = if i < 60 { 20 + i * 4 } else { 260 };
            jpeg(320, 240, 70, x)
        })
        .collect();
    let frames = std::sync::Arc::new(frames);
    let rss_start = rss_mb(server.pid);
    let mut rss_peak = rss_start;
    let handles: Vec<_> = (0..clients)
        .map(|c| {
            let server = server.clone();
            let frames = frames.clone();
            std::thread::spawn(move || {
                let mut ws = connect_ok(&server);
                let _ = ws.get_mut().set_read_timeout(Some(Duration::from_millis(1)));
                let mut r = ClientResult::default();
                let start = Instant::now();
                let period = Duration::from_secs_f64(1.0 / 30.0);
                let mut next = start;
                let mut k = c * 7;
                while start.elapsed().as_secs_f64() < seconds {
                    if Instant::now() >= next {
                        ws.send(Message::binary(frames[k % frames.len()].clone())).expect("send");
                        r.sent += 1;
                        k += 1;
                        next += period;
                    }
                    match ws.read() {
                        Ok(Message::Text(t)) => {
                            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                            match v["type"].as_str() {
                                Some("frame") => {
                                    r.answered += 1;
                                    r.dropped = v["dropped"].as_u64().unwrap_or(0);
                                    r.limited = v["limited"].as_u64().unwrap_or(0);
                                    r.server_ms.push(v["ms"].as_f64().unwrap_or(f64::NAN));
                                }
                                Some("event") => r.events += 1,
                                Some("error") => r.errors += 1,
                                _ => {}
                            }
                        }
                        Ok(_) => {}
                        Err(tungstenite::Error::Io(e))
                            if matches!(
                                e.kind(),
                                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                            ) => {}
                        Err(e) => panic!("client {c}: {e}"),
                    }
                }
                // Collect the answers still on the way.
                let end = Instant::now() + Duration::from_secs(2);
                while Instant::now() < end {
                    if let Ok(Message::Text(t)) = ws.read()
                        && t.contains("\"frame\"")
                    {
                        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                        r.answered += 1;
                        r.dropped = v["dropped"].as_u64().unwrap_or(0);
                        r.server_ms.push(v["ms"].as_f64().unwrap_or(f64::NAN));
                    }
                }
                r
            })
        })
        .collect();
    let t0 = Instant::now();
    while !handles.iter().all(|h| h.is_finished()) {
        std::thread::sleep(Duration::from_millis(500));
        rss_peak = rss_peak.max(rss_mb(server.pid));
        assert!(t0.elapsed().as_secs_f64() < seconds + 60.0, "the load test hangs");
    }
    let results: Vec<ClientResult> = handles.into_iter().map(|h| h.join().expect("client")).collect();
    let rss_end = rss_mb(server.pid);
    let mut total = (0, 0, 0);
    for (c, r) in results.iter().enumerate() {
        println!(
            "client {c}: sent {}, answered {}, dropped {}, rate-limited {}, events {}, errors {}",
            r.sent, r.answered, r.dropped, r.limited, r.events, r.errors
        );
        total = (total.0 + r.sent, total.1 + r.answered, total.2 + r.dropped);
    }
    let mut ms = results[0].server_ms.clone();
    ms.sort_by(f64::total_cmp);
    let q = |p: f64| ms[((ms.len() - 1) as f64 * p).round() as usize];
    println!(
        "{clients} clients x {seconds} s at 30 fps: sent {}, answered {}, dropped {}; client 0 arrival-to-result \
         median {:.1} ms, p95 {:.1} ms, max {:.1} ms; server RSS {rss_start:.1} MB at start, peak {rss_peak:.1}, end {rss_end:.1}",
        total.0,
        total.1,
        total.2,
        q(0.5),
        q(0.95),
        q(1.0)
    );
    for r in &results {
        assert_eq!(r.errors, 0);
        assert_eq!(r.answered + r.dropped + r.limited, r.sent, "every frame answered or counted");
    }
}
