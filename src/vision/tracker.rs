//! Following one face between detections with CamShift (the paper's tracker).
//!
//! A track keeps the hue histogram of its face (saturated, not too dark pixels only) and
//! each frame runs CamShift on the histogram's back-projection in a window around the
//! last position, on the down-scaled HSV frame. CamShift moves the box's centre; the
//! size stays the detector's, since CamShift's own size wanders onto neck and hands,
//! and the blob's offset from the face (measured at each detection) is kept.

use super::VisionError;
use crate::compose::Rect;
use opencv::core::{self, Mat, Rect as CvRect, Scalar, TermCriteria, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use opencv::video;

/// One followed face.
pub(crate) struct Track {
    /// Stable identity while the track lives.
    pub id: u64,
    /// The face box, full-resolution pixels.
    pub face: Rect,
    /// Consecutive re-detections around the track that found nothing.
    pub missed: u32,
    /// How many detections have confirmed the face (the first included).
    pub confirmations: u32,
    /// Blob centre minus face centre at the last confirmation, full-resolution pixels.
    offset: (f64, f64),
    hist: Mat,
}

const HUE_BINS: i32 = 16;

fn window(face: Rect, scale: f64, grow: f64, w: i32, h: i32) -> Option<CvRect> {
    let r = Rect::new(
        (face.x - face.w * grow) * scale,
        (face.y - face.h * grow) * scale,
        face.w * (1.0 + 2.0 * grow) * scale,
        face.h * (1.0 + 2.0 * grow) * scale,
    )
    .clip(w as f64, h as f64)?;
    let cv = CvRect::new(
        r.x.floor() as i32,
        r.y.floor() as i32,
        (r.w.ceil() as i32).min(w - r.x.floor() as i32),
        (r.h.ceil() as i32).min(h - r.y.floor() as i32),
    );
    (cv.width >= 2 && cv.height >= 2).then_some(cv)
}

fn skin_mask(hsv: &impl core::ToInputArray) -> Result<Mat, VisionError> {
    let mut mask = Mat::default();
    core::in_range(
        hsv,
        &Scalar::new(0.0, 40.0, 40.0, 0.0),
        &Scalar::new(180.0, 255.0, 255.0, 0.0),
        &mut mask,
    )?;
    Ok(mask)
}

fn hue_histogram(hsv_small: &Mat, face: Rect, scale: f64) -> Result<Mat, VisionError> {
    let Some(roi) = window(face, scale, -0.15, hsv_small.cols(), hsv_small.rows()) else {
        return Ok(Mat::default());
    };
    let patch = Mat::roi(hsv_small, roi)?.try_clone()?;
    let mask = skin_mask(&patch)?;
    let mut hist = Mat::default();
    let images: Vector<Mat> = Vector::from_iter([patch]);
    imgproc::calc_hist(
        &images,
        &Vector::from_slice(&[0]),
        &mask,
        &mut hist,
        &Vector::from_slice(&[HUE_BINS]),
        &Vector::from_slice(&[0.0f32, 180.0]),
        false,
    )?;
    let mut norm = Mat::default();
    core::normalize(
        &hist,
        &mut norm,
        0.0,
        255.0,
        core::NORM_MINMAX,
        -1,
        &core::no_array(),
    )?;
    Ok(norm)
}

impl Track {
    /// Starts a track on a detected face; `hsv_small` is the frame in HSV scaled by `scale`.
    pub fn new(id: u64, face: Rect, hsv_small: &Mat, scale: f64) -> Result<Track, VisionError> {
        let mut t = Track {
            id,
            face,
            missed: 0,
            confirmations: 0,
            offset: (0.0, 0.0),
            hist: Mat::default(),
        };
        t.confirm(face, hsv_small, scale)?;
        Ok(t)
    }

    /// A detector saw the face at `face`: take its box, refresh the colours, and measure
    /// where the colour blob's centre sits relative to the face (hair and neck pull it
    /// off the face; following keeps that offset, so the box does not creep).
    pub fn confirm(&mut self, face: Rect, hsv_small: &Mat, scale: f64) -> Result<(), VisionError> {
        self.face = face;
        self.missed = 0;
        self.confirmations += 1;
        self.hist = hue_histogram(hsv_small, face, scale)?;
        let c = face.center();
        self.offset = match self.blob_center(hsv_small, scale)? {
            Some((bx, by)) => (bx - c.x, by - c.y),
            None => (0.0, 0.0),
        };
        Ok(())
    }

    /// One CamShift step on the new frame. Returns false when nothing of the face's
    /// colours is left near it (the caller should re-detect).
    pub fn follow(&mut self, hsv_small: &Mat, scale: f64) -> Result<bool, VisionError> {
        let Some((bx, by)) = self.blob_center(hsv_small, scale)? else {
            return Ok(false);
        };
        let (cx, cy) = (bx - self.offset.0, by - self.offset.1);
        self.face = Rect::new(
            cx - self.face.w / 2.0,
            cy - self.face.h / 2.0,
            self.face.w,
            self.face.h,
        );
        Ok(true)
    }

    /// CamShift from the current face window on the histogram's back-projection; the
    /// centre of the blob it settles on, full-resolution pixels.
    fn blob_center(&self, hsv_small: &Mat, scale: f64) -> Result<Option<(f64, f64)>, VisionError> {
        if self.hist.empty() {
            return Ok(None);
        }
        let (w, h) = (hsv_small.cols(), hsv_small.rows());
        let Some(roi) = window(self.face, scale, 0.75, w, h) else {
            return Ok(None);
        };
        let patch = Mat::roi(hsv_small, roi)?.try_clone()?;
        let mut back = Mat::default();
        let images: Vector<Mat> = Vector::from_iter([patch.try_clone()?]);
        imgproc::calc_back_project(
            &images,
            &Vector::from_slice(&[0]),
            &self.hist,
            &mut back,
            &Vector::from_slice(&[0.0f32, 180.0]),
            1.0,
        )?;
        let mask = skin_mask(&patch)?;
        let mut prob = Mat::default();
        core::bitwise_and(&back, &back, &mut prob, &mask)?;
        let Some(mut win) = window(self.face, scale, 0.0, w, h) else {
            return Ok(None);
        };
        win.x -= roi.x;
        win.y -= roi.y;
        win.width = win.width.min(roi.width - win.x).max(1);
        win.height = win.height.min(roi.height - win.y).max(1);
        let mass = core::sum_elems(&Mat::roi(&prob, win)?)?[0];
        if mass < 255.0 * (win.width * win.height) as f64 * 0.05 {
            return Ok(None);
        }
        let criteria =
            TermCriteria::new(core::TermCriteria_COUNT + core::TermCriteria_EPS, 10, 1.0)?;
        let turned = video::cam_shift(&prob, &mut win, criteria)?;
        if turned.size.width <= 0.0 || turned.size.height <= 0.0 {
            return Ok(None);
        }
        let c = turned.center;
        Ok(Some((
            (c.x as f64 + roi.x as f64) / scale,
            (c.y as f64 + roi.y as f64) / scale,
        )))
    }
}
