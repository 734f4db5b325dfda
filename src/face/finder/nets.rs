//! The two embedded networks (models/, converted by
//! tools/mediapipe-to-onnx.py) and how they are run: each run on one
//! thread, so a result never depends on how many cores the machine has.

use std::sync::{Arc, OnceLock};

use rten::{Model, RunOptions, ThreadPool};
use rten_tensor::NdTensor;
use rten_tensor::prelude::*;

use crate::error::{Error, Result};

/// MediaPipe's short-range face detector: a 128×128 RGB input in [-1, 1].
static DETECTOR_ONNX: &[u8] = include_bytes!("../../../models/face_detection_short_range.onnx");
/// MediaPipe's face mesh: a 192×192 RGB input in [0, 1], 468 points out.
static MESH_ONNX: &[u8] = include_bytes!("../../../models/face_landmark.onnx");

pub const DETECTOR_SIDE: usize = 128;
pub const MESH_SIDE: usize = 192;
pub const MESH_POINTS: usize = 468;

struct Nets {
    detector: Model,
    mesh: Model,
}

thread_local! {
    /// A one-thread pool for the networks on each of mien's threads: a run
    /// never splits across threads, so its result cannot depend on how
    /// many there are, and views can run side by side.
    static POOL: Arc<ThreadPool> = Arc::new(ThreadPool::with_num_threads(1));
}

/// Loads the networks (once a process).
pub fn load() -> Result<()> {
    nets().map(|_| ())
}

fn nets() -> Result<&'static Nets> {
    static NETS: OnceLock<std::result::Result<Nets, String>> = OnceLock::new();
    // Loaded on a thread of its own: a rayon worker that waited for rten's
    // pool inside this initialiser could steal a job that needs the models
    // too, and wait on itself.
    let loaded = NETS.get_or_init(|| {
        std::thread::scope(|s| s.spawn(load_nets).join()).unwrap_or_else(|_| Err("loading the models panicked".into()))
    });
    loaded.as_ref().map_err(|e| Error::Internal(e.clone()))
}

fn load_nets() -> std::result::Result<Nets, String> {
    {
        let load = |bytes: &'static [u8], what: &str| {
            rten::ModelOptions::with_all_ops()
                .prepack_weights(true)
                .load_static_slice(bytes)
                .map_err(|e| format!("the embedded {what} model does not load: {e}"))
        };
        Ok(Nets {
            detector: load(DETECTOR_ONNX, "face detector")?,
            mesh: load(MESH_ONNX, "face mesh")?,
        })
    }
}

/// Runs a network on one planar RGB image (channels first) and returns its
/// outputs, flattened, in the model's output order.
fn run(model: &Model, side: usize, planes: Vec<f32>) -> Result<Vec<Vec<f32>>> {
    debug_assert_eq!(planes.len(), 3 * side * side);
    let input = NdTensor::from_data([1, 3, side, side], planes);
    let opts = RunOptions::default().with_thread_pool(Some(POOL.with(Arc::clone)));
    let Some(&input_id) = model.input_ids().first() else {
        return Err(Error::Internal("the embedded model has no input".into()));
    };
    let outputs = model
        .run(vec![(input_id, input.into())], model.output_ids(), Some(opts))
        .map_err(|e| Error::Internal(format!("the face finder's network failed: {e}")))?;
    outputs
        .into_iter()
        .map(|v| {
            let t: rten_tensor::Tensor<f32> = v
                .try_into()
                .map_err(|_| Error::Internal("the face finder's network gave a non-float output".into()))?;
            Ok(t.to_vec())
        })
        .collect()
}

/// Raw detector outputs for one 128×128 view: 896 × 16 box and keypoint
/// regressors, and 896 score logits.
pub fn detect(planes: Vec<f32>) -> Result<(Vec<f32>, Vec<f32>)> {
    let n = nets()?;
    let mut out = run(&n.detector, DETECTOR_SIDE, planes)?.into_iter();
    match (out.next(), out.next()) {
        (Some(boxes), Some(scores)) if boxes.len() == 896 * 16 && scores.len() == 896 => Ok((boxes, scores)),
        _ => Err(Error::Internal(
            "the face detector gave outputs of the wrong size".into(),
        )),
    }
}

/// Raw mesh outputs for one 192×192 crop: 468 × (x, y, z) in crop pixels and
/// the face-presence logit.
pub fn mesh(planes: Vec<f32>) -> Result<(Vec<f32>, f32)> {
    let n = nets()?;
    let mut out = run(&n.mesh, MESH_SIDE, planes)?.into_iter();
    match (out.next(), out.next()) {
        (Some(points), Some(flag)) if points.len() == MESH_POINTS * 3 && flag.len() == 1 => Ok((points, flag[0])),
        _ => Err(Error::Internal("the face mesh gave outputs of the wrong size".into())),
    }
}
