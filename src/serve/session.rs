//! One WebSocket, one browser tab: messages read off the socket, checked against the limits,
//! handed to the connection's [`Worker`] thread, and its answers written back.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{TrySendError, sync_channel};
use std::time::Instant;

use axum::extract::ws::{CloseFrame, Message, WebSocket};
use futures_util::{SinkExt, StreamExt};

use super::limits::RateLimit;
use super::protocol::{FromPage, ToPage};
use super::state::Shared;
use super::worker::{Counters, Job, Worker};

/// Answers queued for the socket; the worker waits when the page reads slower than that.
const OUT_QUEUE: usize = 64;
/// Commands that may wait for the worker beside the frames.
const COMMAND_QUEUE: usize = 8;

/// Serves one tab until it closes. `model` is the model it starts with.
pub async fn serve(socket: WebSocket, shared: Arc<Shared>, model: String) {
    let limits = shared.limits;
    let counters = Arc::new(Counters::default());
    let (out_tx, mut out_rx) = tokio::sync::mpsc::channel::<String>(OUT_QUEUE);
    let (jobs, job_rx) = sync_channel::<Job>(limits.queue + COMMAND_QUEUE);
    let worker = Worker::new(
        shared.store.clone(),
        shared.motions.clone(),
        limits,
        counters.clone(),
        out_tx.clone(),
        &model,
        shared.pointing_tracker.clone(),
    );
    let spawned =
        std::thread::Builder::new().name("mudra-serve-tab".into()).spawn(move || worker.run(job_rx));
    let (mut sink, mut stream) = socket.split();
    if spawned.is_err() {
        let msg = ToPage::error("the server cannot start an engine for this tab: try again later");
        let _ = sink.send(Message::Text(msg.to_text().into())).await;
        return;
    }
    let writer = tokio::spawn(async move {
        while let Some(text) = out_rx.recv().await {
            if sink.send(Message::Text(text.into())).await.is_err() {
                break;
            }
        }
        sink
    });
    let mut rate = RateLimit::new(limits.messages_per_s, limits.burst);
    let mut seq = 0u64;
    let mut told_limited = false;
    let mut closing: Option<CloseFrame> = None;
    let reply = |message: String| {
        // The page is told of its mistakes unless it is not reading its answers either.
        let _ = out_tx.try_send(ToPage::error(message).to_text());
    };
    while let Some(msg) = stream.next().await {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => {
                // Oversize messages end here (the socket refuses them before buffering them).
                let text =
                    format!("message refused: {e} (a frame may be at most {} bytes)", limits.max_message);
                reply(text);
                closing = Some(CloseFrame { code: 1009, reason: "message too big or malformed".into() });
                break;
            }
        };
        if matches!(msg, Message::Binary(_) | Message::Text(_)) && !rate.allow() {
            counters.limited.fetch_add(1, Ordering::Relaxed);
            if !told_limited {
                told_limited = true;
                let text = format!(
                    "too many messages: at most {} a second; the rest are dropped",
                    limits.messages_per_s
                );
                reply(text);
            }
            continue;
        }
        match msg {
            Message::Binary(bytes) => {
                let n = seq;
                seq += 1;
                if counters.in_flight.load(Ordering::Acquire) >= limits.queue {
                    counters.dropped.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                counters.in_flight.fetch_add(1, Ordering::AcqRel);
                match jobs.try_send(Job::Frame { seq: n, bytes, arrived: Instant::now() }) {
                    Ok(()) => {}
                    Err(TrySendError::Full(_)) => {
                        counters.in_flight.fetch_sub(1, Ordering::AcqRel);
                        counters.dropped.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Disconnected(_)) => break,
                }
            }
            Message::Text(text) => match FromPage::parse(&text) {
                Ok(c) => match jobs.try_send(Job::Command(c)) {
                    Ok(()) => {}
                    Err(TrySendError::Full(_)) => {
                        reply("the engine is busy: send the command again in a moment".into())
                    }
                    Err(TrySendError::Disconnected(_)) => break,
                },
                Err(e) => reply(e),
            },
            Message::Close(_) => break,
            Message::Ping(_) | Message::Pong(_) => {}
        }
    }
    // Dropping the job sender ends the worker; it drops its answer sender, which ends the writer.
    drop(jobs);
    drop(out_tx);
    if let Ok(mut sink) = writer.await
        && let Some(frame) = closing
    {
        let _ = sink.send(Message::Close(Some(frame))).await;
    }
}
