//! `mien bench`: how fast a frame of the built-in sample face is posed,
//! warped and painted, on one thread and on all cores (best of three runs
//! per expression). The criterion benchmarks are `benches/warp.rs`.

use std::path::Path;
use std::time::Instant;

use crate::error::{Error, Place, Result};
use crate::motion::profile::Profiles;
use crate::{Subject, sample};

/// The expressions timed: an open mouth, a dropped jaw, a wide smile, a
/// frown with a sneer.
pub const EXPRESSIONS: [&str; 5] = ["happiness", "surprise", "laugh", "angry", "kiss"];

/// One thread count's figures: seconds per frame per expression.
#[derive(Debug, Clone)]
pub struct Run {
    pub threads: usize,
    pub seconds: Vec<(&'static str, f64)>,
}

impl Run {
    /// Mean seconds per frame over the expressions.
    pub fn mean(&self) -> f64 {
        self.seconds.iter().map(|(_, s)| s).sum::<f64>() / self.seconds.len() as f64
    }
}

/// Times `frames` frames per figure, calling `report` as each thread
/// count finishes. Stops with [`Error::Cancelled`] on a signal.
pub fn warp(frames: usize, mut report: impl FnMut(&Run)) -> Result<Vec<Run>> {
    let frames = frames.max(1);
    let profiles = Profiles::builtin()?;
    let subject = Subject::new(
        sample::draw(),
        sample::landmarks(),
        Path::new("<sample>"),
        Path::new("<sample>"),
    )?;
    let mut poses = Vec::new();
    for n in EXPRESSIONS {
        let p = profiles.expression(n, Place::new("bench", ""))?;
        poses.push(subject.pose(&profiles.rig, &p.faps));
    }
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut runs = Vec::new();
    for threads in if cores > 1 { vec![1, cores] } else { vec![1] } {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::io("bench", "cannot start the worker threads", std::io::Error::other(e)))?;
        let mut run = Run {
            threads,
            seconds: Vec::new(),
        };
        for (name, pose) in EXPRESSIONS.iter().zip(&poses) {
            let best = (0..3)
                .map(|_| {
                    pool.install(|| {
                        subject.render_pose(pose, &mut out);
                        let t = Instant::now();
                        for _ in 0..frames {
                            crate::cancel::check()?;
                            subject.render_pose(pose, &mut out);
                        }
                        Ok::<_, Error>(t.elapsed().as_secs_f64() / frames as f64)
                    })
                })
                .try_fold(f64::INFINITY, |best, t| t.map(|t| best.min(t)))?;
            run.seconds.push((name, best));
        }
        report(&run);
        runs.push(run);
    }
    Ok(runs)
}

/// Times the landmark finder on the sample face (detection, meshing and
/// refinement; the models loaded first): best of `runs`, in seconds, and
/// the seconds the first call took with loading the models.
pub fn finder(runs: usize) -> Result<(f64, f64)> {
    let img = sample::draw();
    let t = Instant::now();
    crate::face::finder::find_faces(&img)?;
    let first = t.elapsed().as_secs_f64();
    let mut best = f64::INFINITY;
    for _ in 0..runs.max(1) {
        crate::cancel::check()?;
        let t = Instant::now();
        crate::face::finder::find_faces(&img)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, first))
}
