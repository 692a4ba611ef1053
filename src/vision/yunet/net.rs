//! The YuNet network (OpenCV Zoo's `face_detection_yunet_2023mar.onnx`) on OpenCV DNN,
//! and the decoder of its outputs.
//!
//! OpenCV 4.6's `FaceDetectorYN` cannot load the 2023 model, so the network is read with
//! `readNetFromONNX` and its outputs decoded here. For each stride s of 8, 16 and 32 the
//! network gives, per cell (row r, column c) of the input divided by s:
//! - `cls_s` and `obj_s`, one value each: the face score is sqrt(cls x obj), each first
//!   clamped to [0, 1];
//! - `bbox_s`, four values: the centre ((c + dx) s, (r + dy) s) and the size
//!   (exp(dw) s, exp(dh) s);
//! - `kps_s`, ten values: five landmarks ((c + lx) s, (r + ly) s): the right eye, the
//!   left eye, the nose tip, the right and the left corner of the mouth (the person's
//!   right and left: the right eye is on the image's left).
//!
//! The input is the BGR image as it is (no mean, no scaling), padded to a multiple of 32
//! on each side. Candidates over the score threshold are thinned by non-maximum
//! suppression.

use crate::compose::{Point, Rect};
use crate::vision::VisionError;
use opencv::core::{Mat, Scalar, Size, Vector, BORDER_CONSTANT, CV_32F};
use opencv::dnn::{self, Net};
use opencv::prelude::*;
use std::path::Path;

/// The strides of the three heads.
const STRIDES: [i32; 3] = [8, 16, 32];

/// The outputs read, per stride, in the order `forward` is asked for them.
const HEADS: [&str; 4] = ["cls", "obj", "bbox", "kps"];

/// One face the network found, in the pixels of the image it was given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Detection {
    /// The face box.
    pub rect: Rect,
    /// sqrt(cls x obj), 0 to 1.
    pub score: f64,
    /// Right eye, left eye, nose tip, right and left mouth corner.
    pub landmarks: [Point; 5],
}

impl Detection {
    /// Whether its landmarks sit as a face's do: the eyes between a quarter and two
    /// thirds of the way down the box, the nose below them and the mouth below the nose.
    /// The network's false faces (a tuft of hair, a fold of cloth) mostly fail this: on
    /// the labelled clips their eyes sat in the top seventh of the box.
    pub fn plausible(&self) -> bool {
        let [re, le, nose, rm, lm] = self.landmarks;
        let r = self.rect;
        let eyes = (re.y + le.y) / 2.0;
        let mouth = (rm.y + lm.y) / 2.0;
        r.h > 0.0
            && (r.y + 0.25 * r.h..=r.y + 0.67 * r.h).contains(&eyes)
            && nose.y > eyes
            && mouth > nose.y
    }
}

/// The loaded network.
pub(crate) struct YunetNet {
    net: Net,
    names: Vector<String>,
    /// Forward passes so far.
    pub passes: u64,
}

fn why_invalid(path: &Path, why: impl Into<String>) -> VisionError {
    VisionError::ModelInvalid {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

impl YunetNet {
    /// Loads the model at `path`; an error names the file and the fix when it is missing,
    /// is not ONNX, or lacks YuNet's outputs.
    pub fn load(path: &Path) -> Result<YunetNet, VisionError> {
        if !path.is_file() {
            return Err(VisionError::ModelMissing {
                path: path.to_path_buf(),
            });
        }
        let text = path
            .to_str()
            .ok_or_else(|| why_invalid(path, "the path is not UTF-8"))?;
        let net = dnn::read_net_from_onnx(text)
            .map_err(|e| why_invalid(path, format!("OpenCV cannot read it as ONNX ({e})")))?;
        if net.empty().unwrap_or(true) {
            return Err(why_invalid(path, "OpenCV read an empty network from it"));
        }
        let outputs: Vec<String> = net
            .get_unconnected_out_layers_names()
            .map_err(|e| why_invalid(path, e.to_string()))?
            .to_vec();
        let mut names = Vector::<String>::new();
        for head in HEADS {
            for s in STRIDES {
                let name = format!("{head}_{s}");
                if !outputs.contains(&name) {
                    return Err(why_invalid(
                        path,
                        format!(
                            "it has no output `{name}` (its outputs: {}), so it is not YuNet",
                            outputs.join(", ")
                        ),
                    ));
                }
                names.push(&name);
            }
        }
        Ok(YunetNet {
            net,
            names,
            passes: 0,
        })
    }

    /// The faces in `bgr` (8-bit, 3 channels) scoring at least `min_score`, after
    /// non-maximum suppression at IoU `nms_iou`, in `bgr`'s pixels. The image is padded
    /// to `input` (at least its own size, rounded up to a multiple of 32): a network
    /// given one input size after another reallocates its layers each time, which costs
    /// more than the pass, so each caller keeps to one size.
    pub fn detect(
        &mut self,
        bgr: &Mat,
        input: (i32, i32),
        min_score: f64,
        nms_iou: f64,
    ) -> Result<Vec<Detection>, VisionError> {
        let (w, h) = (bgr.cols(), bgr.rows());
        if w < 1 || h < 1 {
            return Ok(Vec::new());
        }
        let (pw, ph) = (pad32(w.max(input.0)), pad32(h.max(input.1)));
        let mut padded = Mat::default();
        opencv::core::copy_make_border(
            bgr,
            &mut padded,
            0,
            ph - h,
            0,
            pw - w,
            BORDER_CONSTANT,
            Scalar::all(0.0),
        )?;
        let blob = dnn::blob_from_image(
            &padded,
            1.0,
            Size::new(pw, ph),
            Scalar::all(0.0),
            false,
            false,
            CV_32F,
        )?;
        self.net.set_input(&blob, "", 1.0, Scalar::all(0.0))?;
        let mut outs = Vector::<Mat>::new();
        self.net.forward(&mut outs, &self.names)?;
        self.passes += 1;
        let n = STRIDES.len();
        let mut found = Vec::new();
        for (i, &s) in STRIDES.iter().enumerate() {
            let heads = [0, 1, 2, 3].map(|k| outs.get(k * n + i));
            let [cls, obj, bbox, kps] = heads;
            decode(
                &cls?,
                &obj?,
                &bbox?,
                &kps?,
                s,
                pw / s,
                min_score,
                &mut found,
            )?;
        }
        Ok(suppress(found, nms_iou))
    }
}

/// `v` rounded up to a multiple of 32.
fn pad32(v: i32) -> i32 {
    (v + 31) / 32 * 32
}

/// The values of one output, whatever its shape (1 x N x K or N x K).
fn values(m: &Mat) -> Result<&[f32], VisionError> {
    Ok(m.data_typed::<f32>()?)
}

#[allow(clippy::too_many_arguments)]
fn decode(
    cls: &Mat,
    obj: &Mat,
    bbox: &Mat,
    kps: &Mat,
    stride: i32,
    cols: i32,
    min_score: f64,
    out: &mut Vec<Detection>,
) -> Result<(), VisionError> {
    let (cls, obj, bbox, kps) = (values(cls)?, values(obj)?, values(bbox)?, values(kps)?);
    let cells = cls
        .len()
        .min(obj.len())
        .min(bbox.len() / 4)
        .min(kps.len() / 10);
    let s = stride as f64;
    for idx in 0..cells {
        let score = (cls[idx].clamp(0.0, 1.0) as f64 * obj[idx].clamp(0.0, 1.0) as f64).sqrt();
        if score < min_score {
            continue;
        }
        let (r, c) = ((idx as i32 / cols) as f64, (idx as i32 % cols) as f64);
        let b = &bbox[idx * 4..idx * 4 + 4];
        let cx = (c + b[0] as f64) * s;
        let cy = (r + b[1] as f64) * s;
        let bw = (b[2] as f64).exp() * s;
        let bh = (b[3] as f64).exp() * s;
        let k = &kps[idx * 10..idx * 10 + 10];
        let landmarks = [0, 1, 2, 3, 4]
            .map(|j| Point::new((c + k[2 * j] as f64) * s, (r + k[2 * j + 1] as f64) * s));
        out.push(Detection {
            rect: Rect::new(cx - bw / 2.0, cy - bh / 2.0, bw, bh),
            score,
            landmarks,
        });
    }
    Ok(())
}

/// Greedy non-maximum suppression: the best first, and none overlapping a kept one by
/// more than `iou`, or lying mostly (60 %) inside it or around it (a part of a face seen
/// by one pass, the whole by another).
pub(crate) fn suppress(mut found: Vec<Detection>, iou: f64) -> Vec<Detection> {
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<Detection> = Vec::with_capacity(found.len().min(16));
    for d in found {
        if kept
            .iter()
            .all(|k| k.rect.iou(&d.rect) <= iou && share_of_smaller(&k.rect, &d.rect) <= 0.6)
        {
            kept.push(d);
        }
    }
    kept
}

/// The share of the smaller box that lies inside the other.
fn share_of_smaller(a: &Rect, b: &Rect) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    let small = a.area().min(b.area());
    if w <= 0.0 || h <= 0.0 || small <= 0.0 {
        0.0
    } else {
        w * h / small
    }
}
