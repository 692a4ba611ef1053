//! The paper's validation target: a board of concentric circles.
//!
//! HoughCircles finds one best radius per centre, so it is run once per band of radii
//! (each band 1.6 times the last); circles from all bands whose centres agree (within
//! 8 % of the smaller radius, at least 3 px) form one set. The set with the most rings
//! (two at least) is the target: one subject, its box the outer circle's square, its
//! anchor the rings' mean centre.

use super::VisionError;
use crate::compose::{Point, Rect, Subject};
use opencv::core::{Mat, Size, Vec3f, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// How circles are looked for.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleParams {
    /// Detection runs on the frame scaled by this factor.
    pub scale: f64,
    /// Smallest ring radius looked for, full-resolution pixels.
    pub min_radius_px: f64,
    /// Canny high threshold inside HoughCircles.
    pub canny_high: f64,
    /// Accumulator votes needed for a circle.
    pub votes: f64,
}

impl Default for CircleParams {
    fn default() -> Self {
        CircleParams {
            scale: 0.5,
            min_radius_px: 16.0,
            canny_high: 100.0,
            votes: 40.0,
        }
    }
}

/// A found set of concentric circles.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleTarget {
    /// The common centre, full-resolution pixels.
    pub center: Point,
    /// The outer ring's radius.
    pub radius: f64,
    /// How many rings agreed.
    pub rings: usize,
}

impl CircleTarget {
    /// The target as a subject: the outer circle's square, anchored at the centre.
    pub fn subject(&self) -> Subject {
        let r = self.radius;
        Subject {
            anchor: Some(self.center),
            ..Subject::boxed(Rect::new(
                self.center.x - r,
                self.center.y - r,
                2.0 * r,
                2.0 * r,
            ))
        }
    }
}

/// Finds the concentric-circle target in a full-resolution grey frame, if there is one.
pub fn detect(gray: &Mat, p: &CircleParams) -> Result<Option<CircleTarget>, VisionError> {
    let s = p.scale.clamp(0.1, 1.0);
    let mut small = Mat::default();
    imgproc::resize(gray, &mut small, Size::default(), s, s, imgproc::INTER_AREA)?;
    let mut blurred = Mat::default();
    imgproc::median_blur(&small, &mut blurred, 5)?;
    let max_r = small.rows().min(small.cols()) as f64 / 2.0;
    let mut found: Vec<(Point, f64)> = Vec::new();
    let mut lo = (p.min_radius_px * s).max(4.0);
    while lo < max_r {
        let hi = (lo * 1.6).min(max_r);
        let mut circles = Vector::<Vec3f>::new();
        imgproc::hough_circles(
            &blurred,
            &mut circles,
            imgproc::HOUGH_GRADIENT,
            1.0,
            lo.max(8.0),
            p.canny_high,
            p.votes * s.max(0.5),
            lo.floor() as i32,
            hi.ceil() as i32,
        )?;
        found.extend(circles.iter().map(|c| {
            (
                Point::new(c[0] as f64 / s, c[1] as f64 / s),
                c[2] as f64 / s,
            )
        }));
        lo = hi;
    }
    Ok(concentric(&found))
}

/// Groups circles by common centre and returns the set with most rings (at least 2).
pub fn concentric(circles: &[(Point, f64)]) -> Option<CircleTarget> {
    let mut sets: Vec<Vec<(Point, f64)>> = Vec::new();
    for &(c, r) in circles {
        let home = sets.iter_mut().find(|set| {
            set.iter().all(|&(c2, r2)| {
                let tol = (0.08 * r.min(r2)).max(3.0);
                c.distance(c2) <= tol && (r - r2).abs() > tol
            })
        });
        match home {
            Some(set) => set.push((c, r)),
            None => sets.push(vec![(c, r)]),
        }
    }
    sets.into_iter()
        .filter(|s| s.len() >= 2)
        .max_by(|a, b| {
            a.len().cmp(&b.len()).then_with(|| {
                let ra = a.iter().map(|x| x.1).fold(0.0, f64::max);
                let rb = b.iter().map(|x| x.1).fold(0.0, f64::max);
                ra.total_cmp(&rb)
            })
        })
        .map(|set| {
            let n = set.len() as f64;
            let cx = set.iter().map(|x| x.0.x).sum::<f64>() / n;
            let cy = set.iter().map(|x| x.0.y).sum::<f64>() / n;
            CircleTarget {
                center: Point::new(cx, cy),
                radius: set.iter().map(|x| x.1).fold(0.0, f64::max),
                rings: set.len(),
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_sharing_a_centre_form_one_target() {
        let t = concentric(&[
            (Point::new(300.0, 200.0), 40.0),
            (Point::new(301.0, 199.0), 80.0),
            (Point::new(900.0, 500.0), 30.0),
            (Point::new(299.5, 200.5), 120.0),
        ])
        .unwrap();
        assert_eq!(t.rings, 3);
        assert_eq!(t.radius, 120.0);
        assert!(t.center.distance(Point::new(300.0, 200.0)) < 1.0);
        assert!(concentric(&[(Point::new(1.0, 1.0), 5.0)]).is_none());
    }
}
