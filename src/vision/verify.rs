//! The second look that a candidate face must pass before it counts: an eye inside it,
//! and skin at its middle.
//!
//! The frontal cascade alone fires on collars, chandeliers, jersey badges, leaves and
//! chessboards in real photos (docs/vision.md has the measurement). A real face has
//! eyes, so the band of the box where the eyes sit (from 10% to 60% of its height) is
//! scaled to a fixed height and searched with OpenCV's eye cascade and its
//! eyes-behind-glasses variant; one eye from either is enough. In colour, the middle of
//! the box (its central half each way) must also be mostly skin-toned, in YCrCb; a grey
//! patch (a black-and-white photo, an infrared camera) has no colour to test, and needs
//! a surer eye instead (twice the cascade's neighbours). Measured on the
//! real-photo set and on the simulator's renders, the two together kept every true
//! frontal face and removed every false one.

use super::cascade;
use super::mat::roi_in;
use super::VisionError;
use crate::compose::Rect;
use opencv::core::{self, Mat, Rect as CvRect, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use std::path::Path;

/// OpenCV's eye cascade, as `opencv-data` ships it.
pub(crate) const EYE: &str = "haarcascade_eye.xml";
/// OpenCV's cascade for eyes behind glasses.
pub(crate) const EYE_GLASSES: &str = "haarcascade_eye_tree_eyeglasses.xml";

/// The eye band is scaled to this height before the eye cascades look at it.
const BAND_PX: f64 = 90.0;
/// The share of skin-toned pixels the middle of a colour face needs.
pub(crate) const SKIN_SHARE: f64 = 0.4;
/// Channel differences under this (0-255) make a patch grey, with no colour to test.
const GREY_SPREAD: f64 = 8.0;
/// The eye cascades' pyramid step and neighbour count (the measured plateau).
const STEP: f64 = 1.05;
const NEIGHBOURS: i32 = 4;
/// The neighbours an eye needs in a grey patch, where skin cannot be tested.
const GREY_NEIGHBOURS: i32 = 8;
/// The smallest eye looked for in the scaled band.
const MIN_EYE_PX: i32 = 12;

/// Both eye cascades.
pub(crate) struct EyeCheck {
    eye: CascadeClassifier,
    glasses: CascadeClassifier,
}

impl EyeCheck {
    /// Loads the eye cascades from `folder` (where the face cascade is).
    pub fn new(folder: &Path) -> Result<EyeCheck, VisionError> {
        Ok(EyeCheck {
            eye: cascade::load(&folder.join(EYE))?,
            glasses: cascade::load(&folder.join(EYE_GLASSES))?,
        })
    }

    /// True when `face` passes: in colour an eye and skin; in grey a surer eye.
    pub fn confirms(&mut self, bgr: &Mat, gray: &Mat, face: Rect) -> Result<bool, VisionError> {
        Ok(match skin_share(bgr, face)? {
            Some(share) => share >= SKIN_SHARE && self.has_eye(gray, face, NEIGHBOURS)?,
            None => self.has_eye(gray, face, GREY_NEIGHBOURS)?,
        })
    }

    /// True when an eye is found in the eye band of `face` (full-resolution grey frame),
    /// with `neighbours` agreeing detections.
    pub fn has_eye(
        &mut self,
        gray: &Mat,
        face: Rect,
        neighbours: i32,
    ) -> Result<bool, VisionError> {
        let band = Rect::new(face.x, face.y + 0.1 * face.h, face.w, 0.5 * face.h);
        let Some(roi) = roi_in(gray, band) else {
            return Ok(false);
        };
        let view = Mat::roi(gray, roi)?;
        let s = BAND_PX / roi.height as f64;
        let mut img = Mat::default();
        let how = if s < 1.0 {
            imgproc::INTER_AREA
        } else {
            imgproc::INTER_LINEAR
        };
        imgproc::resize(&view, &mut img, Size::default(), s, s, how)?;
        for c in [&mut self.eye, &mut self.glasses] {
            let mut found = Vector::<CvRect>::new();
            c.detect_multi_scale(
                &img,
                &mut found,
                STEP,
                neighbours,
                0,
                Size::new(MIN_EYE_PX, MIN_EYE_PX),
                Size::default(),
            )?;
            if !found.is_empty() {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// The central half of `face` (each way) as a pixel rectangle inside the frame.
fn middle(frame: &Mat, face: Rect) -> Option<CvRect> {
    let m = Rect::new(
        face.x + face.w / 4.0,
        face.y + face.h / 4.0,
        face.w / 2.0,
        face.h / 2.0,
    )
    .clip(frame.cols() as f64, frame.rows() as f64)?;
    let r = CvRect::new(m.x as i32, m.y as i32, m.w as i32, m.h as i32);
    (r.width > 0 && r.height > 0).then_some(r)
}

/// The share of skin-toned pixels in the middle of `face` in the BGR frame; `None` when
/// that patch is grey (or outside the frame), with no colour to judge.
pub(crate) fn skin_share(bgr: &Mat, face: Rect) -> Result<Option<f64>, VisionError> {
    let Some(roi) = middle(bgr, face) else {
        return Ok(None);
    };
    let patch = Mat::roi(bgr, roi)?.try_clone()?;
    if is_grey(&patch)? {
        return Ok(None);
    }
    let mut ycc = Mat::default();
    opencv::imgproc::cvt_color_def(&patch, &mut ycc, opencv::imgproc::COLOR_BGR2YCrCb)?;
    let mut mask = Mat::default();
    core::in_range(
        &ycc,
        &Scalar::new(0.0, 133.0, 77.0, 0.0),
        &Scalar::new(255.0, 173.0, 127.0, 0.0),
        &mut mask,
    )?;
    Ok(Some(
        core::count_non_zero(&mask)? as f64 / (roi.width * roi.height) as f64,
    ))
}

/// No pixel's channels differ by `GREY_SPREAD` or more.
fn is_grey(patch: &Mat) -> Result<bool, VisionError> {
    let mut planes = Vector::<Mat>::new();
    core::split(patch, &mut planes)?;
    if planes.len() < 3 {
        return Ok(true);
    }
    for (a, b) in [(0, 1), (1, 2)] {
        let mut diff = Mat::default();
        core::absdiff(&planes.get(a)?, &planes.get(b)?, &mut diff)?;
        let mut max = 0.0;
        core::min_max_loc(&diff, None, Some(&mut max), None, None, &core::no_array())?;
        if max >= GREY_SPREAD {
            return Ok(false);
        }
    }
    Ok(true)
}
