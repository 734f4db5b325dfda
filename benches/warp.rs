//! Warp benchmarks (divan): one 512×512 frame of the sample face, posed with
//! an open-mouth expression, on one thread and on all cores; the warp alone
//! with each span kernel; the mouth interior on its own; and a whole-frame
//! copy, the floor. Run with `cargo bench`.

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

/// The warp alone, one thread, with each span kernel this CPU runs
/// (`portable`, and `AVX2` where the CPU has it; the same bytes).
#[divan::bench(args = ["portable", "AVX2"])]
fn warp_only_1_thread(bencher: divan::Bencher, kernel: &str) {
    use mien::picture::warp::{Kernel, warp_with};
    let kernel = if kernel == "AVX2" {
        Kernel::Avx2
    } else {
        Kernel::Portable
    };
    if !kernel.available() {
        return;
    }
    let (subject, pose, _) = setup();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    bencher.bench_local(|| {
        pool.install(|| warp_with(kernel, subject.source(), subject.mesh(), pose.vertices(), &mut out))
    });
}

/// The floor, in the same run: copying a whole 512² RGBA frame.
#[divan::bench]
fn copy_whole_frame(bencher: divan::Bencher) {
    let (subject, _, _) = setup();
    let src = subject.image().clone();
    let mut out = image::RgbaImage::new(src.width(), src.height());
    bencher.bench_local(|| out.copy_from_slice(divan::black_box(&src)));
}

/// The mouth interior alone.
#[divan::bench]
fn mouth_only(bencher: divan::Bencher) {
    let (subject, pose, _) = setup();
    time_mouth(bencher, &subject, &pose);
}

/// Times painting `pose`'s mouth interior over the whole frame.
fn time_mouth(bencher: divan::Bencher, subject: &Subject, pose: &Pose) {
    let mut out = subject.image().clone();
    let whole = mien::picture::Bounds::whole(out.width(), out.height());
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
            whole,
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

/// The mouth interior alone on a photo (the astronaut, 512×512, laughing):
/// its teeth kept from the picture and its grain, which the drawn sample
/// face has neither of.
#[divan::bench]
fn mouth_only_photo(bencher: divan::Bencher) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let subject = Subject::load(
        &root.join("tests/photos/astronaut.jpg"),
        &root.join("tests/photos/astronaut.pts"),
    )
    .unwrap();
    let profiles = Profiles::builtin().unwrap();
    let faps = profiles.expressions.iter().find(|p| p.name == "laugh").unwrap().faps;
    let pose = subject.pose(&profiles.rig, &faps);
    time_mouth(bencher, &subject, &pose);
}
