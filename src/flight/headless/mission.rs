//! The headless mission: arm, take off, auto view finding until the photos are taken or
//! the time is up, land; every decision taken from the Snapshot of the tick.

use super::{final_report, report, CaptureNote, HeadlessOptions, TAKEOFF_S};
use crate::compose::ScoreReport;
use crate::drone::Pose;
use crate::flight::drive::Driver;
use crate::flight::{Intent, Mode, Phase, Snapshot};

/// Where the search ended: its phase, the pose and the score then.
pub(super) struct Ending {
    pub(super) phase: Phase,
    pub(super) pose: Pose,
    pub(super) score: Option<ScoreReport>,
}

impl Ending {
    fn of(snap: &Snapshot, phase: Phase) -> Ending {
        Ending {
            phase,
            pose: snap.pose,
            score: final_report(snap),
        }
    }
}

/// What the mission has done so far.
pub(super) struct Mission<'o> {
    opts: &'o HeadlessOptions,
    pub(super) start: [f64; 4],
    pub(super) start_score: Option<ScoreReport>,
    pub(super) captures: Vec<CaptureNote>,
    pub(super) ending: Option<Ending>,
    takeoff_by: f64,
    landing_s: f64,
    landing_by: Option<f64>,
    /// When auto was asked for (once): refused, the mission lands.
    auto_asked: Option<f64>,
}

impl<'o> Mission<'o> {
    /// A mission that has just asked for the take-off, on `driver`.
    pub(super) fn new(opts: &'o HeadlessOptions, driver: &mut Driver<'_>) -> Mission<'o> {
        Mission {
            opts,
            start: [0.0; 4],
            start_score: None,
            captures: Vec::new(),
            ending: None,
            takeoff_by: driver.snapshot().t + TAKEOFF_S,
            landing_s: driver.core().failsafe().landing_give_up_s,
            landing_by: None,
            auto_asked: None,
        }
    }

    /// Lands now, the search having ended at `snap` in `phase`.
    fn land(&mut self, driver: &mut Driver<'_>, snap: &Snapshot, phase: Phase) {
        self.ending = Some(Ending::of(snap, phase));
        driver.give(Intent::Land);
        self.landing_by = Some(snap.t + self.landing_s);
    }

    /// Decides after the tick that published `snap`; true once the mission is over.
    pub(super) fn after(&mut self, driver: &mut Driver<'_>, snap: &Snapshot) -> bool {
        let now = snap.t;
        match snap.mode {
            Mode::Manual if snap.auto_started.is_none() && self.auto_asked.is_none() => {
                self.start = snap.pose.to_array();
                self.start_score = report(snap.layout.as_ref(), &snap.style, snap.score);
                driver.give(Intent::StartAuto);
                self.auto_asked = Some(now);
            }
            // Auto was refused (the link is lost, the battery critical, the vehicle's
            // autopilot has control): nobody is here to fly, so the mission lands.
            Mode::Manual if snap.auto_started.is_none() && self.landing_by.is_none() => {
                self.land(driver, snap, snap.phase);
            }
            Mode::Auto => self.in_auto(driver, snap),
            // A failsafe took auto away (link, vision, battery, geofence): no operator is
            // here to take over, so the mission ends with a landing.
            m if snap.auto_started.is_some() && self.landing_by.is_none() && m.airborne() => {
                self.ending = Some(Ending::of(snap, snap.phase));
                if m != Mode::Landing {
                    driver.give(Intent::Land);
                }
                self.landing_by = Some(now + self.landing_s);
            }
            Mode::Armed | Mode::Disarmed | Mode::Emergency
                if snap.auto_started.is_some() || self.landing_by.is_some() =>
            {
                return true
            }
            _ => {}
        }
        if self.landing_by.is_some() && !self.opts.look_while_landing {
            driver.stop_looking();
        }
        if self.landing_by.is_some_and(|d| now > d) {
            return true;
        }
        if snap.auto_started.is_none() && now > self.takeoff_by && self.landing_by.is_none() {
            // Never got to auto: land if it is up at all, else stop here.
            if !snap.mode.airborne() {
                return true;
            }
            self.land(driver, snap, snap.phase);
        }
        false
    }

    /// In auto: notes each photo, and lands once they are all taken or time is up.
    fn in_auto(&mut self, driver: &mut Driver<'_>, snap: &Snapshot) {
        let now = snap.t;
        let started = snap.auto_started.unwrap_or(now);
        if snap.shots > self.captures.len() {
            self.captures.push(CaptureNote {
                t_s: now - started,
                e: snap.captured.as_ref().map_or(snap.score.e, |c| c.0.e),
                subjects: snap.captured.as_ref().map_or(0, |c| c.1.subjects.len()),
            });
        }
        let captured = snap.shots >= self.opts.captures.max(1) as usize;
        if captured || now - started >= self.opts.max_time {
            let phase = if captured {
                Phase::Converged
            } else {
                snap.phase
            };
            self.land(driver, snap, phase);
        }
    }
}
