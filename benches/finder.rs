//! Landmark finder benchmarks (divan): every face (40 views, as
//! `mien landmarks` runs it) and the largest face (as few views as it
//! takes, as `--landmarks auto` runs it), detection, meshing and refinement
//! of one picture end to end.
//! Run with `cargo bench --bench finder`; dlib's time on the same photos
//! comes from `tools/finder-peer.py` (BENCHMARKS.md).

use std::path::Path;

fn main() {
    divan::main();
}

fn picture(name: &str) -> image::RgbaImage {
    match name {
        "sample" => mien::sample::draw(),
        photo => {
            mien::load_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/photos/{photo}.jpg"))).unwrap()
        }
    }
}

#[divan::bench(args = ["sample", "astronaut", "grace_hopper"], sample_count = 10)]
fn find_faces(bencher: divan::Bencher, name: &str) {
    let img = picture(name);
    // The models load once per process (as in mien); not part of the figure.
    mien::face::finder::find_faces(&img).unwrap();
    bencher.bench_local(|| mien::face::finder::find_faces(&img).unwrap());
}

#[divan::bench(args = ["sample", "astronaut", "grace_hopper"], sample_count = 10)]
fn find_largest_face(bencher: divan::Bencher, name: &str) {
    let img = picture(name);
    mien::face::finder::find_largest_face(&img).unwrap();
    bencher.bench_local(|| mien::face::finder::find_largest_face(&img).unwrap());
}
