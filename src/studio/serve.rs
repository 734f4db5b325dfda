//! The studio's accept loop: hyper's HTTP/1 server with the timeouts and
//! the cap that `axum::serve` does not have (docs/studio.md, "The server").
//!
//! - A connection that sends no complete request head within
//!   [`HEADER_TIMEOUT`] is closed, whether it is new (a client that
//!   connects and says nothing) or idle between requests (keep-alive).
//! - A request whose handler has not answered within [`REQUEST_TIMEOUT`]
//!   (a body that never arrives) gets 408 and its connection closes.
//! - At most [`MAX_CONNECTIONS`] are open: a new one past the cap closes
//!   the oldest connection that has no request under way, so a flood of
//!   half-open connections neither locks out a new request nor holds more
//!   than the cap's memory.

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::Router;
use axum::body::Body;
use axum::http::{Request, Response, StatusCode};
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::sync::Notify;

/// Longest wait for a request head (a new connection's first, or the next
/// on a kept-alive one).
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// Longest a request may take to be answered (its body read and handled).
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(60);
/// Most connections open at once.
pub const MAX_CONNECTIONS: usize = 128;

/// One open connection: whether a request is under way, and how to close it.
struct Open {
    busy: Arc<AtomicBool>,
    close: Arc<Notify>,
}

/// The open connections, oldest first (by their number).
#[derive(Default)]
struct Connections {
    open: Mutex<BTreeMap<u64, Open>>,
    next: AtomicU64,
    /// Set once more than [`TRIM_ABOVE`] were open, until memory is trimmed.
    crowded: AtomicBool,
}

/// Open connections past which, once they are gone again, the freed memory
/// is handed back to the system.
const TRIM_ABOVE: usize = 64;

impl Connections {
    /// Registers a new connection; past the cap, closes the oldest idle one.
    fn add(&self) -> (u64, Arc<AtomicBool>, Arc<Notify>) {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let busy = Arc::new(AtomicBool::new(false));
        let close = Arc::new(Notify::new());
        let mut open = self.open.lock().unwrap_or_else(|e| e.into_inner());
        if open.len() >= MAX_CONNECTIONS {
            let idle = open
                .iter()
                .find(|(_, o)| !o.busy.load(Ordering::Acquire))
                .map(|(&k, _)| k);
            if let Some(k) = idle.and_then(|k| open.remove(&k)) {
                // `notify_one` keeps the permit if the task is not waiting yet.
                k.close.notify_one();
            }
        }
        if open.len() > TRIM_ABOVE {
            self.crowded.store(true, Ordering::Relaxed);
        }
        open.insert(
            id,
            Open {
                busy: busy.clone(),
                close: close.clone(),
            },
        );
        (id, busy, close)
    }
    fn remove(&self, id: u64) {
        let left = {
            let mut open = self.open.lock().unwrap_or_else(|e| e.into_inner());
            open.remove(&id);
            open.len()
        };
        if left <= TRIM_ABOVE / 8 && self.crowded.swap(false, Ordering::Relaxed) {
            trim();
        }
    }
    #[cfg(test)]
    fn len(&self) -> usize {
        self.open.lock().unwrap().len()
    }
}

/// Serves `app` on `listener` until `stop` resolves; then lets requests
/// under way finish (each connection shuts down gracefully).
pub async fn serve(listener: tokio::net::TcpListener, app: Router, stop: impl std::future::Future<Output = ()>) {
    let connections = Arc::new(Connections::default());
    let stopping = Arc::new(tokio::sync::watch::Sender::new(false));
    tokio::pin!(stop);
    loop {
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                // Out of file descriptors, or a connection reset before it
                // was taken: try again shortly rather than spin.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(5)).await;
                    continue;
                }
            },
            _ = &mut stop => break,
        };
        let (id, busy, close) = connections.add();
        let connections = connections.clone();
        let mut stopped = stopping.subscribe();
        let app = app.clone();
        tokio::spawn(async move {
            let service = hyper::service::service_fn(move |req: Request<Incoming>| {
                let mut app = app.clone();
                let busy = busy.clone();
                async move {
                    busy.store(true, Ordering::Release);
                    let call = tower_service::Service::call(&mut app, req.map(Body::new));
                    let res = match tokio::time::timeout(REQUEST_TIMEOUT, call).await {
                        Ok(res) => res.unwrap_or_else(|e: Infallible| match e {}),
                        Err(_) => timed_out(),
                    };
                    busy.store(false, Ordering::Release);
                    Ok::<_, Infallible>(res)
                }
            });
            let conn = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(stream), service);
            tokio::pin!(conn);
            let stop = async move {
                // (The guard `wait_for` returns is dropped here: it is not Send.)
                let _ = stopped.wait_for(|s| *s).await.map(|_| ());
            };
            tokio::select! {
                _ = conn.as_mut() => {}
                _ = close.notified() => {}
                _ = stop => {
                    conn.as_mut().graceful_shutdown();
                    let _ = conn.as_mut().await;
                }
            }
            connections.remove(id);
        });
    }
    stopping.send_replace(true);
}

/// Hands memory freed by closed connections back to the system: glibc
/// keeps it in its arenas otherwise, and a flood of connections would
/// leave the studio that much larger for good.
fn trim() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[allow(unsafe_code)]
    // SAFETY: malloc_trim only releases free heap pages; it takes no
    // pointers and is safe to call from any thread at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}

fn timed_out() -> Response<Body> {
    let mut res = Response::new(Body::from("the request took too long (its body never came?)\n"));
    *res.status_mut() = StatusCode::REQUEST_TIMEOUT;
    res.headers_mut().insert(
        axum::http::header::CONNECTION,
        axum::http::HeaderValue::from_static("close"),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn past_the_cap_the_oldest_idle_connection_is_closed() {
        let c = Connections::default();
        let first: Vec<_> = (0..MAX_CONNECTIONS).map(|_| c.add()).collect();
        // The oldest is busy: the second oldest goes.
        first[0].1.store(true, Ordering::Release);
        let _new = c.add();
        assert_eq!(c.len(), MAX_CONNECTIONS);
        let open = c.open.lock().unwrap();
        assert!(open.contains_key(&first[0].0), "a busy connection was closed");
        assert!(!open.contains_key(&first[1].0), "the oldest idle one stayed");
    }
}
