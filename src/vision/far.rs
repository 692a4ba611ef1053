//! People too far for the frontal cascade's smallest window: found by their upper body,
//! then their face looked for, upscaled, at the top of it.
//!
//! At 1280x720 and 80 degrees a face is 36 px at about 4.7 m and 16 px at 10 m, under
//! the frontal cascade's 24 px window. A head and shoulders are about 4.5 face heights
//! tall, so OpenCV's upper-body cascade still finds the person at 10 m on a half-size
//! frame. Each upper body found is then searched for a face at its top, in a window
//! scaled so that the face it should hold is 40 px. A face counts only where both
//! cascades agree; the eye check is not used, since an eye of a 16 px face is a few
//! pixels and cannot be confirmed.

use super::cascade;
use super::mat::roi_in;
use super::VisionError;
use crate::compose::Rect;
use opencv::core::{Mat, Rect as CvRect, Size, Vector};
use opencv::imgproc;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use std::path::Path;

/// OpenCV's upper-body cascade, as `opencv-data` ships it.
pub(crate) const UPPER_BODY: &str = "haarcascade_upperbody.xml";

// The tuned constants of this cascade pass (alike in form to `verify`'s, each its own).
/// The upper-body pass runs on the frame scaled by this.
const BODY_SCALE: f64 = 0.5;
/// An upper body is about this many face heights tall (measured on the renders).
const BODY_FACES: f64 = 4.4;
/// The face is looked for at this height, px, after upscaling.
const FACE_PX: f64 = 40.0;
/// Neighbours the face inside an upper body needs (the body is the first look).
const FACE_NEIGHBOURS: i32 = 2;

/// The upper-body cascade and a frontal cascade of its own.
pub(crate) struct FarFinder {
    body: CascadeClassifier,
    face: CascadeClassifier,
}

fn detect(
    c: &mut CascadeClassifier,
    img: &Mat,
    neighbours: i32,
    min: Size,
    max: Size,
) -> Result<Vec<CvRect>, VisionError> {
    let mut found = Vector::<CvRect>::new();
    c.detect_multi_scale(img, &mut found, 1.1, neighbours, 0, min, max)?;
    Ok(found.to_vec())
}

impl FarFinder {
    /// Loads the upper-body cascade from `folder` and the frontal cascade at `frontal`.
    pub fn new(folder: &Path, frontal: &Path) -> Result<FarFinder, VisionError> {
        Ok(FarFinder {
            body: cascade::load(&folder.join(UPPER_BODY))?,
            face: cascade::load(frontal)?,
        })
    }

    /// Faces of people whose face would be under `near_px` tall (full resolution), in
    /// a full-resolution grey frame.
    pub fn find(&mut self, gray: &Mat, near_px: f64) -> Result<Vec<Rect>, VisionError> {
        let mut small = Mat::default();
        imgproc::resize(
            gray,
            &mut small,
            Size::default(),
            BODY_SCALE,
            BODY_SCALE,
            imgproc::INTER_AREA,
        )?;
        let max_h = (BODY_FACES * near_px * BODY_SCALE * 1.3).round() as i32;
        let bodies = detect(
            &mut self.body,
            &small,
            3,
            Size::new(22, 18),
            Size::new(max_h * 22 / 18, max_h),
        )?;
        let mut faces = Vec::new();
        for b in bodies {
            let body = Rect::new(
                b.x as f64 / BODY_SCALE,
                b.y as f64 / BODY_SCALE,
                b.width as f64 / BODY_SCALE,
                b.height as f64 / BODY_SCALE,
            );
            if let Some(f) = self.face_in(gray, body)? {
                faces.push(f);
            }
        }
        Ok(faces)
    }

    /// The face at the top of an upper body, if the frontal cascade finds one there.
    fn face_in(&mut self, gray: &Mat, body: Rect) -> Result<Option<Rect>, VisionError> {
        let expect = body.h / BODY_FACES;
        let win = Rect::new(body.x + 0.15 * body.w, body.y, 0.7 * body.w, 0.8 * body.h);
        let Some(roi) = roi_in(gray, win) else {
            return Ok(None);
        };
        let s = FACE_PX / expect.max(1.0);
        let mut img = Mat::default();
        let how = if s > 1.0 {
            imgproc::INTER_LINEAR
        } else {
            imgproc::INTER_AREA
        };
        imgproc::resize(&Mat::roi(gray, roi)?, &mut img, Size::default(), s, s, how)?;
        let (lo, hi) = ((0.6 * FACE_PX) as i32, (1.6 * FACE_PX) as i32);
        let found = detect(
            &mut self.face,
            &img,
            FACE_NEIGHBOURS,
            Size::new(lo.max(24), lo.max(24)),
            Size::new(hi, hi),
        )?;
        let centre = (body.x + body.w / 2.0, body.y + 0.42 * body.h);
        Ok(found
            .into_iter()
            .map(|r| {
                Rect::new(
                    r.x as f64 / s + roi.x as f64,
                    r.y as f64 / s + roi.y as f64,
                    r.width as f64 / s,
                    r.height as f64 / s,
                )
            })
            .min_by(|a, b| {
                let d = |f: &Rect| (f.center().x - centre.0).hypot(f.center().y - centre.1);
                d(a).total_cmp(&d(b))
            }))
    }
}
