//! A person's body box estimated from the face box.
//!
//! Proportions (of the face box the frontal cascade returns, which spans roughly
//! brow to chin and cheek to cheek, about 0.8 of the head):
//! - width: 2.6 face widths, centred on the face (shoulder to shoulder is about two
//!   head widths, plus the arms);
//! - top: 0.35 face heights above the face box (forehead and hair);
//! - height: 8.5 face heights (a standing adult is about 7.5 heads tall, 1 head being
//!   about 1.2 face boxes, minus the part above the face box).
//!
//! The box is clipped to the frame; a body cut off by the frame edge keeps only its
//! visible part, which is what the region-size term should see.

use super::face::Face;
use crate::compose::{Point, Rect, Subject};

/// Body width in face widths.
pub(crate) const WIDTH_FACES: f64 = 2.6;
/// How far the body box starts above the face box, in face heights.
pub(crate) const ABOVE_FACES: f64 = 0.35;
/// Body height in face heights.
pub(crate) const HEIGHT_FACES: f64 = 8.5;

/// The unclipped body box of a face.
pub(crate) fn body_box(face: Rect) -> Rect {
    let w = face.w * WIDTH_FACES;
    let c = face.center();
    Rect::new(
        c.x - w / 2.0,
        face.y - face.h * ABOVE_FACES,
        w,
        face.h * HEIGHT_FACES,
    )
}

/// A person subject from a face: the body box clipped to `width` x `height`, the face,
/// and the face centre as anchor. `None` if the face lies wholly outside the frame.
pub fn person_from_face(face: Rect, width: f64, height: f64) -> Option<Subject> {
    let bbox = body_box(face).clip(width, height)?;
    let c = face.center();
    Some(Subject {
        bbox,
        face: Some(face),
        anchor: Some(Point::new(c.x, c.y)),
        weight: 1.0,
    })
}

/// A person subject from a face as a detector reports it: as `person_from_face`, with
/// the anchor where the face's own anchor is (between the eyes, where they are known).
pub fn person(face: &Face, width: f64, height: f64) -> Option<Subject> {
    let mut s = person_from_face(face.rect, width, height)?;
    s.anchor = Some(face.anchor());
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_hangs_below_the_face_and_is_clipped() {
        let face = Rect::new(600.0, 100.0, 80.0, 80.0);
        let s = person_from_face(face, 1280.0, 720.0).unwrap();
        assert_eq!(s.anchor, Some(Point::new(640.0, 140.0)));
        assert!((s.bbox.w - 208.0).abs() < 1e-9);
        assert!((s.bbox.y - 72.0).abs() < 1e-9);
        // 8.5 x 80 = 680 px tall from y = 72 would reach 752: clipped at 720.
        assert!((s.bbox.y + s.bbox.h - 720.0).abs() < 1e-9);
        assert!((s.bbox.center().x - 640.0).abs() < 1e-9);
    }
}
