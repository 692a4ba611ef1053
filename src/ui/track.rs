//! The path flown, as the map draws it: the pose's ground position, a point every
//! `SPACING_M`, the oldest dropped beyond `MAX_POINTS`.

use crate::drone::Pose;
use std::collections::VecDeque;

/// Ground distance between two kept points, m.
const SPACING_M: f64 = 0.1;
/// Points kept (400 m of flight at the spacing).
const MAX_POINTS: usize = 4000;

/// The path flown, (east, north) m.
#[derive(Debug, Clone, Default)]
pub struct Track {
    points: VecDeque<[f64; 2]>,
}

impl Track {
    /// Adds the drone's position, when it has moved far enough from the last point.
    pub fn push(&mut self, pose: &Pose) {
        let p = [pose.x, pose.y];
        if !(p[0].is_finite() && p[1].is_finite()) {
            return;
        }
        let far = self
            .points
            .back()
            .is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= SPACING_M);
        if far {
            self.points.push_back(p);
            if self.points.len() > MAX_POINTS {
                self.points.pop_front();
            }
        }
    }

    /// The points, oldest first.
    pub fn points(&self) -> impl ExactSizeIterator<Item = &[f64; 2]> + Clone {
        self.points.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_kept_a_spacing_apart_and_the_oldest_go_first() {
        let mut t = Track::default();
        for i in 0..100 {
            t.push(&Pose::new(i as f64 * 0.01, 0.0, 1.0, 0.0));
        }
        // 0.99 m flown in 0.01 m steps: a point every 0.1 m.
        assert_eq!(t.points().len(), 10);
        t.push(&Pose::new(f64::NAN, 0.0, 1.0, 0.0));
        assert_eq!(t.points().len(), 10);
        for i in 0..(MAX_POINTS + 5) {
            t.push(&Pose::new(10.0 + i as f64, 0.0, 1.0, 0.0));
        }
        assert_eq!(t.points().len(), MAX_POINTS);
        assert_eq!(t.points().next(), Some(&[15.0, 0.0]));
    }
}
