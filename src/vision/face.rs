//! A face as a detector reports it: its box and, from the learned detector, its
//! landmarks, which say where the eyes are and how far the head is turned.

use crate::compose::{Point, Rect};

/// Where the eyes and the nose are (the learned detector's landmarks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmarks {
    /// The person's right eye (on the image's left) and left eye.
    pub eyes: [Point; 2],
    /// The tip of the nose.
    pub nose: Point,
}

/// A head turned by at least this much (`Face::turn`) is side-on.
pub(crate) const SIDE_ON: f64 = 0.5;

/// One face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// The face box.
    pub rect: Rect,
    /// The landmarks, where the detector gives them.
    pub landmarks: Option<Landmarks>,
}

impl Face {
    /// A face known only by its box (the Haar cascade's).
    pub fn boxed(rect: Rect) -> Face {
        Face {
            rect,
            landmarks: None,
        }
    }

    /// The point the rule of thirds places: between the eyes where they are known, else
    /// the centre of the box.
    pub fn anchor(&self) -> Point {
        match self.landmarks {
            Some(l) => Point::new(
                (l.eyes[0].x + l.eyes[1].x) / 2.0,
                (l.eyes[0].y + l.eyes[1].y) / 2.0,
            ),
            None => self.rect.center(),
        }
    }

    /// How far the head is turned, from the nose against the eyes: 0 facing the camera,
    /// toward 1 (the nose past the person's left eye as the image shows it) or -1 (past
    /// the right) side-on. The nose's offset from the point between the eyes is measured
    /// in half the distance between them; a head side-on brings the eyes together and the
    /// nose out to one of them. `None` without landmarks.
    pub fn turn(&self) -> Option<f64> {
        let l = self.landmarks?;
        let mid = (l.eyes[0].x + l.eyes[1].x) / 2.0;
        let half = ((l.eyes[1].x - l.eyes[0].x).abs() / 2.0).max(self.rect.w * 0.02);
        Some(((l.nose.x - mid) / half).clamp(-1.0, 1.0))
    }

    /// Whether the head is known to be turned side-on.
    pub fn side_on(&self) -> bool {
        self.turn().is_some_and(|t| t.abs() >= SIDE_ON)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face(nose_x: f64) -> Face {
        Face {
            rect: Rect::new(100.0, 100.0, 60.0, 60.0),
            landmarks: Some(Landmarks {
                eyes: [Point::new(115.0, 120.0), Point::new(145.0, 120.0)],
                nose: Point::new(nose_x, 135.0),
            }),
        }
    }

    #[test]
    fn the_anchor_is_between_the_eyes_and_the_turn_follows_the_nose() {
        assert_eq!(face(130.0).anchor(), Point::new(130.0, 120.0));
        assert_eq!(face(130.0).turn(), Some(0.0));
        assert!(!face(133.0).side_on());
        assert!(face(145.0).side_on() && face(145.0).turn() == Some(1.0));
        assert!(face(112.0).side_on() && face(112.0).turn() == Some(-1.0));
        let plain = Face::boxed(Rect::new(0.0, 0.0, 10.0, 10.0));
        assert_eq!((plain.anchor(), plain.turn()), (Point::new(5.0, 5.0), None));
    }
}
