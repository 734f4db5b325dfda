//! `mien studio`: the seed's interactive editor (its Figure 6.5) as a local
//! web page. The face in the middle, re-rendered by `mien still`'s code as
//! a slider moves; the expression and viseme buttons along the top; the
//! component actions in the seed's four groups on the right, and every FAP
//! below them; a point editor; a timeline player that follows its file;
//! exports through `mien render`'s code (docs/studio.md).
//!
//! [`Studio::bind`] loads everything and binds 127.0.0.1 (nothing else
//! listens), [`Studio::url`] is the address with its random token, and
//! [`Studio::serve`] answers until a signal asks it to stop. `state.rs`
//! holds the actions, `http.rs` the routes and the guard, `components.rs`
//! the sliders, `page/` the embedded HTML, CSS and JavaScript.

mod components;
mod http;
mod serve;
mod state;

use std::sync::Arc;

pub use state::Options;

use crate::error::{Error, Result};

/// A loaded studio with its port bound, not yet answering.
pub struct Studio {
    listener: std::net::TcpListener,
    port: u16,
    state: Arc<state::State>,
}

impl Studio {
    /// Loads the face, profiles and timeline and binds 127.0.0.1:`port`
    /// (0: a port the system chooses).
    pub fn bind(options: &Options) -> Result<Studio> {
        let state = Arc::new(state::State::load(options)?);
        let listener = std::net::TcpListener::bind(("127.0.0.1", options.port)).map_err(|e| {
            Error::io(
                format!("127.0.0.1:{}", options.port),
                "cannot listen (is another program using the port? leave --port out to take a free one)",
                e,
            )
        })?;
        let port = listener
            .local_addr()
            .map_err(|e| Error::io("127.0.0.1", "cannot read the port", e))?
            .port();
        Ok(Studio { listener, port, state })
    }

    /// The page's address, with the token every request must carry.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/?token={}", self.port, self.state.token())
    }

    /// Answers requests until SIGINT, SIGTERM or SIGHUP (`crate::cancel`);
    /// then stops taking connections and returns.
    pub fn serve(self) -> Result<()> {
        let guard = Arc::new(http::Guard {
            token: self.state.token().to_string(),
            hosts: [format!("127.0.0.1:{}", self.port), format!("localhost:{}", self.port)],
        });
        let app = http::app(self.state.clone(), guard);
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_io()
            .enable_time()
            .build()
            .map_err(|e| Error::io("mien studio", "cannot start the server", e))?;
        self.listener
            .set_nonblocking(true)
            .map_err(|e| Error::io("127.0.0.1", "cannot listen", e))?;
        let served = runtime.block_on(async move {
            let listener = tokio::net::TcpListener::from_std(self.listener)?;
            let stopped = || async {
                while crate::cancel::requested().is_none() {
                    tokio::time::sleep(std::time::Duration::from_millis(50)).await;
                }
            };
            let server = tokio::spawn(async move {
                serve::serve(listener, app, stopped()).await;
                Ok::<(), std::io::Error>(())
            });
            stopped().await;
            // Requests under way finish; a connection that never does
            // (a client stalled mid-request) does not hold the exit.
            match tokio::time::timeout(std::time::Duration::from_secs(1), server).await {
                Ok(Ok(r)) => r,
                _ => Ok(()),
            }
        });
        // Open connections (a browser keeps some) get a moment, not forever.
        runtime.shutdown_timeout(std::time::Duration::from_millis(500));
        served.map_err(|e| Error::io("127.0.0.1", "the server stopped", e))
    }
}
