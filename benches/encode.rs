//! Encoder benchmarks (divan): the 75-frame 512² clip of the sample face
//! `mien bench` times (neutral → laugh → surprise → neutral), pushed in
//! windows of 25 as a render pushes them, on all cores: GIF with its
//! palette built beforehand (mapping, dither and LZW: what runs beside the
//! warp) and APNG. Each sample is one whole clip; the frames' copies are
//! made outside the timing. Run with `cargo bench --bench encode`.

use mien::encode::FrameSink;

fn main() {
    divan::main();
}

const FRAMES: usize = 75;

fn encode(bencher: divan::Bencher, ext: &str) {
    let frames = mien::bench::clip_frames(FRAMES).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(format!("clip.{ext}"));
    let (palette, alpha) = mien::bench::gif_palette(&frames);
    let info = mien::bench::clip_info(&frames, None);
    bencher
        .counter(divan::counter::ItemsCount::new(FRAMES))
        .with_inputs(|| frames.clone())
        .bench_local_values(|copies| {
            let mut sink: Box<dyn FrameSink> = if ext == "gif" {
                Box::new(mien::encode::gif::GifSink::create(&file, &info, palette.clone(), alpha).unwrap())
            } else {
                Box::new(mien::encode::apng::ApngSink::create(&file, &info).unwrap())
            };
            let mut copies = copies.into_iter();
            loop {
                let window: Vec<_> = copies.by_ref().take(mien::bench::WINDOW).collect();
                if window.is_empty() {
                    break;
                }
                sink.push(window).unwrap();
                drop(sink.spent());
            }
            sink.finish().unwrap().bytes
        });
}

/// GIF: mapping to the clip's palette with dither, and LZW (the palette
/// is built before the timing).
#[divan::bench(sample_count = 30)]
fn gif_clip(bencher: divan::Bencher) {
    encode(bencher, "gif");
}

/// APNG: each frame's changed rectangle, filtered and deflated.
#[divan::bench(sample_count = 10)]
fn apng_clip(bencher: divan::Bencher) {
    encode(bencher, "png");
}
