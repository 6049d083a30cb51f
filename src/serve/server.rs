//! The HTTP side: routes for the pages, the WebSocket, model downloads and uploads, and the
//! server's start-up (bind, print the address, serve until Ctrl-C).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use axum::Router;
use axum::body::Bytes;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{DefaultBodyLimit, Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;

use super::assets;
use super::files::{UploadDir, recognise_upload};
use super::limits::{Limits, origin_allowed};
use super::protocol::{HttpError, ModelEntry, ModelList};
use super::robot::Motions;
use super::state::Shared;
use super::store::{ModelStore, check_name};
use crate::synth::Protocol;
use crate::track::TrackerConfig;
use crate::{Error, Result};

/// How to start a server.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// Address to listen on (127.0.0.1 unless told otherwise).
    pub host: IpAddr,
    /// Port (0: any free one).
    pub port: u16,
    /// Model files to offer; none: the demo's models.
    pub models: Vec<PathBuf>,
    /// Where taught models are saved (and models found there are offered).
    pub models_dir: PathBuf,
    /// Sizes and rates.
    pub limits: Limits,
    /// The tracker that follows the Teach page's pointing takes, and so the taught model's.
    pub pointing_tracker: TrackerConfig,
}

/// Builds the store: the given model files, those in the models folder, and the demo's models
/// when no file was given. `progress` hears what is happening.
pub fn build_store(cfg: &ServeConfig, progress: &dyn Fn(&str)) -> Result<(ModelStore, String)> {
    let store = ModelStore::new(&cfg.models_dir);
    let mut first = None;
    for p in &cfg.models {
        let name = store.load_file(p)?;
        first.get_or_insert(name);
    }
    if cfg.models.is_empty() {
        progress(
            "no --model given: training System A's demo model on synthetic signs of 8 performers (about 10 s)",
        );
        for (name, model) in super::store::demo_models(1, Protocol::A)? {
            first.get_or_insert(name.clone());
            store.insert(&name, model)?;
        }
        // System B's 640 signs take longer: its model joins the list when it is ready.
        let later = store.clone();
        let spawned = std::thread::Builder::new().name("mudra-demo-b".into()).spawn(move || {
            if let Ok(models) = super::store::demo_models(1, Protocol::B) {
                for (name, model) in models {
                    let _ = later.insert(&name, model);
                }
            }
        });
        if spawned.is_err() {
            progress("cannot train System B's model in the background: only System A's is offered");
        }
    }
    let (loaded, skipped) = store.load_dir()?;
    for (p, e) in skipped {
        progress(&format!("skipped {}: {e}", p.display()));
    }
    if !loaded.is_empty() {
        progress(&format!("models from {}: {}", cfg.models_dir.display(), loaded.join(", ")));
    }
    let first = first.or_else(|| store.names().into_iter().next()).ok_or_else(|| {
        Error::config("no model to serve: pass --model FILE or let the demo's models be trained")
    })?;
    Ok((store, first))
}

/// The router over `shared`.
pub fn router(shared: Arc<Shared>) -> Router {
    let upload_limit = shared.limits.max_upload;
    Router::new()
        .route("/", get(|| async { page(assets::LIVE) }))
        .route("/live", get(|| async { page(assets::LIVE) }))
        .route("/files", get(|| async { page(assets::FILES) }))
        .route("/teach", get(|| async { page(assets::TEACH) }))
        .route("/assets/{file}", get(asset))
        .route("/ws", get(websocket))
        .route("/api/models", get(models))
        .route("/api/models/{name}", get(download))
        .route("/api/recognize", post(upload).layer(DefaultBodyLimit::max(upload_limit)))
        .with_state(shared)
}

fn page(html: &'static str) -> Response {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8"), (header::CACHE_CONTROL, "no-store")], html)
        .into_response()
}

async fn asset(Path(file): Path<String>) -> Response {
    match assets::get(&file) {
        Some((mime, body)) => ([(header::CONTENT_TYPE, mime)], body).into_response(),
        None => (StatusCode::NOT_FOUND, "no such file").into_response(),
    }
}

/// `body` as a JSON answer.
fn json_answer(status: StatusCode, body: &impl serde::Serialize) -> Response {
    match serde_json::to_string(body) {
        Ok(text) => (status, [(header::CONTENT_TYPE, "application/json")], text).into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, format!("the server could not write its answer: {e}"))
            .into_response(),
    }
}

fn error(status: StatusCode, message: &str) -> Response {
    json_answer(status, &HttpError { error: message.to_string() })
}

/// True when the request comes from one of the server's own pages (or from no page at all, for
/// plain HTTP requests that a browser would mark with an Origin).
fn same_origin(headers: &HeaderMap, required: bool) -> bool {
    let origin = headers.get(header::ORIGIN).and_then(|v| v.to_str().ok());
    let host = headers.get(header::HOST).and_then(|v| v.to_str().ok());
    match origin {
        None => !required,
        Some(_) => origin_allowed(origin, host),
    }
}

#[derive(Deserialize)]
struct ModelQuery {
    model: Option<String>,
}

async fn websocket(
    ws: WebSocketUpgrade,
    headers: HeaderMap,
    Query(q): Query<ModelQuery>,
    State(shared): State<Arc<Shared>>,
) -> Response {
    if !same_origin(&headers, true) {
        return error(
            StatusCode::FORBIDDEN,
            "this WebSocket only serves the server's own pages (the Origin header is another site's or missing)",
        );
    }
    let n = shared.connections.fetch_add(1, Ordering::AcqRel);
    if n >= shared.limits.max_connections {
        shared.connections.fetch_sub(1, Ordering::AcqRel);
        return error(StatusCode::SERVICE_UNAVAILABLE, "too many tabs are connected: close one and reload");
    }
    let model = q.model.unwrap_or_else(|| shared.default_model.clone());
    let max = shared.limits.max_message;
    ws.max_message_size(max).max_frame_size(max).on_upgrade(move |socket| async move {
        super::session::serve(socket, shared.clone(), model).await;
        shared.connections.fetch_sub(1, Ordering::AcqRel);
    })
}

async fn models(State(shared): State<Arc<Shared>>) -> Response {
    let models = shared
        .store
        .names()
        .into_iter()
        .filter_map(|name| shared.store.get(&name).map(|m| ModelEntry { name, classes: m.classes.clone() }))
        .collect();
    json_answer(StatusCode::OK, &ModelList { models, default: shared.default_model.clone() })
}

async fn download(Path(name): Path<String>, State(shared): State<Arc<Shared>>) -> Response {
    let name = name.strip_suffix(".json").unwrap_or(&name).to_string();
    if let Err(e) = check_name(&name) {
        return error(StatusCode::BAD_REQUEST, &e.to_string());
    }
    let Some(model) = shared.store.get(&name) else {
        return error(StatusCode::NOT_FOUND, &format!("there is no model called {name}"));
    };
    match serde_json::to_string_pretty(&*model) {
        Ok(body) => (
            [
                (header::CONTENT_TYPE, "application/json".to_string()),
                (header::CONTENT_DISPOSITION, format!("attachment; filename=\"{name}.json\"")),
            ],
            body,
        )
            .into_response(),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, &format!("cannot write the model: {e}")),
    }
}

async fn upload(
    headers: HeaderMap,
    Query(q): Query<ModelQuery>,
    State(shared): State<Arc<Shared>>,
    body: Bytes,
) -> Response {
    if !same_origin(&headers, false) {
        return error(StatusCode::FORBIDDEN, "uploads are only taken from the server's own pages");
    }
    if body.is_empty() {
        return error(StatusCode::BAD_REQUEST, "the upload is empty: choose a video file");
    }
    let name = q.model.unwrap_or_else(|| shared.default_model.clone());
    let Some(model) = shared.store.get(&name) else {
        return error(StatusCode::NOT_FOUND, &format!("there is no model called {name:?}"));
    };
    if shared.uploads_running.fetch_add(1, Ordering::AcqRel) >= 2 {
        shared.uploads_running.fetch_sub(1, Ordering::AcqRel);
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "two uploads are being recognised already: try again soon",
        );
    }
    let work = shared.clone();
    let result = tokio::task::spawn_blocking(move || {
        let upload = work.uploads.write(&body)?;
        recognise_upload(&upload, &model, &work.motions)
    })
    .await;
    shared.uploads_running.fetch_sub(1, Ordering::AcqRel);
    match result {
        Ok(Ok(answer)) => json_answer(StatusCode::OK, &answer),
        Ok(Err(e)) => error(StatusCode::UNPROCESSABLE_ENTITY, &e.to_string()),
        Err(_) => error(StatusCode::INTERNAL_SERVER_ERROR, "recognising the upload failed inside the server"),
    }
}

/// Starts the server and serves until Ctrl-C: builds the models, binds, calls `ready` with the
/// page's address, serves.
pub fn run(cfg: ServeConfig, progress: &dyn Fn(&str), ready: &dyn Fn(&str)) -> Result<()> {
    let (store, default_model) = build_store(&cfg, progress)?;
    let shared = Arc::new(Shared {
        store,
        motions: Motions::default(),
        limits: cfg.limits,
        default_model,
        pointing_tracker: cfg.pointing_tracker,
        connections: AtomicUsize::new(0),
        uploads_running: AtomicUsize::new(0),
        uploads: UploadDir::create()?,
    });
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::config(format!("cannot start the server's runtime: {e}")))?;
    runtime.block_on(async move {
        let addr = SocketAddr::new(cfg.host, cfg.port);
        let listener = tokio::net::TcpListener::bind(addr).await.map_err(|e| {
            Error::config(format!("cannot listen on {addr}: {e} (is the port taken? try --port 0)"))
        })?;
        let local = listener.local_addr().map_err(|e| Error::config(format!("no local address: {e}")))?;
        ready(&format!("http://{local}/"));
        let app = router(shared);
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .map_err(|e| Error::config(format!("the server stopped: {e}")))
    })?;
    Ok(())
}
