//! The plan: the move with the best predicted E, over the four axes of the drone and,
//! with a gimbal, its tilt.

use super::{value_tilted, Move, MoveLimits, Tilt};
use crate::compose::Layout;
use crate::finder::CameraModel;

/// The best move: a coarse grid over height, heading and distance (when `coarse`), the
/// `warm` start, then a pattern search on all four axes with halving steps.
pub fn plan(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    limits: MoveLimits,
    warm: Option<Move>,
    coarse: bool,
) -> (Move, f64) {
    let (mv, _, e) = plan_tilted(
        layout,
        style,
        cam,
        limits,
        warm.map(|w| (w, 0.0)),
        coarse,
        None,
    );
    (mv, e)
}

/// A gimbal as the plan may turn it: its pitch now and its range, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltRange {
    /// Pitch now, degrees, positive up.
    pub at_deg: f64,
    /// Lowest and highest pitch, degrees.
    pub range_deg: (f64, f64),
}

impl TiltRange {
    fn clamp(&self, by: f64) -> f64 {
        by.clamp(
            (self.range_deg.0 - self.at_deg).min(0.0),
            (self.range_deg.1 - self.at_deg).max(0.0),
        )
    }
}

/// The turn (degrees, the gimbal's range kept) that places the subjects best from where
/// the drone is now, with no move. A plan's own turn is for the pose it flies to: while
/// a climb or a descent is still to come, pointing it at once would frame the view from
/// a height the drone is not at yet, and can take the subjects out of the frame.
pub fn tilt_from_here(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    gimbal: TiltRange,
) -> f64 {
    let eval = |by: f64| {
        let by = gimbal.clamp(by);
        let tilt = Tilt {
            from_deg: gimbal.at_deg,
            by_deg: by,
        };
        (by, value_tilted(layout, style, cam, [0.0; 4], Some(tilt)))
    };
    let better = |a: (f64, f64), b: (f64, f64)| if b.1 > a.1 { b } else { a };
    // Degree steps up to 30 degrees either way, then tenths around the best.
    let coarse = (-30..=30).map(|d| eval(d as f64)).fold(eval(0.0), better);
    (-10..=10)
        .map(|k| eval(coarse.0 + k as f64 * 0.1))
        .fold(coarse, better)
        .0
}

/// The best move with the gimbal's turn (degrees, 0 without a gimbal), and its value.
/// With a gimbal the coarse grid places the subjects vertically by tilt, at the height
/// the drone holds (climbing only where the tilt cannot reach), and by height with the
/// camera held where it points, taken only where it promises clearly more (a group's
/// faces and the horizon on their thirds together, which no tilt from here gives). The
/// pattern search then tries the tilt before the climb, which costs more.
/// Without one it is the four-axis plan exactly.
pub fn plan_tilted(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    limits: MoveLimits,
    warm: Option<(Move, f64)>,
    coarse: bool,
    gimbal: Option<TiltRange>,
) -> (Move, f64, f64) {
    let clamp = |m: Move, by: f64| (limits.clamp(m), gimbal.map_or(0.0, |g| g.clamp(by)));
    let eval = |m: Move, by: f64| {
        let (m, by) = clamp(m, by);
        let tilt = gimbal.map(|g| Tilt {
            from_deg: g.at_deg,
            by_deg: by,
        });
        value_tilted(layout, style, cam, m, tilt)
    };
    let mut best = ([0.0; 4], 0.0, eval([0.0; 4], 0.0));
    if let Some((w, by)) = warm {
        let (w, by) = clamp(w, by);
        let e = eval(w, by);
        if e > best.2 {
            best = (w, by, e);
        }
    }
    let mut by_height = None;
    if coarse {
        let grid = coarse_grid(&eval, &clamp, gimbal);
        if grid.by_tilt.2 > best.2 {
            best = grid.by_tilt;
        }
        by_height = grid.by_height;
    }
    // Some views only a climb gives (the horizon on its third with a group's faces on
    // theirs), which no tilt from here reaches. The climb is taken only where it is
    // clearly better, since the tilt gets there some ten times sooner.
    if let Some(climb) = by_height.filter(|h| h.2 > best.2 + CLIMB_OVER_TILT) {
        best = climb;
    }
    pattern_search(best, &eval, &clamp, gimbal.is_some())
}

/// How much more E the best climb must promise than the best tilt for the plan to take
/// it.
const CLIMB_OVER_TILT: f64 = 0.04;

/// A pattern search from `start` on the four axes (and the tilt, when `tilted`), with
/// halving steps: the best move found, its turn and its value.
fn pattern_search(
    start: (Move, f64, f64),
    eval: &impl Fn(Move, f64) -> f64,
    clamp: &impl Fn(Move, f64) -> (Move, f64),
    tilted: bool,
) -> (Move, f64, f64) {
    let mut best = start;
    let mut step = [0.1, 0.25, 2.5, 0.25];
    let mut tilt_step = 1.5;
    for _ in 0..5 {
        loop {
            let mut improved = false;
            if tilted {
                for sign in [-1.0, 1.0] {
                    let (m, by) = clamp(best.0, best.1 + sign * tilt_step);
                    let e = eval(m, by);
                    if e > best.2 + 1e-9 {
                        best = (m, by, e);
                        improved = true;
                    }
                }
            }
            for axis in 0..4 {
                for sign in [-1.0, 1.0] {
                    let mut m = best.0;
                    m[axis] += sign * step[axis];
                    let (m, by) = clamp(m, best.1);
                    let e = eval(m, by);
                    if e > best.2 + 1e-9 {
                        best = (m, by, e);
                        improved = true;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        step = step.map(|s| s / 2.0);
        tilt_step /= 2.0;
    }
    best
}

/// The coarse grid's best moves: by the tilt (or, without a gimbal, the height), and
/// with a gimbal by the height, the camera held where it points.
struct Grid {
    by_tilt: (Move, f64, f64),
    by_height: Option<(Move, f64, f64)>,
}

/// The coarse grid over height (or, with a gimbal, tilt), heading and distance.
fn coarse_grid(
    eval: &impl Fn(Move, f64) -> f64,
    clamp: &impl Fn(Move, f64) -> (Move, f64),
    gimbal: Option<TiltRange>,
) -> Grid {
    let grid = |verticals: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut best = ([0.0; 4], 0.0, f64::NEG_INFINITY);
        for (dz, by) in verticals {
            for iy in -7..=7 {
                for ifw in -4..=4 {
                    let (m, by) = clamp([dz, 0.0, 5.0 * iy as f64, 0.5 * ifw as f64], by);
                    let e = eval(m, by);
                    if e > best.2 {
                        best = (m, by, e);
                    }
                }
            }
        }
        best
    };
    let heights = || (-5..=5).map(|iz| (0.2 * iz as f64, 0.0));
    let Some(g) = gimbal else {
        return Grid {
            by_tilt: grid(&mut heights()),
            by_height: None,
        };
    };
    // With a gimbal the grid's vertical axis is the tilt, 3 degrees a step up to 15
    // either way, at the height the drone holds (the height where the tilt cannot
    // reach that far, 0.2 m for each 3 degrees).
    let by_tilt = grid(&mut (-5..=5).map(|it| {
        let by = 3.0 * it as f64;
        let reached = (g.clamp(by) - by).abs() < 1e-9;
        (if reached { 0.0 } else { 0.2 * it as f64 }, by)
    }));
    Grid {
        by_tilt,
        by_height: Some(grid(&mut heights())),
    }
}
