//! What a client may send: the WebSocket's origin, message sizes, message rates.

use std::time::Instant;

/// Sizes and rates the server accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest WebSocket message (a JPEG frame or a command), bytes.
    pub max_message: usize,
    /// Largest uploaded video, bytes.
    pub max_upload: usize,
    /// Messages a second one connection may send on average.
    pub messages_per_s: f64,
    /// Messages it may send at once above that rate.
    pub burst: f64,
    /// Largest frame side after decoding, pixels (a JPEG header can promise any size).
    pub max_side: u32,
    /// Frames held between the connection and its engine; when full, frames are dropped.
    pub queue: usize,
    /// Connections served at once.
    pub max_connections: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_message: 2 << 20,
            max_upload: 64 << 20,
            messages_per_s: 60.0,
            burst: 60.0,
            max_side: 1920,
            queue: 1,
            max_connections: 32,
        }
    }
}

/// A token bucket: `rate` tokens a second, at most `burst` saved.
#[derive(Clone, Debug)]
pub struct RateLimit {
    rate: f64,
    burst: f64,
    tokens: f64,
    last: Instant,
}

impl RateLimit {
    /// A full bucket.
    pub fn new(rate: f64, burst: f64) -> RateLimit {
        RateLimit { rate, burst, tokens: burst, last: Instant::now() }
    }

    /// Takes a token if there is one.
    pub fn allow(&mut self) -> bool {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// True when the WebSocket's `Origin` is the server's own (`http://HOST` where HOST is the
/// request's `Host` header). A browser always sends `Origin` on a WebSocket; a request without
/// one is no page's and is refused too, so that another web site cannot drive the server through
/// a visitor's browser.
pub fn origin_allowed(origin: Option<&str>, host: Option<&str>) -> bool {
    match (origin, host) {
        (Some(o), Some(h)) => {
            let o = o.trim_end_matches('/');
            o.strip_prefix("http://").is_some_and(|rest| rest.eq_ignore_ascii_case(h))
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_servers_own_origin() {
        let host = Some("127.0.0.1:8080");
        assert!(origin_allowed(Some("http://127.0.0.1:8080"), host));
        assert!(!origin_allowed(Some("http://evil.example"), host));
        assert!(!origin_allowed(Some("http://127.0.0.1:8081"), host));
        assert!(!origin_allowed(Some("https://127.0.0.1:8080.evil"), host));
        assert!(!origin_allowed(Some("null"), host));
        assert!(!origin_allowed(None, host));
        assert!(!origin_allowed(Some("http://127.0.0.1:8080"), None));
    }

    #[test]
    fn the_bucket_empties_and_refills() {
        let mut r = RateLimit::new(1000.0, 3.0);
        assert!(r.allow() && r.allow() && r.allow());
        assert!(!r.allow());
        std::thread::sleep(std::time::Duration::from_millis(5));
        assert!(r.allow());
    }
}
