//! Following one face between detections: its picture first, CamShift (the paper's
//! tracker) where the picture is not found.
//!
//! A track keeps the face as the detector last saw it, twice: its brightness (the V of
//! HSV) as a template, and the hue histogram of its skin (saturated, not too dark pixels
//! only). Each frame, on the down-scaled HSV frame, the template is looked for within a
//! face's width around the last position (normalised correlation); where it matches
//! well the face is there. Otherwise CamShift runs on the histogram's back-projection
//! in a window around the last position, and moves the box's centre, keeping the blob's
//! offset from the face measured at the last detection. The size stays the detector's,
//! since CamShift's own size wanders onto neck and hands.
//!
//! The template is there for fast motion: a gimbal turning at 60 degrees a second moves
//! the picture some 27 px a frame, and the skin blob, which takes in the neck below the
//! face, lags a face moving up the frame by a whole face and more (measured on rendered
//! frames, `docs/vision.md`).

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
    /// The face's brightness at the last confirmation, on the down-scaled frame.
    template: Mat,
}

/// A template match at least this good (normalised correlation, of 1) places the face.
const MATCH_MIN: f64 = 0.7;
/// The template is looked for this many face sizes around the last position.
const MATCH_REACH: f64 = 1.0;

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
            template: Mat::default(),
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
        self.template = brightness(hsv_small, face, scale)?;
        let c = face.center();
        self.offset = match self.blob_center(hsv_small, scale)? {
            Some((bx, by)) => (bx - c.x, by - c.y),
            None => (0.0, 0.0),
        };
        Ok(())
    }

    /// Follows the face onto the new frame: where its template matches, else by one
    /// CamShift step. Returns false when neither finds it (the caller should re-detect).
    pub fn follow(&mut self, hsv_small: &Mat, scale: f64) -> Result<bool, VisionError> {
        let (cx, cy) = match self.matched_center(hsv_small, scale)? {
            Some(c) => c,
            None => {
                let Some((bx, by)) = self.blob_center(hsv_small, scale)? else {
                    return Ok(false);
                };
                (bx - self.offset.0, by - self.offset.1)
            }
        };
        self.face = Rect::new(
            cx - self.face.w / 2.0,
            cy - self.face.h / 2.0,
            self.face.w,
            self.face.h,
        );
        Ok(true)
    }

    /// Where the face's template matches best within `MATCH_REACH` of the face, if it
    /// matches well enough: the face's centre, full-resolution pixels. (A face beside it
    /// is out of reach: two faces side by side are more than a face apart.)
    fn matched_center(
        &self,
        hsv_small: &Mat,
        scale: f64,
    ) -> Result<Option<(f64, f64)>, VisionError> {
        if self.template.empty() {
            return Ok(None);
        }
        let (w, h) = (hsv_small.cols(), hsv_small.rows());
        let Some(roi) = window(self.face, scale, MATCH_REACH, w, h) else {
            return Ok(None);
        };
        let (tw, th) = (self.template.cols(), self.template.rows());
        if roi.width < tw || roi.height < th {
            return Ok(None);
        }
        let area = value_channel(&Mat::roi(hsv_small, roi)?)?;
        let mut scores = Mat::default();
        imgproc::match_template_def(
            &area,
            &self.template,
            &mut scores,
            imgproc::TM_CCOEFF_NORMED,
        )?;
        let (mut best, mut at) = (0.0, core::Point::default());
        core::min_max_loc(
            &scores,
            None,
            Some(&mut best),
            None,
            Some(&mut at),
            &core::no_array(),
        )?;
        if !best.is_finite() || best < MATCH_MIN {
            return Ok(None);
        }
        Ok(Some((
            (roi.x as f64 + at.x as f64 + tw as f64 / 2.0) / scale,
            (roi.y as f64 + at.y as f64 + th as f64 / 2.0) / scale,
        )))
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

/// The V channel (brightness) of an HSV image.
fn value_channel(hsv: &impl core::ToInputArray) -> Result<Mat, VisionError> {
    let mut v = Mat::default();
    core::extract_channel(hsv, &mut v, 2)?;
    Ok(v)
}

/// The face's brightness on the down-scaled frame, as a template (empty when the face is
/// under 4 px there or off the frame).
fn brightness(hsv_small: &Mat, face: Rect, scale: f64) -> Result<Mat, VisionError> {
    match window(face, scale, 0.0, hsv_small.cols(), hsv_small.rows()) {
        Some(roi) if roi.width >= 4 && roi.height >= 4 => value_channel(&Mat::roi(hsv_small, roi)?),
        _ => Ok(Mat::default()),
    }
}
