//! A small Chrome DevTools Protocol client for the studio's browser test:
//! Chromium started with `--remote-debugging-pipe` (JSON messages ended by
//! a NUL byte, read from its fd 3 and written to its fd 4), one tab
//! attached in flat mode. It replaces the `headless_chrome` crate, whose
//! build pulled in an HTTP client and a TLS library (aws-lc) that a test
//! which only talks over a pipe never uses. Only what the test needs.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::os::fd::{AsRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// How long one call may take before the test fails.
const CALL_TIMEOUT: Duration = Duration::from_secs(60);

pub struct Browser {
    child: Child,
    to_chrome: Mutex<File>,
    from_chrome: Mutex<Receiver<Value>>,
    next_id: Mutex<u64>,
    _profile: tempfile::TempDir,
}

impl Browser {
    /// Starts the browser at `path`, headless, with its window
    /// `width` × `height` and `args` added.
    pub fn launch(path: &Path, width: u32, height: u32, args: &[&str]) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let (chrome_reads, we_write) = std::io::pipe().unwrap();
        let (we_read, chrome_writes) = std::io::pipe().unwrap();
        // The child's ends moved to 10 and up first, so that neither is
        // already 3 or 4 when the other is put there.
        let high = |fd: OwnedFd| rustix::io::fcntl_dupfd_cloexec(&fd, 10).unwrap();
        let (r, w) = (high(chrome_reads.into()), high(chrome_writes.into()));
        let (r_fd, w_fd) = (r.as_raw_fd(), w.as_raw_fd());
        let mut cmd = Command::new(path);
        cmd.args([
            "--headless",
            "--remote-debugging-pipe",
            "--no-sandbox",
            "--no-default-browser-check",
            &format!("--window-size={width},{height}"),
            &format!("--user-data-dir={}", profile.path().display()),
        ])
        .args(args)
        .arg("about:blank")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        // SAFETY: between fork and exec only dup2 runs (async-signal-safe):
        // the pipe's ends become the child's fds 3 and 4, without
        // close-on-exec.
        unsafe {
            cmd.pre_exec(move || {
                for (from, to) in [(r_fd, 3), (w_fd, 4)] {
                    if libc_dup2(from, to) < 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                Ok(())
            });
        }
        let child = cmd.spawn().expect("start chromium");
        drop((r, w));
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(File::from(OwnedFd::from(we_read)));
            loop {
                let mut buf = Vec::new();
                match reader.read_until(0, &mut buf) {
                    Ok(0) | Err(_) => return,
                    Ok(_) => {
                        buf.pop_if(|b| *b == 0);
                        let Ok(v) = serde_json::from_slice::<Value>(&buf) else {
                            continue;
                        };
                        if tx.send(v).is_err() {
                            return;
                        }
                    }
                }
            }
        });
        Browser {
            child,
            to_chrome: Mutex::new(File::from(OwnedFd::from(we_write))),
            from_chrome: Mutex::new(rx),
            next_id: Mutex::new(1),
            _profile: profile,
        }
    }

    /// Sends one command (to a tab when `session` is given) and waits for
    /// its answer; events that arrive meanwhile are dropped.
    pub fn call(&self, session: Option<&str>, method: &str, params: Value) -> Result<Value, String> {
        let rx = self.from_chrome.lock().unwrap();
        let id = {
            let mut n = self.next_id.lock().unwrap();
            *n += 1;
            *n
        };
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).unwrap();
        bytes.push(0);
        self.to_chrome
            .lock()
            .unwrap()
            .write_all(&bytes)
            .map_err(|e| format!("{method}: the browser's pipe: {e}"))?;
        let deadline = Instant::now() + CALL_TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let v = match rx.recv_timeout(left) {
                Ok(v) => v,
                Err(RecvTimeoutError::Timeout) => return Err(format!("{method}: no answer in {CALL_TIMEOUT:?}")),
                Err(RecvTimeoutError::Disconnected) => return Err(format!("{method}: the browser quit")),
            };
            if v["id"].as_u64() != Some(id) {
                continue;
            }
            if let Some(e) = v.get("error") {
                return Err(format!("{method}: {e}"));
            }
            return Ok(v["result"].clone());
        }
    }

    /// A new tab on `about:blank`, attached.
    pub fn new_tab(&self) -> Tab<'_> {
        let target = self
            .call(None, "Target.createTarget", json!({ "url": "about:blank" }))
            .unwrap();
        let session = self
            .call(
                None,
                "Target.attachToTarget",
                json!({ "targetId": target["targetId"], "flatten": true }),
            )
            .unwrap();
        Tab {
            browser: self,
            session: session["sessionId"].as_str().unwrap().to_string(),
            pressed: std::cell::Cell::new(false),
        }
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.call(None, "Browser.close", json!({}));
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn libc_dup2(from: i32, to: i32) -> i32 {
    // SAFETY: dup2 on descriptors this process owns.
    unsafe extern "C" {
        fn dup2(oldfd: i32, newfd: i32) -> i32;
    }
    unsafe { dup2(from, to) }
}

/// Which mouse event [`Tab::mouse`] sends.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Mouse {
    Moved,
    Pressed,
    Released,
}

pub struct Tab<'a> {
    browser: &'a Browser,
    session: String,
    /// Whether the left button is down (moves then carry it, as a drag's do).
    pressed: std::cell::Cell<bool>,
}

impl Tab<'_> {
    pub fn call(&self, method: &str, params: Value) -> Result<Value, String> {
        self.browser.call(Some(&self.session), method, params)
    }

    /// The page as `width` × `height` CSS pixels at scale 1.
    pub fn set_viewport(&self, width: u32, height: u32) {
        self.call(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false }),
        )
        .unwrap();
    }

    /// Evaluates `expr` in the page, awaiting a promise; its value (JSON
    /// values only; `undefined` is null).
    pub fn evaluate(&self, expr: &str) -> Result<Value, String> {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expr, "awaitPromise": true, "returnByValue": true, "userGesture": true }),
        )?;
        if let Some(e) = r.get("exceptionDetails") {
            return Err(format!(
                "{expr}: {}",
                e["exception"]["description"].as_str().unwrap_or(&e.to_string())
            ));
        }
        Ok(r["result"].get("value").cloned().unwrap_or(Value::Null))
    }

    /// Opens `url` and waits until its page has loaded.
    pub fn navigate(&self, url: &str) {
        self.call("Page.enable", json!({})).unwrap();
        self.call("Page.navigate", json!({ "url": url })).unwrap();
        let deadline = Instant::now() + CALL_TIMEOUT;
        let loaded = format!("location.href === {} && document.readyState === 'complete'", json!(url));
        while self.evaluate(&loaded) != Ok(Value::Bool(true)) {
            assert!(Instant::now() < deadline, "{url} did not load");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The centre of the element `element` (a JavaScript expression), in
    /// the viewport, after scrolling it into view.
    pub fn centre(&self, element: &str) -> (f64, f64) {
        let v = self
            .evaluate(&format!(
                "(() => {{ const e = {element}; if (!e) return null; e.scrollIntoView({{block: 'nearest', inline: 'nearest'}});
                   const r = e.getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; }})()"
            ))
            .unwrap();
        let xy = v.as_array().unwrap_or_else(|| panic!("no element {element}"));
        (xy[0].as_f64().unwrap(), xy[1].as_f64().unwrap())
    }

    /// A left-button mouse event at (x, y).
    pub fn mouse(&self, kind: Mouse, x: f64, y: f64) {
        self.pressed.set(match kind {
            Mouse::Moved => self.pressed.get(),
            Mouse::Pressed => true,
            Mouse::Released => false,
        });
        let name = match kind {
            Mouse::Moved => "mouseMoved",
            Mouse::Pressed => "mousePressed",
            Mouse::Released => "mouseReleased",
        };
        let buttons = if self.pressed.get() { 1 } else { 0 };
        self.call(
            "Input.dispatchMouseEvent",
            json!({ "type": name, "x": x, "y": y, "button": "left", "buttons": buttons, "clickCount": 1 }),
        )
        .unwrap();
    }

    /// Clicks the element matching the CSS `selector`, as a user would
    /// (the mouse moved to its centre, pressed and released).
    pub fn click(&self, selector: &str) {
        self.click_element(&format!("document.querySelector({})", json!(selector)));
    }

    /// Clicks the element a JavaScript expression gives.
    pub fn click_element(&self, element: &str) {
        let (x, y) = self.centre(element);
        self.mouse(Mouse::Moved, x, y);
        self.mouse(Mouse::Pressed, x, y);
        self.mouse(Mouse::Released, x, y);
    }

    /// Gives the keyboard focus to the element matching `selector`.
    pub fn focus(&self, selector: &str) {
        self.evaluate(&format!("document.querySelector({}).focus()", json!(selector)))
            .unwrap();
    }

    /// Presses and releases `key` (a DOM key name: ArrowRight, ArrowUp …),
    /// with Shift held if `shift`.
    pub fn press_key(&self, key: &str, shift: bool) {
        let code = match key {
            "ArrowLeft" => 37,
            "ArrowUp" => 38,
            "ArrowRight" => 39,
            "ArrowDown" => 40,
            "Enter" => 13,
            "Escape" => 27,
            k => panic!("no key code for {k}"),
        };
        for kind in ["rawKeyDown", "keyUp"] {
            self.call(
                "Input.dispatchKeyEvent",
                json!({ "type": kind, "key": key, "code": key, "windowsVirtualKeyCode": code,
                        "nativeVirtualKeyCode": code, "modifiers": if shift { 8 } else { 0 } }),
            )
            .unwrap();
        }
    }

    /// The viewport as a PNG.
    pub fn screenshot(&self) -> Vec<u8> {
        use base64::Engine;
        let r = self
            .call(
                "Page.captureScreenshot",
                json!({ "format": "png", "fromSurface": true }),
            )
            .unwrap();
        base64::engine::general_purpose::STANDARD
            .decode(r["data"].as_str().unwrap())
            .unwrap()
    }
}
