//! Faces with the Haar frontal-face cascade (the paper's detector), the profile cascade
//! for heads turned side-on, and an eye check against false faces.
//!
//! Full-frame detection runs on a copy scaled by `detect_scale` (the paper halves the
//! frame; our default keeps 2/3 so that a 38 px face, 4 m away at 1280x720 and 80
//! degrees, is still above the cascade's 24 px window). Each frontal candidate must show
//! an eye, and skin in colour (`verify.rs`). The profile cascade sees faces turned to one side; it runs on
//! the mirrored frame for the other. A face the frontal cascade found is not counted
//! again in profile. Re-detection around a tracked face runs on a small window around
//! it, over a narrow band of sizes, frontal first and then in profile, so it costs a
//! fraction of a full pass and keeps a subject through a turn of the head.

use super::body::body_box;
use super::cascade;
use super::far::FarFinder;
use super::mat::roi_in;
use super::verify::EyeCheck;
use super::VisionError;
use crate::compose::Rect;
use opencv::core::{Mat, Rect as CvRect, Size, Vector};
use opencv::imgproc;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use std::path::Path;

/// How the cascade is run.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceParams {
    /// Full-frame detection runs on the frame scaled by this factor, in (0, 1].
    pub detect_scale: f64,
    /// The cascade's pyramid step.
    pub scale_factor: f64,
    /// Neighbouring detections needed to keep one.
    pub min_neighbors: i32,
    /// Faces shorter than this at full resolution are not looked for.
    pub min_face_px: f64,
    /// A frontal candidate must show an eye, and skin in colour, before it counts.
    pub verify_eyes: bool,
    /// Also look for faces side-on, with the profile cascade and its mirror.
    pub profiles: bool,
    /// Neighbouring detections the profile cascade needs.
    pub profile_neighbors: i32,
    /// Look for people too far for the frontal cascade (`far.rs`) when asked.
    pub far: bool,
}

impl Default for FaceParams {
    fn default() -> Self {
        FaceParams {
            detect_scale: 2.0 / 3.0,
            scale_factor: 1.1,
            min_neighbors: 3,
            min_face_px: 36.0,
            verify_eyes: true,
            profiles: true,
            profile_neighbors: 5,
            far: true,
        }
    }
}

/// Side-on faces shorter than this (full resolution) are not looked for in a full pass:
/// the profile cascade does not find them on the simulator's renders (beyond about 4 m
/// at 1280x720 and 80 degrees), and the smallest windows cost the most.
pub(crate) const PROFILE_MIN_PX: f64 = 48.0;

/// OpenCV's profile-face cascade, as `opencv-data` ships it.
pub(crate) const PROFILE_FACE: &str = "haarcascade_profileface.xml";

/// The cascades with their parameters, and a count of how often they ran.
pub(crate) struct FaceDetector {
    classifier: CascadeClassifier,
    profile: Option<CascadeClassifier>,
    eyes: Option<EyeCheck>,
    far: Option<FarFinder>,
    params: FaceParams,
    /// Full-frame passes so far.
    pub full_calls: u64,
    /// Windowed re-detections so far.
    pub local_calls: u64,
    /// Windowed side-on looks so far (`profile_around`).
    pub profile_calls: u64,
    /// Far passes so far.
    pub far_calls: u64,
}

/// The cascade's own window: no face smaller than this is found in the image it sees.
const WINDOW: f64 = 24.0;

fn to_rect(r: CvRect, scale: f64, dx: f64, dy: f64) -> Rect {
    Rect::new(
        r.x as f64 / scale + dx,
        r.y as f64 / scale + dy,
        r.width as f64 / scale,
        r.height as f64 / scale,
    )
}

impl FaceDetector {
    /// Loads the frontal cascade at `path`, and the profile and eye cascades beside it
    /// (or in the usual folders) when the parameters ask for them.
    pub fn new(path: &Path, params: FaceParams) -> Result<Self, VisionError> {
        let classifier = cascade::load(path)?;
        let folder = cascade::companion_folder(path);
        let profile = if params.profiles {
            Some(cascade::load(&folder.join(PROFILE_FACE))?)
        } else {
            None
        };
        let eyes = if params.verify_eyes {
            Some(EyeCheck::new(&folder)?)
        } else {
            None
        };
        let far = if params.far {
            Some(FarFinder::new(&folder, path)?)
        } else {
            None
        };
        Ok(FaceDetector {
            classifier,
            profile,
            eyes,
            far,
            params,
            full_calls: 0,
            local_calls: 0,
            profile_calls: 0,
            far_calls: 0,
        })
    }

    fn run(&mut self, img: &Mat, min: f64, max: f64) -> Result<Vec<CvRect>, VisionError> {
        let (step, n) = (self.params.scale_factor, self.params.min_neighbors);
        run_cascade(&mut self.classifier, img, step, n, min, max)
    }

    /// Profile faces in `img`, both ways: the cascade sees faces turned one way, and the
    /// mirrored image gives the other. Boxes are in `img`'s pixels.
    fn run_profiles(&mut self, img: &Mat, min: f64, max: f64) -> Result<Vec<CvRect>, VisionError> {
        let (step, n) = (self.params.scale_factor, self.params.profile_neighbors);
        self.run_profiles_with(img, min, max, step, n)
    }

    fn run_profiles_with(
        &mut self,
        img: &Mat,
        min: f64,
        max: f64,
        step: f64,
        n: i32,
    ) -> Result<Vec<CvRect>, VisionError> {
        let Some(cascade) = &mut self.profile else {
            return Ok(Vec::new());
        };
        let mut found = run_cascade(cascade, img, step, n, min, max)?;
        let mut mirrored = Mat::default();
        opencv::core::flip(img, &mut mirrored, 1)?;
        let w = img.cols();
        found.extend(
            run_cascade(cascade, &mirrored, step, n, min, max)?
                .into_iter()
                .map(|r| CvRect::new(w - r.x - r.width, r.y, r.width, r.height)),
        );
        Ok(found)
    }

    /// Every face in a full-resolution frame (`bgr` and its grey copy), in
    /// full-resolution pixels; side-on faces too when `profiles` (and the parameters)
    /// say so. A frontal candidate on a face in `tracked` (the faces the pipeline
    /// follows) skips the eye check: that face is followed already, so the check would
    /// decide nothing.
    pub fn detect(
        &mut self,
        bgr: &Mat,
        gray: &Mat,
        profiles: bool,
        tracked: &[Rect],
    ) -> Result<Vec<Rect>, VisionError> {
        Ok(self
            .detect_checked(bgr, gray, profiles, tracked)?
            .into_iter()
            .map(|(f, _)| f)
            .collect())
    }

    /// As `detect`, each face with whether it had its second look (a frontal face with the
    /// eye check on).
    pub fn detect_checked(
        &mut self,
        bgr: &Mat,
        gray: &Mat,
        profiles: bool,
        tracked: &[Rect],
    ) -> Result<Vec<(Rect, bool)>, VisionError> {
        let s = self.params.detect_scale.clamp(0.05, 1.0);
        let small = if s < 1.0 {
            let mut small = Mat::default();
            imgproc::resize(gray, &mut small, Size::default(), s, s, imgproc::INTER_AREA)?;
            small
        } else {
            gray.clone()
        };
        self.full_calls += 1;
        let max = small.rows().min(small.cols()) as f64;
        let min = self.params.min_face_px * s;
        let mut frontal = merge_overlapping(
            self.run(&small, min, max)?
                .into_iter()
                .map(|r| to_rect(r, s, 0.0, 0.0))
                .collect(),
        );
        if let Some(eyes) = &mut self.eyes {
            let mut kept = Vec::with_capacity(frontal.len());
            for f in frontal {
                if tracked.iter().any(|t| on_face(&f, t)) || eyes.confirms(bgr, gray, f)? {
                    kept.push(f);
                }
            }
            frontal = kept;
        }
        let profiles = if profiles {
            merge_overlapping(self.profile_pass(gray)?)
        } else {
            Vec::new()
        };
        let mut faces = frontal.clone();
        faces.extend(
            profiles
                .into_iter()
                .filter(|p| !frontal.iter().any(|f| same_face(f, p))),
        );
        let checked = self.eyes.is_some();
        Ok(plausible(faces)
            .into_iter()
            .map(|f| (f, checked && frontal.contains(&f)))
            .collect())
    }

    /// Faces of people too far for `detect` (faces near or under `min_face_px`), found
    /// through the upper body (`far.rs`); none when the parameters turn that off.
    pub fn detect_far(&mut self, gray: &Mat) -> Result<Vec<Rect>, VisionError> {
        let near = self.params.min_face_px;
        match &mut self.far {
            Some(far) => {
                self.far_calls += 1;
                far.find(gray, near)
            }
            None => Ok(Vec::new()),
        }
    }

    /// Side-on faces in a full-resolution grey frame, from `PROFILE_MIN_PX` up: the pass
    /// runs on the frame scaled so that such a face just fills the cascade's window.
    fn profile_pass(&mut self, gray: &Mat) -> Result<Vec<Rect>, VisionError> {
        if self.profile.is_none() {
            return Ok(Vec::new());
        }
        let s = (WINDOW / PROFILE_MIN_PX).min(1.0);
        let small = scaled(gray, s)?;
        let max = small.rows().min(small.cols()) as f64;
        Ok(self
            .run_profiles(&small, WINDOW, max)?
            .into_iter()
            .map(|r| to_rect(r, s, 0.0, 0.0))
            .collect())
    }

    /// Looks again for one face near `face` (full-resolution pixels), as far around it
    /// as `around` says: frontal, then, with `side_on`, in profile (always as far as for
    /// a found face: a head turning side-on changes its box). Returns the best match, if
    /// any.
    pub fn detect_around(
        &mut self,
        gray: &Mat,
        face: Rect,
        side_on: bool,
        around: Around,
    ) -> Result<Option<Rect>, VisionError> {
        self.local_calls += 1;
        let (margin, lo, hi) = around.reach();
        let Some(roi) = window_around(gray, face, margin) else {
            return Ok(None);
        };
        let view = Mat::roi(gray, roi)?;
        // Frontal first, where the face is about 40 px: enough for the cascade, cheap. A
        // face the cascade's window cannot hold at its own size (a far one) is upscaled.
        let s = if face.h * lo < WINDOW {
            40.0 / face.h
        } else {
            (40.0 / face.h).min(1.0)
        };
        let img = scaled_any(&view, s)?;
        let found = self.run(&img, lo * face.h * s, hi * face.h * s)?;
        let best = found
            .into_iter()
            .map(|r| to_rect(r, s, roi.x as f64, roi.y as f64))
            .collect::<Vec<_>>();
        if best.is_empty() && side_on {
            return self.profile_around(gray, face);
        }
        Ok(nearest(best, face))
    }

    /// Looks for one face side-on near `face` (full-resolution pixels), as far around it
    /// as for a found face (a head turning side-on changes its box); the match nearest
    /// it, if any. The profile cascade is the weaker, so it gets more pixels, finer steps
    /// and, next to a face already tracked, fewer neighbours (measured on renders of
    /// turned heads: docs/vision.md). It costs 35 to 55 ms around Megamind.avi's close
    /// faces on one core, more than a frame's time: with `background` on it runs on its
    /// own thread (`side_looks.rs`).
    pub fn profile_around(&mut self, gray: &Mat, face: Rect) -> Result<Option<Rect>, VisionError> {
        if self.profile.is_none() {
            return Ok(None);
        }
        self.profile_calls += 1;
        let (margin, lo, hi) = Around::Found.reach();
        let Some(roi) = window_around(gray, face, margin) else {
            return Ok(None);
        };
        let view = Mat::roi(gray, roi)?;
        let at = (LOCAL_PROFILE_PX / face.h).min(1.0);
        let img = scaled(&view, at)?;
        let (min, max) = (lo * face.h * at, hi * face.h * at);
        let found: Vec<Rect> = self
            .run_profiles_with(&img, min, max, 1.05, LOCAL_PROFILE_NEIGHBOURS)?
            .into_iter()
            .map(|r| to_rect(r, at, roi.x as f64, roi.y as f64))
            .collect();
        Ok(nearest(found, face))
    }
}

/// How far `detect_around` looks around a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Around {
    /// A followed face, which its track has moved on this very frame: within half a face
    /// of it, at 0.8x to 1.25x its size (three frames cannot change a face's size by
    /// a fifth at the speeds a search flies). The cascade's cost is mostly its smallest
    /// windows, so this costs about a third of `Found`.
    Followed,
    /// A face found on an older frame, or not yet checked: within a whole face of it, at
    /// 0.7x to 1.45x its size.
    Found,
}

impl Around {
    /// The window's margin on each side, in face sizes, and the smallest and largest
    /// face looked for, in face heights.
    fn reach(self) -> (f64, f64, f64) {
        match self {
            Around::Followed => (0.5, 0.8, 1.25),
            Around::Found => (1.0, 0.7, 1.45),
        }
    }
}

/// The part of `gray` within `margin` face sizes of `face` on each side; None when that
/// is outside the frame.
fn window_around(gray: &Mat, face: Rect, margin: f64) -> Option<CvRect> {
    let win = Rect::new(
        face.x - face.w * margin,
        face.y - face.h * margin,
        face.w * (1.0 + 2.0 * margin),
        face.h * (1.0 + 2.0 * margin),
    );
    roi_in(gray, win)
}

/// The one of `found` nearest `face`'s centre.
fn nearest(found: Vec<Rect>, face: Rect) -> Option<Rect> {
    let c = face.center();
    found
        .into_iter()
        .min_by(|a, b| a.center().distance(c).total_cmp(&b.center().distance(c)))
}

/// The height a tracked face is scaled to for the profile re-detection, px.
const LOCAL_PROFILE_PX: f64 = 48.0;
/// Neighbours the profile re-detection next to a tracked face needs.
const LOCAL_PROFILE_NEIGHBOURS: i32 = 3;

/// `img` scaled by `s`, up or down.
fn scaled_any(img: &impl opencv::core::ToInputArray, s: f64) -> Result<Mat, VisionError> {
    if s <= 1.0 {
        return scaled(img, s);
    }
    let mut out = Mat::default();
    imgproc::resize(img, &mut out, Size::default(), s, s, imgproc::INTER_LINEAR)?;
    Ok(out)
}

/// `img` scaled by `s` (at most 1: never up).
fn scaled(img: &impl opencv::core::ToInputArray, s: f64) -> Result<Mat, VisionError> {
    let mut out = Mat::default();
    if s < 1.0 {
        imgproc::resize(img, &mut out, Size::default(), s, s, imgproc::INTER_AREA)?;
    } else {
        opencv::core::copy_to(img, &mut out, &opencv::core::no_array())?;
    }
    Ok(out)
}

fn run_cascade(
    cascade: &mut CascadeClassifier,
    img: &Mat,
    step: f64,
    neighbours: i32,
    min: f64,
    max: f64,
) -> Result<Vec<CvRect>, VisionError> {
    let mut found = Vector::<CvRect>::new();
    let min = min.max(WINDOW).round() as i32;
    let max = max.max(min as f64).round() as i32;
    cascade.detect_multi_scale(
        img,
        &mut found,
        step,
        neighbours,
        0,
        Size::new(min, min),
        Size::new(max, max),
    )?;
    Ok(found.to_vec())
}

/// A detection on a face already followed: they overlap (IoU above 0.2), or the
/// detection's centre lies inside the followed face.
pub(crate) fn on_face(found: &Rect, followed: &Rect) -> bool {
    let c = found.center();
    found.iou(followed) > 0.2
        || (c.x > followed.x
            && c.x < followed.x + followed.w
            && c.y > followed.y
            && c.y < followed.y + followed.h)
}

/// Two boxes on one head: they overlap, or their centres lie closer than 1.2 widths of
/// the wider (a head half turned shows a frontal face beside its profile; two people's
/// faces are at least a shoulder width, 2.6 face widths, apart).
fn same_face(a: &Rect, b: &Rect) -> bool {
    a.iou(b) > 0.3 || a.center().distance(b.center()) < 1.2 * a.w.max(b.w)
}

/// A face smaller than this share of another's height, lying on that person's body
/// below their face, is taken for a badge or a fold of cloth, not for a second person.
pub(crate) const ON_BODY_SHARE: f64 = 0.6;

/// Drops faces that cannot be faces where they are: a much smaller face (under
/// `ON_BODY_SHARE` of the other's height) whose centre lies inside another face's body
/// box, below that face. A person standing in front of another is nearer the camera
/// and so not that much smaller.
pub fn plausible(faces: Vec<Rect>) -> Vec<Rect> {
    let keep: Vec<bool> = faces
        .iter()
        .map(|f| {
            let c = f.center();
            !faces.iter().any(|o| {
                let body = body_box(*o);
                f.h < ON_BODY_SHARE * o.h
                    && c.y > o.y + o.h
                    && c.x > body.x
                    && c.x < body.x + body.w
                    && c.y < body.y + body.h
            })
        })
        .collect();
    faces
        .into_iter()
        .zip(keep)
        .filter_map(|(f, k)| k.then_some(f))
        .collect()
}

/// Merges detections that overlap (IoU above 0.3, or one mostly inside the other) into
/// their mean box, so that one face is one subject.
pub(crate) fn merge_overlapping(mut faces: Vec<Rect>) -> Vec<Rect> {
    faces.sort_by(|a, b| b.area().total_cmp(&a.area()));
    let mut groups: Vec<Vec<Rect>> = Vec::new();
    for f in faces {
        let home = groups.iter_mut().find(|g| {
            let lead = g[0];
            lead.iou(&f) > 0.3 || overlap_of_smaller(&lead, &f) > 0.6
        });
        match home {
            Some(g) => g.push(f),
            None => groups.push(vec![f]),
        }
    }
    groups
        .into_iter()
        .map(|g| {
            let n = g.len() as f64;
            let sum = g.iter().fold([0.0; 4], |acc, r| {
                [acc[0] + r.x, acc[1] + r.y, acc[2] + r.w, acc[3] + r.h]
            });
            Rect::new(sum[0] / n, sum[1] / n, sum[2] / n, sum[3] / n)
        })
        .collect()
}

/// The share of the smaller box that lies inside the larger.
fn overlap_of_smaller(a: &Rect, b: &Rect) -> f64 {
    let x0 = a.x.max(b.x);
    let y0 = a.y.max(b.y);
    let x1 = (a.x + a.w).min(b.x + b.w);
    let y1 = (a.y + a.h).min(b.y + b.h);
    let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
    let small = a.area().min(b.area());
    if small > 0.0 {
        inter / small
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_detections_become_one() {
        let merged = merge_overlapping(vec![
            Rect::new(100.0, 100.0, 50.0, 50.0),
            Rect::new(104.0, 102.0, 48.0, 48.0),
            Rect::new(110.0, 110.0, 20.0, 20.0),
            Rect::new(400.0, 100.0, 50.0, 50.0),
        ]);
        assert_eq!(merged.len(), 2);
        assert!(merged.iter().any(|r| (r.x - 400.0).abs() < 1e-9));
    }

    #[test]
    fn a_small_face_on_a_body_is_dropped_and_a_neighbour_is_kept() {
        let person = Rect::new(600.0, 100.0, 80.0, 80.0);
        let badge = Rect::new(630.0, 300.0, 30.0, 30.0);
        let child = Rect::new(760.0, 260.0, 60.0, 60.0);
        let far = Rect::new(200.0, 120.0, 30.0, 30.0);
        let kept = plausible(vec![person, badge, child, far]);
        assert_eq!(kept, vec![person, child, far]);
    }
}
