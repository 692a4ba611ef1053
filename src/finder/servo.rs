//! `servo`, the default: plan where the subjects should sit and how big, fly there on
//! the image error, and finish with a short simplex on E itself.
//!
//! On every new frame the servo plans afresh from what it sees (`predict::plan`: the
//! move with the best predicted E for the active style, so the targets are the style's
//! own: a power point for single-thirds, the centre for the balanced styles, the
//! nearest region-size peak) and flies that move with proportional control: yaw on the
//! heading error, throttle on height, roll and pitch (with velocity feedback) on the
//! lateral and forward distances, which come from the face size. As the view improves
//! the planned move shrinks, so the loop closes through the camera and needs no position
//! sensor. Small planned moves are dead-banded, so the sticks settle instead of
//! chattering; the end of a fast move is braked. When the plan is still and the drone
//! holds the view (slower than `HOLDING_SPEED`), it flies back to the best view seen if that was better by more than 0.01
//! (and above tau); else, at a view short of excellent, it looks once at the mirrored
//! view (the subject on the other third), which the plan cannot score since the turn
//! brings in what is now beyond the frame; then it converges if the averaged E is above
//! tau, and otherwise runs a short simplex with small intervals.

use super::fly_to::{stick_for, Brake, FlyTo, TOLERANCE};
use super::predict::{self, Move, MoveLimits};
use super::simplex::Simplex;
use super::{wrap_deg, Decision, Strategy, StrategyDisplay, View};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::Pose;

/// Planned moves smaller than these are not flown: dz m, dlateral m, dyaw deg, dforward m.
pub const DEADBAND: [f64; 4] = [0.05, 0.08, 1.2, 0.10];
/// A planned turn this small (degrees) still counts as holding the view.
pub const FOLLOW_TURN_DEG: f64 = 4.0;
/// Slower than this (m/s), with nothing planned, the drone holds the view: drag stops
/// such a drift within a tenth of a metre.
pub const HOLDING_SPEED: f64 = 0.15;
/// Seconds the plan must stay inside the dead band with the drone holding the view.
pub const SETTLE_S: f64 = 0.3;
/// Most seconds of servoing before it moves on to the refinement regardless.
pub const MAX_SERVO_S: f64 = 12.0;
/// A full grid plan every this many plans (pattern search from the last plan between).
const COARSE_EVERY: u32 = 10;
/// A plan that gains less predicted E than this over staying put is not flown (0.008
/// chattered on landscape with the cascade: 6 sign changes; 0.012 cost E elsewhere).
pub const MIN_GAIN: f64 = 0.010;
/// Frames over which the usual number of subjects is remembered.
const COUNT_MEMORY: usize = 15;
/// Frames of E kept to judge the view by.
const RECENT: usize = 5;
/// Servoing this long without settling: take a run of frames above tau as converged.
pub const BUFFETED_AFTER_S: f64 = 5.0;

enum Stage {
    Servoing,
    Probing(Box<Probe>),
    /// Flying back to a view: the flight, seconds spent, and (after a look at the
    /// mirrored view) the E it was settled at, to capture or refine on arrival.
    Returning(FlyTo, f64, Option<f64>),
    Refining(Box<Simplex>),
    Done,
}

/// A look at the mirrored view: turned there, the E seen once settled, and where to go
/// back to.
struct Probe {
    fly: FlyTo,
    back: Pose,
    e_here: f64,
    seen: Vec<f64>,
    planned: f64,
    spent: f64,
}

/// Settled above tau but under this, the servo looks at the mirrored view once before it
/// captures (see `predict::mirror_turn`).
pub const PROBE_BELOW: f64 = 0.98;
/// Most seconds the look at the mirrored view may take.
pub const MAX_PROBE_S: f64 = 4.0;

/// Settled this much below the best E seen, the servo flies back to where that was.
pub const RETURN_MARGIN: f64 = 0.01;
/// Most seconds the refinement may take.
pub const MAX_REFINE_S: f64 = 10.0;
/// Most seconds spent flying back to the best view.
pub const MAX_RETURN_S: f64 = 4.0;

/// The servo strategy.
pub struct Servo {
    params: SearchParams,
    stage: Stage,
    plan: Option<(Move, f64)>,
    plans: u32,
    settled_for: f64,
    servo_time: f64,
    recent: Vec<f64>,
    counts: Vec<usize>,
    best: Option<(f64, Pose)>,
    returned: bool,
    probed: bool,
    mirror: Option<f64>,
    brake: Brake,
    refine_time: f64,
}

impl Servo {
    /// A servo search with the profile's tau and simplex settings.
    pub fn new(params: SearchParams) -> Servo {
        Servo {
            params,
            stage: Stage::Servoing,
            plan: None,
            plans: 0,
            settled_for: 0.0,
            servo_time: 0.0,
            recent: Vec::new(),
            counts: Vec::new(),
            best: None,
            returned: false,
            probed: false,
            mirror: None,
            brake: Brake::default(),
            refine_time: 0.0,
        }
    }

    /// Settled at a view with E `e`: first look at the mirrored view once if this one is
    /// not excellent, since what lies beyond the frame's edge may make the other side
    /// better and only a look can tell; then capture or refine.
    fn finish(&mut self, view: &View, e: f64) -> Decision {
        match self.mirror.filter(|_| !self.probed && e < PROBE_BELOW) {
            Some(turn) => {
                self.probed = true;
                self.stage = Stage::Probing(Box::new(Probe {
                    fly: FlyTo::turn(view.pose, view.pose.yaw_deg + turn),
                    back: view.pose,
                    e_here: e,
                    seen: Vec::new(),
                    planned: f64::NEG_INFINITY,
                    spent: 0.0,
                }));
                Decision::HOVER
            }
            None => self.conclude(e),
        }
    }

    /// Settled at a view with E `e` and nothing more to look at: capture if it is above
    /// tau, else refine on E itself.
    fn conclude(&mut self, e: f64) -> Decision {
        if e >= self.params.tau {
            self.stage = Stage::Done;
            Decision::DONE
        } else {
            self.stage = Stage::Refining(Box::new(self.refinement()));
            Decision::HOVER
        }
    }

    fn refinement(&self) -> Simplex {
        let mut p = self.params;
        p.intervals = [0.25, 0.3, 5.0, 0.3];
        p.max_evaluations = 8;
        p.average_frames = 4;
        Simplex::new(p)
    }
}

/// How far one plan may move from `view`'s pose: altitude kept inside the geofence, with
/// its margin.
fn plan_limits(view: &View) -> MoveLimits {
    let m = crate::drone::TARGET_MARGIN_M;
    MoveLimits::at(view, (view.fence.lo[2] + m, view.fence.hi[2] - m))
}

impl Strategy for Servo {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Servo
    }

    fn reset(&mut self) {
        *self = Servo::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        if let Some(layout) = view.layout {
            if !layout.subjects.is_empty() {
                self.recent.push(view.score.e);
                if self.recent.len() > RECENT {
                    self.recent.remove(0);
                }
                // The best view is judged on a few frames, not one: a single frame's E
                // jumps with the detector's noise, and flying back to such a peak is
                // flying back to nothing.
                if self.recent.len() == RECENT {
                    let e = self.recent.iter().sum::<f64>() / RECENT as f64;
                    if self.best.is_none_or(|(b, _)| e > b) {
                        self.best = Some((e, view.pose));
                    }
                }
            }
        }
        match &mut self.stage {
            Stage::Servoing => {
                self.servo_time += view.dt;
                if let Some(layout) = view.layout {
                    let n = layout.subjects.len();
                    let usual = self.counts.iter().copied().max().unwrap_or(n);
                    self.counts.push(n);
                    if self.counts.len() > COUNT_MEMORY {
                        self.counts.remove(0);
                    }
                    if n < usual {
                        // A subject missed for a frame (a detector flicker): do not plan
                        // a big move on a view that is not really there; hold still.
                        self.plan = None;
                    } else {
                        let limits = plan_limits(view);
                        let coarse = self.plans.is_multiple_of(COARSE_EVERY);
                        let warm = self.plan.map(|p| p.0);
                        let (mv, value) =
                            predict::plan(layout, view.style, &view.camera, limits, warm, coarse);
                        let stay = predict::value(layout, view.style, &view.camera, [0.0; 4]);
                        // A flat optimum under noisy detections: not worth flying.
                        let mv = if value - stay < MIN_GAIN {
                            [0.0; 4]
                        } else {
                            view.move_inside(mv)
                        };
                        self.plan = Some((mv, value));
                        self.plans += 1;
                    }
                    self.mirror = predict::mirror_turn(layout, view.style, &view.camera);
                }
                let mv = self.plan.map(|p| p.0).unwrap_or([0.0; 4]);
                let active = [0, 1, 2, 3].map(|i| mv[i].abs() > DEADBAND[i]);
                let speed = view.velocity[0]
                    .hypot(view.velocity[1])
                    .hypot(view.velocity[2]);
                // A small turn (following a subject who strolls) keeps the view: it does
                // not count against holding still.
                let following = active[2] && mv[2].abs() <= FOLLOW_TURN_DEG;
                let moving = active[0] || active[1] || active[3] || (active[2] && !following);
                if !moving && speed < HOLDING_SPEED {
                    self.settled_for += view.dt;
                } else {
                    self.settled_for = 0.0;
                }
                // Buffeted by wind the drone may never hold still, yet pass through views
                // above tau again and again: a run of such frames is good enough.
                let steady_above = self.recent.len() == RECENT
                    && self.servo_time >= BUFFETED_AFTER_S
                    && self.recent.iter().all(|e| *e >= self.params.tau);
                if steady_above {
                    let e = self.recent.iter().sum::<f64>() / RECENT as f64;
                    return self.finish(view, e);
                }
                let settled = self.settled_for >= SETTLE_S || self.servo_time >= MAX_SERVO_S;
                if settled && !self.recent.is_empty() {
                    let e = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
                    let better = self
                        .best
                        .filter(|(b, _)| *b > e + RETURN_MARGIN && *b >= self.params.tau);
                    if let Some((_, pose)) = better.filter(|_| !self.returned) {
                        // The view was better on the way: go back there and take it.
                        self.stage = Stage::Returning(FlyTo::new(pose, false), 0.0, None);
                        return Decision::HOVER;
                    }
                    return self.finish(view, e);
                }
                Decision {
                    stick: self.brake.apply(stick_for(mv, view, active), view, active),
                    converged: false,
                }
            }
            Stage::Probing(probe) => {
                probe.spent += view.dt;
                let lost = view.layout.is_some_and(|l| l.subjects.is_empty());
                let (stick, _) = probe.fly.step(view);
                // Only the heading matters for a look: it need not wait for the drone to
                // stop drifting.
                let turned =
                    wrap_deg(probe.fly.target.yaw_deg - view.pose.yaw_deg).abs() <= TOLERANCE[2];
                if let Some(layout) = view.layout.filter(|_| turned || !probe.seen.is_empty()) {
                    probe.seen.push(view.score.e);
                    if probe.seen.len() == RECENT && !layout.subjects.is_empty() {
                        // What the servo could make of this side, now that it is in view.
                        let (_, planned) = predict::plan(
                            layout,
                            view.style,
                            &view.camera,
                            plan_limits(view),
                            None,
                            true,
                        );
                        probe.planned = planned;
                    }
                }
                if probe.seen.len() >= RECENT {
                    let seen = probe.seen.iter().sum::<f64>() / probe.seen.len() as f64;
                    if seen.max(probe.planned) > probe.e_here + RETURN_MARGIN {
                        // Better on the other side, as seen or as planned from what is
                        // now in view: servo on from here. Should it end worse, the
                        // return to the best view seen brings the drone back.
                        self.settled_for = 0.0;
                        self.servo_time = 0.0;
                        self.plan = None;
                        self.stage = Stage::Servoing;
                        return Decision::HOVER;
                    }
                }
                if lost {
                    // The subject went out of view on the way: no photo from a look. The
                    // servo (and the flight core's lost-subject search) takes over.
                    self.settled_for = 0.0;
                    self.plan = None;
                    self.stage = Stage::Servoing;
                    return Decision::HOVER;
                }
                if probe.seen.len() >= RECENT || probe.spent > MAX_PROBE_S {
                    let (back, e) = (probe.back, probe.e_here);
                    let fly = FlyTo::turn(view.pose, back.yaw_deg);
                    self.stage = Stage::Returning(fly, 0.0, Some(e));
                    return Decision::HOVER;
                }
                Decision::fly(stick)
            }
            Stage::Returning(f, spent, then) => {
                let then = *then;
                let (stick, arrived) = f.step(view);
                *spent += view.dt;
                if arrived {
                    return match then {
                        Some(e) => self.conclude(e),
                        None => {
                            self.stage = Stage::Done;
                            Decision::DONE
                        }
                    };
                }
                if *spent > MAX_RETURN_S {
                    // In gusts the drone may never settle there: servo on from here, and
                    // do not try to return again.
                    self.returned = true;
                    self.settled_for = 0.0;
                    self.servo_time = 0.0;
                    self.stage = Stage::Servoing;
                    return Decision::HOVER;
                }
                Decision::fly(stick)
            }
            Stage::Refining(simplex) => {
                self.refine_time += view.dt;
                let d = simplex.step(view);
                // A short refinement: in gusts a vertex may never settle, so it has a budget.
                if d.converged || self.refine_time > MAX_REFINE_S {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                d
            }
            Stage::Done => Decision::DONE,
        }
    }

    fn display(&self) -> StrategyDisplay {
        match &self.stage {
            Stage::Refining(s) => {
                let mut d = s.display();
                d.operation = format!("refining: {}", d.operation);
                d.best = self.best;
                d
            }
            other => StrategyDisplay {
                operation: match other {
                    Stage::Done => "converged".into(),
                    Stage::Returning(..) => "returning to the best view".into(),
                    Stage::Probing(..) => "looking at the mirrored view".into(),
                    _ => "servoing".into(),
                },
                iteration: self.plans,
                best: self.best,
                plan: self.plan,
                ..StrategyDisplay::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
    use crate::drone::Fence;
    use crate::finder::CameraModel;

    const W: f64 = 1280.0;
    const H: f64 = 720.0;

    /// A world seen from a fixed point: a subject at bearing `SUBJECT_DEG`, and far
    /// horizontal edges, each over a span of bearings at one image row. Only turning
    /// changes the view, which is all a look at the mirrored view does.
    struct World {
        edges: Vec<(f64, f64, f64)>,
    }

    const SUBJECT_DEG: f64 = 15.0;

    impl World {
        fn layout(&self, cam: &CameraModel, yaw: f64) -> Layout {
            let x = |bearing: f64| W / 2.0 + cam.focal * (bearing - yaw).to_radians().tan();
            let half = (W / 2.0 / cam.focal).atan().to_degrees();
            // A body box with 0.10 of the frame (a region-size peak) and its face on the
            // upper third row.
            let ax = x(SUBJECT_DEG);
            let mut subject = Subject::boxed(Rect::new(ax - 128.0, 210.0, 256.0, 360.0));
            subject.anchor = Some(Point::new(ax, H / 3.0));
            let lines = self
                .edges
                .iter()
                .filter_map(|&(from, to, v)| {
                    let (a, b) = (from.max(yaw - half + 0.5), to.min(yaw + half - 0.5));
                    (b - a > 2.0).then(|| Segment::new(x(a), v * H, x(b), v * H))
                })
                .collect();
            Layout {
                width: W,
                height: H,
                subjects: vec![subject],
                lines,
            }
        }
    }

    /// Flies the servo in `world` from heading 0 until it converges: the headings flown
    /// and the E at the end.
    fn fly(world: &World) -> (Vec<f64>, f64) {
        let style = Style::builtin("single-thirds").unwrap();
        let cam = CameraModel::new(W, H, 80.0);
        let mut servo = Servo::new(SearchParams::default());
        let mut yaw = 0.0;
        let mut headings = Vec::new();
        for tick in 0..30 * 40 {
            let layout = world.layout(&cam, yaw);
            let sc = score(&layout, &style);
            let view = View {
                t: tick as f64 / 30.0,
                dt: 1.0 / 30.0,
                layout: Some(&layout),
                score: sc,
                style: &style,
                pose: Pose {
                    yaw_deg: yaw,
                    ..Pose::default()
                },
                velocity: [0.0; 3],
                camera: cam,
                top_speed: 2.0,
                max_climb: 0.7,
                max_yaw_rate: 90.0,
                fence: Fence::new(None, 10.0, 30.0),
            };
            let d = servo.step(&view);
            if d.converged {
                return (headings, sc.e);
            }
            yaw += d.stick.yaw * 90.0 / 30.0;
            headings.push(yaw);
        }
        panic!("no convergence in 40 s; headings {headings:?}");
    }

    /// E at heading 0.
    fn first_view(world: &World) -> f64 {
        let style = Style::builtin("single-thirds").unwrap();
        score(&world.layout(&CameraModel::new(W, H, 80.0), 0.0), &style).e
    }

    /// An edge off the third row where the drone first looks, so that the view there is
    /// good (E above tau) but not excellent.
    const HERE: (f64, f64, f64) = (-45.0, 5.0, 0.42);

    #[test]
    fn a_good_view_is_compared_with_its_mirror_and_the_better_side_is_taken() {
        // Beyond the right edge of the first view, an edge on the third row: the
        // mirrored view (the subject on the left third) sees it and is better.
        let better = World {
            edges: vec![HERE, (45.0, 90.0, 1.0 / 3.0)],
        };
        let (headings, e) = fly(&better);
        let turn = 2.0 * SUBJECT_DEG;
        let last = *headings.last().unwrap();
        assert!((last - turn).abs() < 3.0, "ended at {last}, not the mirror");
        let here = first_view(&better);
        assert!((0.95..PROBE_BELOW).contains(&here), "E here {here}");
        assert!(e > here + RETURN_MARGIN, "E {e} against {here} here");
        // Beyond the edge, an edge across the middle: the mirrored view is worse, and the
        // servo goes back to take the first one.
        let worse = World {
            edges: vec![HERE, (45.0, 90.0, 0.5)],
        };
        let (headings, e) = fly(&worse);
        let furthest = headings.iter().copied().fold(f64::MIN, f64::max);
        let last = *headings.last().unwrap();
        assert!(furthest > turn - 3.0, "it did not look: at most {furthest}");
        assert!(last.abs() < 3.0, "it did not come back: at {last}");
        assert!((e - first_view(&worse)).abs() < 0.005, "E {e}");
    }

    #[test]
    fn an_excellent_view_is_captured_without_a_look() {
        let world = World {
            edges: vec![(-45.0, 90.0, 1.0 / 3.0)],
        };
        let (headings, e) = fly(&world);
        let furthest = headings.iter().map(|h| h.abs()).fold(0.0, f64::max);
        assert!(furthest < 3.0, "turned {furthest} degrees");
        assert!(e >= PROBE_BELOW, "E {e}");
    }
}
