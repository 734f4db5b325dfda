//! The studio's HTTP surface: a guard in front of everything (the `Host`
//! must be this server's, the token must be the printed one), the page's
//! three embedded files, and the API routes, each a thin call into
//! `state.rs`. Renders run on tokio's blocking pool, so a slow render or a
//! slow client holds up no other request. Nothing here reads a file the
//! command line did not name: there is no route that takes a path.

use std::sync::Arc;

use axum::Router;
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Query, Request, State as Shared};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;

use super::state::{ExportRequest, PoseRequest, State};

const INDEX: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/studio.js");
const STYLE: &str = include_str!("page/studio.css");

/// Largest request body (a pose, 66 points, a profile's name): far below
/// anything that could tie up memory.
const BODY_LIMIT: usize = 256 * 1024;

/// Who may talk to the server.
pub struct Guard {
    pub token: String,
    /// `127.0.0.1:PORT` and `localhost:PORT`.
    pub hosts: [String; 2],
}

/// The whole app.
pub fn app(state: Arc<State>, guard: Arc<Guard>) -> Router {
    Router::new()
        .route("/", get(index))
        .route(
            "/studio.js",
            get(|| async { page(SCRIPT, "text/javascript; charset=utf-8") }),
        )
        .route("/studio.css", get(|| async { page(STYLE, "text/css; charset=utf-8") }))
        .route("/api/info", get(info))
        .route("/api/still", post(still))
        .route("/api/points", post(points))
        .route("/api/profile", post(profile))
        .route("/api/timeline", get(timeline))
        .route("/api/frame", get(frame))
        .route("/api/export", post(start_export).get(export_status))
        .route("/api/export/file", get(export_file))
        .fallback(|| async { (StatusCode::NOT_FOUND, "not found\n") })
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(middleware::from_fn_with_state(guard, check))
        .with_state(state)
}

/// The page, with the token written into its two asset addresses.
async fn index(Shared(s): Shared<Arc<State>>) -> Response {
    let html = INDEX.replace("{{TOKEN}}", s.token());
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], html).into_response()
}

fn page(text: &'static str, kind: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind)], text).into_response()
}

/// Lengths compared in full, bytes without an early exit.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The guard: a foreign `Host` (DNS rebinding) gets 421, a foreign `Origin`
/// (another page's request) and a missing or wrong token 403; every answer
/// is kept out of caches and frames.
async fn check(Shared(guard): Shared<Arc<Guard>>, req: Request, next: Next) -> Response {
    let host = req.headers().get(header::HOST).and_then(|h| h.to_str().ok());
    if !host.is_some_and(|h| guard.hosts.iter().any(|a| a == h)) {
        return (
            StatusCode::MISDIRECTED_REQUEST,
            "this server answers only to 127.0.0.1 and localhost on its own port\n",
        )
            .into_response();
    }
    // A page elsewhere may send requests here (a form, fetch with no-cors):
    // the browser names it in `Origin`, which must be the studio's own.
    if let Some(origin) = req.headers().get(header::ORIGIN) {
        let own = origin
            .to_str()
            .ok()
            .and_then(|o| o.strip_prefix("http://"))
            .is_some_and(|o| guard.hosts.iter().any(|h| h == o));
        if !own {
            return (
                StatusCode::FORBIDDEN,
                "requests from other pages are refused: use the page `mien studio` printed\n",
            )
                .into_response();
        }
    }
    let token = req
        .uri()
        .query()
        .unwrap_or("")
        .split('&')
        .find_map(|kv| kv.strip_prefix("token="));
    if !token.is_some_and(|t| same(t.as_bytes(), guard.token.as_bytes())) {
        return (
            StatusCode::FORBIDDEN,
            "open the address `mien studio` printed (it carries the token)\n",
        )
            .into_response();
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; script-src 'self'; \
             frame-ancestors 'none'; base-uri 'none'; form-action 'none'",
        ),
    );
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    res
}

/// A library error as the page shows it: 422 with the message.
fn failed(e: crate::Error) -> Response {
    let status = match e {
        crate::Error::Io { .. } => StatusCode::INTERNAL_SERVER_ERROR,
        _ => StatusCode::UNPROCESSABLE_ENTITY,
    };
    (status, axum::Json(serde_json::json!({ "error": e.to_string() }))).into_response()
}

/// Runs `f` on the blocking pool.
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, Response> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|_| (StatusCode::INTERNAL_SERVER_ERROR, "the render stopped\n").into_response())
}

fn png(bytes: Vec<u8>) -> Response {
    ([(header::CONTENT_TYPE, "image/png")], bytes).into_response()
}

async fn info(Shared(s): Shared<Arc<State>>) -> Response {
    match blocking(move || s.info()).await {
        Ok(i) => axum::Json(i).into_response(),
        Err(r) => r,
    }
}

/// `?exact=1`: the PNG bytes `mien still` writes, not the fast preview's.
#[derive(Deserialize)]
struct Exact {
    #[serde(default)]
    exact: u8,
}

/// The still for a pose; `X-Mien-Faps` carries its 31 values and
/// `X-Mien-Held` the share the fold guard let through.
async fn still(
    Shared(s): Shared<Arc<State>>,
    Query(q): Query<Exact>,
    axum::Json(pose): axum::Json<PoseRequest>,
) -> Response {
    let r = blocking(move || {
        let faps = s.faps(&pose)?;
        let (bytes, held) = s.still_png(&pose, q.exact == 1)?;
        Ok::<_, crate::Error>((faps, bytes, held))
    })
    .await;
    match r {
        Ok(Ok((faps, bytes, held))) => {
            let values: Vec<String> = faps.0.iter().map(|v| format!("{v:?}")).collect();
            let mut res = png(bytes);
            let h = res.headers_mut();
            if let Ok(v) = HeaderValue::from_str(&values.join(",")) {
                h.insert("x-mien-faps", v);
            }
            if let Ok(v) = HeaderValue::from_str(&format!("{held}")) {
                h.insert("x-mien-held", v);
            }
            res
        }
        Ok(Err(e)) => failed(e),
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PointsRequest {
    points: Vec<[f32; 2]>,
    #[serde(default)]
    save: bool,
}

async fn points(Shared(s): Shared<Arc<State>>, axum::Json(req): axum::Json<PointsRequest>) -> Response {
    match blocking(move || s.set_points(&req.points, req.save)).await {
        Ok(Ok((points, saved))) => axum::Json(serde_json::json!({ "points": points, "saved": saved })).into_response(),
        Ok(Err(e)) => failed(e),
        Err(r) => r,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileRequest {
    name: String,
    #[serde(default)]
    description: String,
    pose: PoseRequest,
    #[serde(default)]
    overwrite: bool,
}

async fn profile(Shared(s): Shared<Arc<State>>, axum::Json(req): axum::Json<ProfileRequest>) -> Response {
    match blocking(move || s.save_profile(&req.name, &req.description, &req.pose, req.overwrite)).await {
        Ok(Ok((toml, saved))) => axum::Json(serde_json::json!({ "toml": toml, "saved": saved })).into_response(),
        Ok(Err(e)) => failed(e),
        Err(r) => r,
    }
}

/// The timeline's track (reloaded if the file changed), or its error.
async fn timeline(Shared(s): Shared<Arc<State>>) -> Response {
    let r = blocking(move || {
        let (version, loaded) = s.timeline()?;
        Some(match loaded {
            Err(e) => serde_json::json!({ "version": version, "error": e }),
            Ok(t) => {
                let tl = &t.timeline;
                serde_json::json!({
                    "version": version,
                    "file": tl.file().display().to_string(),
                    "fps": tl.fps().get(),
                    "duration": tl.duration(),
                    "frames": t.faps.len(),
                    "width": t.subject.image().width(),
                    "height": t.subject.image().height(),
                    "keys": tl.keys().iter().map(|k| serde_json::json!({"at": k.at, "label": k.label})).collect::<Vec<_>>(),
                    "visemes": tl.visemes().iter().map(|c| serde_json::json!({"at": c.at, "end": c.end, "label": c.label})).collect::<Vec<_>>(),
                })
            }
        })
    })
    .await;
    match r {
        Ok(Some(v)) => axum::Json(v).into_response(),
        Ok(None) => (
            StatusCode::NOT_FOUND,
            "no timeline: start the studio with --timeline FILE\n",
        )
            .into_response(),
        Err(r) => r,
    }
}

#[derive(Deserialize)]
struct FrameQuery {
    i: usize,
    #[serde(default)]
    exact: u8,
}

async fn frame(Shared(s): Shared<Arc<State>>, Query(q): Query<FrameQuery>) -> Response {
    match blocking(move || s.frame_png(q.i, q.exact == 1)).await {
        Ok(Ok(bytes)) => png(bytes),
        Ok(Err(e)) => failed(e),
        Err(r) => r,
    }
}

async fn start_export(Shared(s): Shared<Arc<State>>, axum::Json(req): axum::Json<ExportRequest>) -> Response {
    match blocking(move || s.start_export(&req)).await {
        Ok(Ok(e)) => axum::Json(serde_json::json!({ "id": e.id, "total": e.total_frames })).into_response(),
        Ok(Err(e)) => failed(e),
        Err(r) => r,
    }
}

async fn export_status(Shared(s): Shared<Arc<State>>) -> Response {
    let Some(e) = s.export() else {
        return axum::Json(serde_json::json!({ "id": null })).into_response();
    };
    let result = e.result.lock().unwrap_or_else(|p| p.into_inner());
    let (done, error, name, bytes, line) = match &*result {
        None => (false, None, None, None, None),
        Some(Ok(x)) => (
            true,
            None,
            Some(x.name.clone()),
            Some(x.bytes.len()),
            Some(x.line.clone()),
        ),
        Some(Err(msg)) => (true, Some(msg.clone()), None, None, None),
    };
    axum::Json(serde_json::json!({
        "id": e.id,
        "frames": e.done_frames.load(std::sync::atomic::Ordering::Relaxed),
        "total": e.total_frames,
        "done": done,
        "error": error,
        "name": name,
        "bytes": bytes,
        "line": line,
    }))
    .into_response()
}

async fn export_file(Shared(s): Shared<Arc<State>>) -> Response {
    let Some(e) = s.export() else {
        return (StatusCode::NOT_FOUND, "nothing exported yet\n").into_response();
    };
    let result = e.result.lock().unwrap_or_else(|p| p.into_inner());
    match &*result {
        Some(Ok(super::state::Exported { name, bytes, .. })) => {
            let kind = match name.rsplit('.').next() {
                Some("gif") => "image/gif",
                Some("apng") | Some("png") => "image/apng",
                Some("webp") => "image/webp",
                Some("webm") => "video/webm",
                _ => "application/octet-stream",
            };
            let disposition = format!("attachment; filename=\"{name}\"");
            let mut res = Response::new(Body::from(bytes.clone()));
            let h = res.headers_mut();
            h.insert(header::CONTENT_TYPE, HeaderValue::from_static(kind));
            if let Ok(v) = HeaderValue::from_str(&disposition) {
                h.insert(header::CONTENT_DISPOSITION, v);
            }
            res
        }
        _ => (StatusCode::NOT_FOUND, "the export is not finished\n").into_response(),
    }
}
