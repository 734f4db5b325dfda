//! `mien studio` over plain HTTP (the browser test is `studio_browser.rs`):
//! who it answers, that its pixels and files are `mien still`'s, that bad
//! requests get 4xx and leave it running, that a stalled client holds up
//! nobody, and that a signal stops it cleanly.

mod common;

use common::*;
use std::time::{Duration, Instant};

/// Starts an export (`request`, the page's JSON) and waits for it: the
/// export's final status, or `{"refused": message}` when it is refused
/// before it starts.
fn export(s: &StudioProcess, request: &str) -> serde_json::Value {
    let (code, body, _) = s.post("/api/export", request);
    if code != 200 {
        return serde_json::json!({ "refused": String::from_utf8_lossy(&body) });
    }
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let st: serde_json::Value = serde_json::from_slice(&s.get("/api/export").1).unwrap();
        if st["done"] == true {
            return st;
        }
        assert!(Instant::now() < deadline, "export did not finish");
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn sample_studio(extra: &[&str]) -> StudioProcess {
    let (face, lm) = (sample("sample.png"), sample("sample.json"));
    let mut args = vec!["--face", face.as_str(), "--landmarks", lm.as_str()];
    args.extend_from_slice(extra);
    StudioProcess::start(&args)
}

#[test]
fn answers_only_with_its_token_and_its_own_host() {
    let s = sample_studio(&[]);
    assert_eq!(s.get("/").0, 200);
    assert_eq!(s.get("/api/info").0, 200);
    // No token, a wrong one, a prefix of the right one.
    for path in ["/", "/api/info", "/studio.js"] {
        let (code, _, _) = s.raw(
            &format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nConnection: close\r\n\r\n"),
            b"",
        );
        assert_eq!(code, 403, "{path} without a token");
    }
    // The right token with its last digit changed.
    let last = if s.token.ends_with('0') { '1' } else { '0' };
    let wrong = format!("{}{last}", &s.token[..s.token.len() - 1]);
    let (code, _, _) = s.raw(
        &format!("GET /api/info?token={wrong} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nConnection: close\r\n\r\n"),
        b"",
    );
    assert_eq!(code, 403);
    let (code, _, _) = s.raw(
        &format!(
            "GET /api/info?token={} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nConnection: close\r\n\r\n",
            &s.token[..8]
        ),
        b"",
    );
    assert_eq!(code, 403);
    // DNS rebinding: the right token from a page on another name.
    for host in [
        "evil.example:{port}",
        "127.0.0.1:1",
        "127.0.0.1",
        "localhost.evil:{port}",
    ] {
        let (code, _, _) = s.raw(
            &format!("GET /api/info?token={{token}} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"),
            b"",
        );
        assert_eq!(code, 421, "Host {host}");
    }
    let (code, _, _) = s.raw(
        "GET /api/info?token={token} HTTP/1.1\r\nHost: localhost:{port}\r\nConnection: close\r\n\r\n",
        b"",
    );
    assert_eq!(code, 200, "localhost is this server too");
    // Files it was not given, by any spelling.
    for path in [
        "/../Cargo.toml",
        "/%2e%2e/Cargo.toml",
        "/Cargo.toml",
        "/faces/sample.json",
        "/src/studio/page/studio.js",
        "//etc/passwd",
    ] {
        let (code, body, _) = s.get(path);
        assert_eq!(code, 404, "{path}");
        let body = String::from_utf8_lossy(&body);
        assert!(!body.contains("[package]") && !body.contains("root:"), "{path}: {body}");
    }
    // The page's assets carry the token in their addresses.
    let (_, page, head) = s.get("/");
    let page = String::from_utf8(page).unwrap();
    assert!(page.contains(&format!("/studio.js?token={}", s.token)), "{page}");
    assert!(head.to_ascii_lowercase().contains("content-security-policy"), "{head}");
}

#[test]
fn listens_on_loopback_only() {
    let s = sample_studio(&[]);
    // The port answers on 127.0.0.1 …
    assert!(std::net::TcpStream::connect(("127.0.0.1", s.port)).is_ok());
    // … and on no other address of this machine.
    let others: Vec<std::net::IpAddr> = std::fs::read_to_string("/proc/net/fib_trie")
        .unwrap_or_default()
        .lines()
        .zip(
            std::fs::read_to_string("/proc/net/fib_trie")
                .unwrap_or_default()
                .lines()
                .skip(1),
        )
        .filter(|(_, next)| next.contains("/32 host LOCAL"))
        .filter_map(|(l, _)| l.trim().trim_start_matches("|-- ").parse().ok())
        .filter(|a: &std::net::IpAddr| !a.is_loopback())
        .collect();
    for a in others {
        let r = std::net::TcpStream::connect_timeout(&(a, s.port).into(), Duration::from_millis(500));
        assert!(r.is_err(), "answers on {a}");
    }
}

#[test]
fn the_preview_is_mien_still_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let s = sample_studio(&[]);
    let cases = [
        (r#"{"profile":"smile"}"#, vec!["--profile", "smile"]),
        (
            r#"{"profile":"laugh","amount":0.6,"set":{"open_jaw":0.35,"close_t_l_eyelid":0.2}}"#,
            vec![
                "--profile",
                "laugh",
                "--amount",
                "0.6",
                "--set",
                "close_t_l_eyelid=0.2",
                "--set",
                "open_jaw=0.35",
            ],
        ),
        (
            r#"{"viseme":"oh","amount":1.2}"#,
            vec!["--viseme", "oh", "--amount", "1.2"],
        ),
    ];
    for (i, (json, flags)) in cases.iter().enumerate() {
        let (code, png, head) = s.post("/api/still?exact=1", json);
        assert_eq!(code, 200, "{json}: {}", String::from_utf8_lossy(&png));
        assert!(head.to_ascii_lowercase().contains("x-mien-faps:"), "{head}");
        let want = sample_still(dir.path(), &format!("{i}.png"), flags);
        assert!(png == want, "{json}: the saved PNG differs from mien still's");
        // The live preview is encoded for speed: other bytes, the same pixels.
        let (code, fast, _) = s.post("/api/still", json);
        assert_eq!(code, 200);
        assert!(fast != want, "the preview is not the fast encoding");
        let decode = |b: &[u8]| image::load_from_memory(b).unwrap().to_rgba8();
        assert!(
            decode(&fast) == decode(&want),
            "{json}: the preview's pixels differ from mien still's"
        );
    }
}

#[test]
fn bad_requests_get_4xx_and_the_studio_keeps_running() {
    let s = sample_studio(&[]);
    let big = vec![b'x'; 300 * 1024];
    let cases: Vec<(String, Vec<u8>)> = vec![
        (
            "POST /api/still?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: 9\r\nConnection: close\r\n\r\n".into(),
            b"{\"prof\":1".to_vec(),
        ),
        (
            format!("POST /api/still?token={{token}} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n", big.len()),
            big.clone(),
        ),
        ("GARBAGE\r\n\r\n".into(), vec![]),
        ("GET /api/frame?i=x&token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n".into(), vec![]),
        ("DELETE /api/info?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n".into(), vec![]),
    ];
    for (req, body) in &cases {
        let (code, text, _) = s.raw(req, body);
        assert!(
            (400..500).contains(&code),
            "{req:?} → {code} {}",
            String::from_utf8_lossy(&text)
        );
    }
    // Names it does not know: 422 with the message `mien still` gives.
    for (json, mention) in [
        (r#"{"profile":"smirk"}"#, "smirk"),
        (r#"{"profile":"smile","set":{"open_jaws":1}}"#, "open_jaws"),
        (r#"{"profile":"smile","amount":1e40}"#, ""),
    ] {
        let (code, body, _) = s.post("/api/still", json);
        let body = String::from_utf8_lossy(&body);
        assert!((400..500).contains(&code), "{json} → {code}");
        assert!(body.contains(mention), "{json}: {body}");
    }
    // Points out of order are refused with what is wrong; the face keeps
    // the points it had.
    let (_, info, _) = s.get("/api/info");
    let info: serde_json::Value = serde_json::from_slice(&info).unwrap();
    let mut points: Vec<[f32; 2]> = serde_json::from_value(info["points"]["points"].clone()).unwrap();
    for i in 26..32 {
        points.swap(i, i + 6); // the eyes swapped (27–32 with 33–38)
    }
    let (code, body, _) = s.post("/api/points", &serde_json::json!({ "points": points }).to_string());
    let body = String::from_utf8_lossy(&body);
    assert_eq!(code, 422, "{}", &body[..body.len().min(300)]);
    assert!(body.contains("the point editor"), "{body}");
    let (_, after, _) = s.get("/api/info");
    let after: serde_json::Value = serde_json::from_slice(&after).unwrap();
    assert!(after["points"] == info["points"], "refused points were taken");
    assert_eq!(s.get("/api/info").0, 200, "still answering");
}

#[test]
fn a_stalled_client_holds_up_no_one() {
    use std::io::Write;
    let s = sample_studio(&[]);
    // Half a request, never finished; and one that sends a body slowly.
    let mut stalled = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    stalled.write_all(b"GET /api/info?token=").unwrap();
    let mut slow = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    slow.write_all(
        format!(
            "POST /api/still?token={} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{{",
            s.token, s.port
        )
        .as_bytes(),
    )
    .unwrap();
    let t = Instant::now();
    for _ in 0..5 {
        assert_eq!(s.post("/api/still", r#"{"profile":"smile"}"#).0, 200);
    }
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    drop((stalled, slow));
}

#[test]
fn saved_profiles_and_points_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let profiles = dir.path().join("profiles");
    copy_dir(&root().join("profiles"), &profiles);
    let points = dir.path().join("points.json");
    let s = sample_studio(&[
        "--save-profiles",
        profiles.to_str().unwrap(),
        "--save-landmarks",
        points.to_str().unwrap(),
    ]);
    let pose = r#"{"profile":"surprise","amount":0.8,"set":{"raise_l_cornerlip":1.21,"open_jaw":0.41}}"#;
    let (code, body, _) = s.post(
        "/api/profile",
        &format!(r#"{{"name":"my-surprise","description":"a test","pose":{pose}}}"#),
    );
    assert_eq!(code, 200, "{}", String::from_utf8_lossy(&body));
    let saved = profiles.join("expressions/my-surprise.toml");
    let text = std::fs::read_to_string(&saved).unwrap();
    let reply: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(reply["toml"].as_str().unwrap(), text, "the download is the saved file");
    // Saving again under the same name is refused unless confirmed.
    let again = format!(r#"{{"name":"my-surprise","pose":{pose}}}"#);
    assert_eq!(s.post("/api/profile", &again).0, 422);
    assert_eq!(std::fs::read_to_string(&saved).unwrap(), text);
    for bad in ["../escape", "", "UPPER", "a/b"] {
        let (code, _, _) = s.post("/api/profile", &format!(r#"{{"name":"{bad}","pose":{pose}}}"#));
        assert_eq!(code, 422, "{bad:?}");
    }
    assert!(!dir.path().join("escape.toml").exists());
    let (_, preview, _) = s.post("/api/still?exact=1", pose);
    let out = dir.path().join("round.png");
    let (face, lm) = (sample("sample.png"), sample("sample.json"));
    let o = mien(&[
        "still",
        "--face",
        &face,
        "--landmarks",
        &lm,
        "--profiles",
        profiles.to_str().unwrap(),
        "--profile",
        "my-surprise",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        preview,
        "the saved profile renders the preview's pixels"
    );
    // The studio knows it by name at once, and again after a restart.
    let listed = |s: &StudioProcess| {
        let (_, info, _) = s.get("/api/info");
        let info: serde_json::Value = serde_json::from_slice(&info).unwrap();
        info["profiles"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["name"] == "my-surprise")
    };
    assert!(listed(&s), "the saved profile is not among the studio's");
    let (code, by_name, _) = s.post("/api/still?exact=1", r#"{"profile":"my-surprise"}"#);
    assert_eq!(code, 200);
    assert_eq!(
        by_name, preview,
        "the saved profile by name is the pose it was saved from"
    );
    let restarted = sample_studio(&["--save-profiles", profiles.to_str().unwrap()]);
    assert!(listed(&restarted), "a restarted studio does not list the saved profile");
    drop(restarted);

    // Points: move the chin down 6 px, save, and the file has it.
    let (_, info, _) = s.get("/api/info");
    let info: serde_json::Value = serde_json::from_slice(&info).unwrap();
    let mut pts: Vec<[f32; 2]> = serde_json::from_value(info["points"]["points"].clone()).unwrap();
    pts[8][1] += 6.0;
    let (code, body, _) = s.post(
        "/api/points",
        &serde_json::json!({ "points": pts, "save": true }).to_string(),
    );
    assert_eq!(code, 200, "{}", String::from_utf8_lossy(&body));
    let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&points).unwrap()).unwrap();
    let chin = file["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["id"] == 9)
        .unwrap();
    assert!((chin["y"].as_f64().unwrap() - pts[8][1] as f64).abs() < 1e-3, "{chin}");
    // The saved file loads as the face's points: a still from it equals the studio's.
    let (_, studio_png, _) = s.post("/api/still?exact=1", r#"{"profile":"smile"}"#);
    let out2 = dir.path().join("moved.png");
    let o = mien(&[
        "still",
        "--face",
        &face,
        "--landmarks",
        points.to_str().unwrap(),
        "--profile",
        "smile",
        "-o",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out2).unwrap(), studio_png);
}

#[test]
fn the_timeline_reloads_and_exports_like_mien_render() {
    let dir = tempfile::tempdir().unwrap();
    let tl = dir.path().join("clip.toml");
    let text = format!(
        "face = {:?}\nlandmarks = {:?}\nfps = 10\nduration = 1.0\nsize = 128\n\
         [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 0.6\nexpression = \"smile\"\n\
         [[visemes]]\nat = 0.2\nviseme = \"oh\"\nduration = 0.3\n",
        sample("sample.png"),
        sample("sample.json")
    );
    std::fs::write(&tl, &text).unwrap();
    let s = StudioProcess::start(&["--timeline", tl.to_str().unwrap()]);
    let track: serde_json::Value = serde_json::from_slice(&s.get("/api/timeline").1).unwrap();
    assert_eq!(track["frames"], 10);
    assert_eq!(track["keys"][1]["label"], "smile");
    assert_eq!(track["visemes"][0]["label"], "oh");
    // A frame is the render's frame.
    let frames = dir.path().join("frames");
    let o = mien(&["render", tl.to_str().unwrap(), "-o", &format!("{}/", frames.display())]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (code, png, _) = s.get("/api/frame?i=7");
    assert_eq!(code, 200);
    let studio_frame = image::load_from_memory(&png).unwrap().to_rgba8();
    let mut names: Vec<_> = std::fs::read_dir(&frames).unwrap().map(|e| e.unwrap().path()).collect();
    names.sort();
    let rendered = image::open(&names[7]).unwrap().to_rgba8();
    assert!(studio_frame == rendered, "frame 7 differs from mien render's");
    assert!(s.get("/api/frame?i=10").0 >= 400);

    // An edit on disk is picked up; an error shows with its place.
    std::fs::write(&tl, text.replace("expression = \"smile\"", "expression = \"smirk\"")).unwrap();
    let broken: serde_json::Value = serde_json::from_slice(&s.get("/api/timeline").1).unwrap();
    assert!(broken["version"].as_u64() > track["version"].as_u64());
    let err = broken["error"].as_str().unwrap();
    assert!(err.contains("smirk") && err.contains("keys[1]"), "{err}");
    std::fs::write(&tl, text.replace("duration = 1.0", "duration = 1.5")).unwrap();
    let fixed: serde_json::Value = serde_json::from_slice(&s.get("/api/timeline").1).unwrap();
    assert_eq!(fixed["frames"], 15);

    // Export: the same bytes as `mien render` to a GIF.
    let st = export(&s, r#"{"format":"gif"}"#);
    assert!(st["error"].is_null() && st["refused"].is_null(), "{st}");
    assert_eq!(st["frames"], 15);
    let (code, gif, head) = s.get("/api/export/file");
    assert_eq!(code, 200);
    assert!(head.contains("attachment; filename=\"clip.gif\""), "{head}");
    let out = dir.path().join("clip.gif");
    let o = mien(&["render", tl.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(gif, std::fs::read(&out).unwrap(), "the export is mien render's GIF");
    // Nothing was written beside the timeline but what the test made.
    let mut here: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    here.sort();
    assert_eq!(here, ["clip.gif", "clip.toml", "frames"]);
    // Downloads are named for what they show and what they were fitted
    // for: a pose with a changed FAP, the timeline for a preset.
    for (request, name) in [
        (
            r#"{"format":"gif","pose":{"profile":"smile","set":{"open_jaw":0.4}}}"#,
            "smile+open_jaw0.4.gif",
        ),
        (r#"{"format":"gif","preset":"slack-emoji"}"#, "clip-slack-emoji.gif"),
    ] {
        let st = export(&s, request);
        assert!(st["error"].is_null() && st["refused"].is_null(), "{request}: {st}");
        let (_, _, head) = s.get("/api/export/file");
        assert!(
            head.contains(&format!("attachment; filename=\"{name}\"")),
            "{request}: {head}"
        );
    }
}

#[test]
fn bad_command_lines_exit_1_before_listening() {
    let dir = tempfile::tempdir().unwrap();
    let (face, lm) = (sample("sample.png"), sample("sample.json"));
    let missing = dir.path().join("nope.png");
    for (args, mention) in [
        (
            vec!["studio", "--face", missing.to_str().unwrap(), "--landmarks", &lm],
            "nope.png",
        ),
        (
            vec![
                "studio",
                "--face",
                &face,
                "--landmarks",
                &lm,
                "--save-profiles",
                missing.to_str().unwrap(),
            ],
            "--save-profiles",
        ),
        (
            vec!["studio", "--face", &face, "--landmarks", &lm, "--save-landmarks", &face],
            "sample.png",
        ),
    ] {
        let o = mien(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("mien: error: ") && err.contains(mention),
            "{args:?}: {err}"
        );
        assert!(
            o.stdout.is_empty(),
            "printed an address for a studio that did not start"
        );
    }
}

#[test]
fn ctrl_c_stops_it_cleanly() {
    use std::io::Read;
    let mut s = sample_studio(&[]);
    assert_eq!(s.get("/api/info").0, 200);
    // A browser's keep-alive connection stays open.
    let _idle = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    let t = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-INT", &s.child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = loop {
        if let Some(st) = s.child.try_wait().unwrap() {
            break st;
        }
        assert!(t.elapsed() < Duration::from_secs(5), "still running after Ctrl-C");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let mut err = String::new();
    s.child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(err.contains("studio stopped") && !err.contains("panicked"), "{err}");
    assert!(
        std::net::TcpStream::connect(("127.0.0.1", s.port)).is_err(),
        "still listening"
    );
}

/// A request that another page sends (its `Origin` is not the studio's)
/// is refused with 403 and changes nothing, even with the right token;
/// the studio's own origin is served.
#[test]
fn a_foreign_origin_is_refused_and_changes_nothing() {
    let s = sample_studio(&[]);
    let (_, before, _) = s.get("/api/info");
    let info: serde_json::Value = serde_json::from_slice(&before).unwrap();
    let mut points: Vec<[f64; 2]> = serde_json::from_value(info["points"]["points"].clone()).unwrap();
    points[8][1] += 6.0;
    let body = serde_json::json!({ "points": points }).to_string();
    for origin in [
        "http://evil.example",
        "null",
        "http://127.0.0.1:1",
        "https://127.0.0.1:{port}",
    ] {
        let (code, _, _) = s.raw(
            &format!(
                "POST /api/points?token={{token}} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nOrigin: {origin}\r\n\
                 Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                body.len()
            ),
            body.as_bytes(),
        );
        assert_eq!(code, 403, "Origin {origin}");
    }
    assert_eq!(s.get("/api/info").1, before, "a refused request changed the studio");
    let (code, _, _) = s.raw(
        "GET /api/info?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nOrigin: http://127.0.0.1:{port}\r\nConnection: close\r\n\r\n",
        b"",
    );
    assert_eq!(code, 200, "the studio's own origin");
}

/// A connection that says nothing is closed within the header timeout
/// (10 s), and one kept alive after a request is closed as well.
#[test]
fn a_silent_connection_is_closed() {
    use std::io::{Read, Write};
    let s = sample_studio(&[]);
    let t = Instant::now();
    let mut silent = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    let mut kept = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    kept.write_all(
        format!(
            "GET /api/info?token={} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n",
            s.token, s.port
        )
        .as_bytes(),
    )
    .unwrap();
    for (name, c) in [("silent", &mut silent), ("kept alive", &mut kept)] {
        c.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let mut all = Vec::new();
        let r = c.read_to_end(&mut all);
        assert!(r.is_ok(), "{name}: {r:?} after {:?}", t.elapsed());
        assert!(
            t.elapsed() < Duration::from_secs(14),
            "{name} closed after {:?}",
            t.elapsed()
        );
    }
    assert!(
        t.elapsed() >= Duration::from_secs(9),
        "closed too soon: {:?}",
        t.elapsed()
    );
}

/// The studio's resident memory, from /proc.
fn rss_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap()
}

/// 5 000 half-open connections (connected, half a request line, then
/// silence) do not delay a new request past 100 ms, and once they are gone
/// the studio's memory is back within 20 % of where it was.
#[test]
fn a_flood_of_half_open_connections_locks_out_no_one() {
    use std::io::Write;
    let s = sample_studio(&[]);
    let flood = |n: usize| {
        let mut open = Vec::new();
        for _ in 0..n {
            let mut c = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
            let _ = c.write_all(b"GET /api/info?tok");
            open.push(c);
        }
        std::thread::sleep(Duration::from_millis(500));
        open
    };
    // Warm: the first render, the page loaded, and the server's own tables
    // (tokio's, the allocator's) grown once by a small flood and its close.
    assert_eq!(s.post("/api/still", r#"{"profile":"smile"}"#).0, 200);
    assert_eq!(s.get("/").0, 200);
    drop(flood(300));
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(s.get("/api/info").0, 200);
    let start = rss_kib(s.child.id());
    let flood = flood(5000);
    let mut worst = Duration::ZERO;
    for _ in 0..5 {
        let t = Instant::now();
        assert_eq!(s.get("/api/info").0, 200);
        worst = worst.max(t.elapsed());
    }
    let during = rss_kib(s.child.id());
    drop(flood);
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(s.get("/api/info").0, 200);
    let after = rss_kib(s.child.id());
    eprintln!("new request during the flood: {worst:?} at worst; memory {start} → {during} → {after} KiB");
    assert!(
        worst <= Duration::from_millis(100),
        "a new request took {worst:?} during the flood"
    );
    assert!(
        (after as f64) <= start as f64 * 1.2,
        "memory {start} KiB before the flood, {after} KiB after it"
    );
}

/// A clip longer than a preset allows: refused as it is, and exported
/// played faster (or cut) when the page asks for it, as `--fit-duration`.
#[test]
fn a_clip_too_long_for_a_preset_exports_faster_or_cut_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let tl = dir.path().join("long.toml");
    std::fs::write(
        &tl,
        format!(
            "face = {:?}\nlandmarks = {:?}\nfps = 25\nduration = 3.1\nloop = true\n\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 1.5\nexpression = \"smile\"\n\
             [[keys]]\nat = 3.0\nexpression = \"neutral\"\n",
            sample("sample.png"),
            sample("sample.json")
        ),
    )
    .unwrap();
    let s = StudioProcess::start(&["--timeline", tl.to_str().unwrap()]);
    let export = |request: &str| export(&s, request);
    let plain = export(r#"{"preset":"signal"}"#);
    let said = plain.to_string();
    assert!(said.contains("3.10 s") && said.contains("allows 3"), "{said}");
    for (how, note) in [("speed", "as fast"), ("cut", "cut at")] {
        let st = export(&format!(r#"{{"preset":"signal","fit_duration":"{how}"}}"#));
        assert!(st["error"].is_null(), "{how}: {st}");
        assert!(st["line"].as_str().unwrap().contains(note), "{how}: {st}");
        let (code, png, _) = s.get("/api/export/file");
        assert_eq!(code, 200);
        let (frames, _, _) = decode_apng(&png);
        let end = frames.last().unwrap().1;
        assert!((end - 3000).abs() <= 40, "{how}: plays {end} ms");
    }
    let bad = export(r#"{"preset":"signal","fit_duration":"stretch"}"#);
    assert!(bad.to_string().contains("speed"), "{bad}");
}
