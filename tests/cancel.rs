//! A stop asked for by a signal is reported as a stop only where it is the
//! cause: an unrelated error after the signal keeps its own message, and the
//! writers refuse to move anything into place. (Its own test binary: the
//! stop is process-wide.)

use std::path::Path;

use mien::Error;

#[test]
fn after_a_signal_only_the_stop_is_reported_as_one() {
    mien::cancel::install().unwrap();
    let sent = std::process::Command::new("kill")
        .args(["-TERM", &std::process::id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let t = std::time::Instant::now();
    while mien::cancel::requested().is_none() {
        assert!(t.elapsed().as_secs() < 10, "the signal never arrived");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // Unrelated errors keep their cause.
    let e = mien::Subject::load(Path::new("/nonexistent/face.png"), Path::new("x.json")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    let profiles = mien::motion::profile::Profiles::builtin().unwrap();
    let e = mien::motion::timeline::parse("face = 1", Path::new("t.toml"), &profiles, &Default::default()).unwrap_err();
    assert!(matches!(e, Error::BadInput { .. }), "{e:?}");
    // Work that would write stops, and writes nothing.
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("kept.png");
    std::fs::write(&target, b"old").unwrap();
    let e = mien::encode::write::write_atomic(&target, b"new").unwrap_err();
    assert!(matches!(e, Error::Cancelled { signal: 15 }), "{e:?}");
    assert!(e.to_string().contains("SIGTERM"), "{e}");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tl = mien::motion::timeline::parse(
        &format!(
            "face = {:?}\nlandmarks = {:?}\nsize = 64\noutput = \"x.gif\"\n[[keys]]\nat = 0\nexpression = \"smile\"\n",
            root.join("faces/sample.png"),
            root.join("faces/sample.json")
        ),
        &dir.path().join("t.toml"),
        &profiles,
        &Default::default(),
    )
    .unwrap();
    let e = mien::render::render(&tl, &profiles, &mien::render::Silent).unwrap_err();
    assert!(matches!(e, Error::Cancelled { signal: 15 }), "{e:?}");
    assert_eq!(std::fs::read(&target).unwrap(), b"old");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("kept.png")]);
}
