//! Warp benchmarks (divan): one 512×512 frame of the sample face, posed with
//! an open-mouth expression, on one thread and on all cores; and the mouth
//! interior on its own. Run with `cargo bench`.

use std::path::Path;

use mien::motion::profile::Profiles;
use mien::{Pose, Subject, sample};

fn main() {
    divan::main();
}

fn setup() -> (Subject, Pose, Profiles) {
    let profiles = Profiles::builtin().unwrap();
    let subject = Subject::new(
        sample::draw(),
        sample::landmarks(),
        Path::new("sample"),
        Path::new("sample"),
    )
    .unwrap();
    let faps = profiles
        .expressions
        .iter()
        .find(|p| p.name == "happiness")
        .unwrap()
        .faps;
    let pose = subject.pose(&profiles.rig, &faps);
    (subject, pose, profiles)
}

fn frame_on(threads: usize, bencher: divan::Bencher) {
    let (subject, pose, _) = setup();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    bencher.bench_local(|| pool.install(|| subject.render_pose(&pose, &mut out)));
}

/// Warp plus mouth interior, one thread.
#[divan::bench]
fn frame_1_thread(bencher: divan::Bencher) {
    frame_on(1, bencher);
}

/// Warp plus mouth interior, all cores.
#[divan::bench]
fn frame_all_cores(bencher: divan::Bencher) {
    frame_on(std::thread::available_parallelism().map_or(1, |n| n.get()), bencher);
}

/// The warp alone, one thread.
#[divan::bench]
fn warp_only_1_thread(bencher: divan::Bencher) {
    let (subject, pose, _) = setup();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    bencher.bench_local(|| {
        pool.install(|| mien::picture::warp::warp(subject.source(), subject.mesh(), pose.vertices(), &mut out))
    });
}

/// The mouth interior alone.
#[divan::bench]
fn mouth_only(bencher: divan::Bencher) {
    let (subject, pose, _) = setup();
    let mut out = subject.image().clone();
    bencher.bench_local(|| {
        mien::picture::mouth::paint(
            subject.face(),
            subject.mesh(),
            subject.source(),
            subject.palette(),
            subject.teeth(),
            pose.points(),
            pose.vertices(),
            &mut out,
        )
    });
}

/// Posing (rig + fold guard), no pixels.
#[divan::bench]
fn pose_only(bencher: divan::Bencher) {
    let (subject, _, profiles) = setup();
    let faps = profiles
        .expressions
        .iter()
        .find(|p| p.name == "happiness")
        .unwrap()
        .faps;
    bencher.bench_local(|| subject.pose(&profiles.rig, &faps));
}
