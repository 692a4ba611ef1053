//! The station's client of the vehicle's camera (MAVLink camera protocol v2): a still
//! asked for is MAV_CMD_IMAGE_START_CAPTURE to the camera component (one image, a
//! sequence number of its own, sent again on the same number while no COMMAND_ACK
//! comes), then the camera's CAMERA_IMAGE_CAPTURED for an image index not seen before
//! (its capture_result must be success), then its file URL downloaded over MAVLink FTP
//! (`ftp_client`). One still at a time; others wait their turn. A still that has not
//! come `STILL_BUDGET_S` after it was asked for has failed, with what it was waiting
//! for. `CameraClient` is the state machine (no sockets, no clock: time comes in);
//! `run` is the link's task that drives it.

use super::ftp_client::{Download, Step};
use super::link::{send, Conn, Shared};
use super::vehicle::STATION;
use crate::drone::{Still, StillFailure, StillResult};
use crate::link::{LinkError, STILL_BUDGET_S};
use crate::proto::mavlink::command_long;
use crate::proto::mavlink::common::*;
use crate::proto::mavlink_camera::FileUrl;
use crate::proto::mavlink_ftp::{Packet, PAYLOAD_LEN};
use parking_lot::Mutex;
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// How long the capture command waits for its COMMAND_ACK, and how often it is sent.
const ACK_WAIT_S: f64 = 1.5;
const ACK_TRIES: u32 = 3;
/// How long one FTP request waits for its reply before it is sent again.
const FTP_WAIT_S: f64 = 0.4;
/// Messages from the camera waiting for the camera task at most; more are dropped (a
/// lost FTP reply is asked for again).
pub const MAIL: usize = 4096;
/// Stills asked for and not yet begun, at most.
const QUEUED: usize = 4;
/// How often the task looks at its timeouts.
const TICK: Duration = Duration::from_millis(20);

/// What the client wants done. (A handful a still, moved once each: their size does
/// not matter, and unboxed they read as the messages they are.)
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Out {
    /// Send this message.
    Send(MavMessage),
    /// A still asked for came, or failed.
    Done(StillResult),
}

#[derive(Debug)]
enum Phase {
    /// The capture command is out: sent `tries` times, the last at `sent`; whether the
    /// camera accepted it.
    Commanding {
        tries: u32,
        sent: f64,
        accepted: bool,
    },
    /// The still's file is coming; the last request went at `sent`.
    Downloading {
        download: Download,
        sent: f64,
        to: (u8, u8),
        index: i32,
        time_utc_us: u64,
        url: String,
    },
}

#[derive(Debug)]
struct Job {
    ticket: u32,
    asked: f64,
    sequence: u32,
    phase: Phase,
}

/// The camera client: the still in hand, those waiting, and the image indexes seen.
#[derive(Debug, Default)]
pub struct CameraClient {
    job: Option<Job>,
    queue: VecDeque<(u32, f64)>,
    seen: Vec<i32>,
    sequence: u32,
    ftp_seq: u16,
}

fn failed(ticket: u32, why: String) -> Out {
    Out::Done(StillResult {
        ticket,
        outcome: Err(StillFailure(why)),
    })
}

fn ftp(to: (u8, u8), p: &Packet) -> MavMessage {
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: to.0,
        target_component: to.1,
        payload: p.encode(),
    })
}

impl CameraClient {
    /// A still asked for at `now` (s) with `ticket`; `camera` is the camera's (system,
    /// component). Refused when too many wait.
    pub fn trigger(&mut self, ticket: u32, camera: (u8, u8), now: f64) -> Vec<Out> {
        if self.queue.len() >= QUEUED {
            return vec![failed(
                ticket,
                format!("{QUEUED} stills already wait for the camera"),
            )];
        }
        self.queue.push_back((ticket, now));
        self.next(camera, now)
    }

    /// Whether a still is in hand or waiting.
    pub fn busy(&self) -> bool {
        self.job.is_some() || !self.queue.is_empty()
    }

    /// Begins the next still waiting, when none is in hand.
    fn next(&mut self, camera: (u8, u8), now: f64) -> Vec<Out> {
        if self.job.is_some() {
            return vec![];
        }
        let Some((ticket, asked)) = self.queue.pop_front() else {
            return vec![];
        };
        self.sequence += 1;
        self.job = Some(Job {
            ticket,
            asked,
            sequence: self.sequence,
            phase: Phase::Commanding {
                tries: 1,
                sent: now,
                accepted: false,
            },
        });
        vec![Out::Send(self.command(camera, 0))]
    }

    /// MAV_CMD_IMAGE_START_CAPTURE for one image, with the still's sequence number.
    fn command(&self, camera: (u8, u8), attempt: u32) -> MavMessage {
        let sequence = self.job.as_ref().map_or(0, |j| j.sequence);
        let p = [0.0, 0.0, 1.0, sequence as f32, 0.0, 0.0, 0.0];
        command_long(
            MavCmd::MAV_CMD_IMAGE_START_CAPTURE,
            p,
            camera,
            attempt.min(255) as u8,
        )
    }

    /// Ends the still in hand with `outcome`, and begins the next.
    fn finish(
        &mut self,
        camera: (u8, u8),
        outcome: Result<Still, StillFailure>,
        now: f64,
    ) -> Vec<Out> {
        let Some(job) = self.job.take() else {
            return vec![];
        };
        let mut out = vec![Out::Done(StillResult {
            ticket: job.ticket,
            outcome,
        })];
        out.extend(self.next(camera, now));
        out
    }

    fn fail(&mut self, camera: (u8, u8), why: String, now: f64) -> Vec<Out> {
        self.finish(camera, Err(StillFailure(why)), now)
    }

    /// A message from the camera (`camera`: its system and component) at `now`.
    pub fn on_message(&mut self, camera: (u8, u8), msg: &MavMessage, now: f64) -> Vec<Out> {
        match msg {
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_IMAGE_START_CAPTURE => {
                self.on_ack(camera, a.result, now)
            }
            MavMessage::CAMERA_IMAGE_CAPTURED(c) => self.on_captured(camera, c, now),
            MavMessage::FILE_TRANSFER_PROTOCOL(f)
                if matches!(f.target_system, 0) || f.target_system == STATION.0 =>
            {
                match Packet::parse(&f.payload[..PAYLOAD_LEN]) {
                    Ok(p) => self.on_ftp(camera, &p, now),
                    Err(_) => vec![],
                }
            }
            _ => vec![],
        }
    }

    fn on_ack(&mut self, camera: (u8, u8), result: MavResult, now: f64) -> Vec<Out> {
        let Some(Job {
            phase: Phase::Commanding { accepted, .. },
            ..
        }) = self.job.as_mut()
        else {
            return vec![];
        };
        match result {
            MavResult::MAV_RESULT_ACCEPTED | MavResult::MAV_RESULT_IN_PROGRESS => {
                *accepted = true;
                vec![]
            }
            other => self.fail(
                camera,
                format!("the camera refused the capture: {other:?}"),
                now,
            ),
        }
    }

    fn on_captured(
        &mut self,
        camera: (u8, u8),
        c: &CAMERA_IMAGE_CAPTURED_DATA,
        now: f64,
    ) -> Vec<Out> {
        if self.seen.contains(&c.image_index) {
            // Said again (asked for by someone, or repeated): not a new image.
            return vec![];
        }
        self.seen.push(c.image_index);
        if self.seen.len() > 256 {
            self.seen.remove(0);
        }
        if !matches!(
            self.job,
            Some(Job {
                phase: Phase::Commanding { .. },
                ..
            })
        ) {
            // Another's capture, or one after ours was given up: not ours.
            return vec![];
        }
        let index = c.image_index;
        if c.capture_result != MavBool::MAV_BOOL_TRUE {
            return self.fail(
                camera,
                format!("the camera failed the capture of image {index}"),
                now,
            );
        }
        let url = crate::link::mavlink::vehicle::printable(&c.file_url[..]);
        let Some(file) = FileUrl::parse(&url) else {
            let why = format!(
                "image {index}: the camera's file URL {url:?} is no mftp:// URL to download"
            );
            return self.fail(camera, why, now);
        };
        let to = (camera.0, file.component.unwrap_or(camera.1));
        let mut download = Download::new(&file.path, self.ftp_seq);
        let Step::Send(first) = download.start() else {
            return vec![];
        };
        self.ftp_seq = download.next_seq();
        if let Some(job) = self.job.as_mut() {
            job.phase = Phase::Downloading {
                download,
                sent: now,
                to,
                index,
                time_utc_us: c.time_utc,
                url,
            };
        }
        vec![Out::Send(ftp(to, &first))]
    }

    fn on_ftp(&mut self, camera: (u8, u8), p: &Packet, now: f64) -> Vec<Out> {
        let Some(Job {
            phase: Phase::Downloading { download, .. },
            ..
        }) = self.job.as_mut()
        else {
            return vec![];
        };
        let step = download.on_reply(p);
        self.ftp_step(camera, step, now)
    }

    fn ftp_step(&mut self, camera: (u8, u8), step: Step, now: f64) -> Vec<Out> {
        let Some(Job {
            phase:
                Phase::Downloading {
                    download,
                    sent,
                    to,
                    index,
                    time_utc_us,
                    url,
                },
            ..
        }) = self.job.as_mut()
        else {
            return vec![];
        };
        match step {
            Step::Wait => vec![],
            Step::Send(p) => {
                *sent = now;
                self.ftp_seq = download.next_seq();
                vec![Out::Send(ftp(*to, &p))]
            }
            Step::Done(jpeg) => {
                tracing::debug!(
                    "FTP download of {url}: {} bytes, {} requests, {} timeouts, {} replies dropped",
                    jpeg.len(),
                    download.requests,
                    download.timeouts,
                    download.dropped
                );
                let still = Still {
                    image_index: *index,
                    time_utc_us: *time_utc_us,
                    file_url: url.clone(),
                    jpeg,
                };
                self.finish(camera, Ok(still), now)
            }
            Step::Failed(why) => {
                let why = format!("image {index}: downloading {url}: {why}");
                self.fail(camera, why, now)
            }
        }
    }

    /// Time passed: a command or FTP request unanswered is sent again, and a still
    /// past its budget has failed.
    pub fn on_tick(&mut self, camera: (u8, u8), now: f64) -> Vec<Out> {
        let Some(job) = self.job.as_mut() else {
            return vec![];
        };
        if now - job.asked > STILL_BUDGET_S {
            let waiting = match &job.phase {
                Phase::Commanding {
                    accepted: false, ..
                } => "the camera's COMMAND_ACK".into(),
                Phase::Commanding { .. } => "CAMERA_IMAGE_CAPTURED".into(),
                Phase::Downloading { download, url, .. } => format!(
                    "{url} over FTP ({} of {} bytes)",
                    download.received(),
                    download.size().map_or("?".into(), |s| s.to_string())
                ),
            };
            let why = format!("no still within {STILL_BUDGET_S:.0} s: still waiting for {waiting}");
            return self.fail(camera, why, now);
        }
        match &mut job.phase {
            Phase::Commanding {
                tries,
                sent,
                accepted: false,
            } if now - *sent > ACK_WAIT_S => {
                if *tries >= ACK_TRIES {
                    let why = format!("no COMMAND_ACK from the camera after {ACK_TRIES} tries");
                    return self.fail(camera, why, now);
                }
                *tries += 1;
                *sent = now;
                let attempt = *tries - 1;
                vec![Out::Send(self.command(camera, attempt))]
            }
            Phase::Downloading { download, sent, .. } if now - *sent > FTP_WAIT_S => {
                let step = download.on_timeout();
                *sent = now;
                self.ftp_step(camera, step, now)
            }
            _ => vec![],
        }
    }
}

/// What the camera task shares with the link: the tickets given, the stills come, the
/// mailbox for the camera's messages and the queue of triggers.
#[derive(Debug, Default)]
pub struct CameraState {
    next_ticket: u32,
    /// Stills come (or failed) and not yet taken by the flight core.
    pub results: VecDeque<StillResult>,
    mail: Option<mpsc::Sender<MavMessage>>,
    orders: Option<mpsc::UnboundedSender<u32>>,
}

impl CameraState {
    /// Hands the camera's messages heard to its task (dropped when its mailbox is full).
    pub fn post(&mut self, mail: Vec<MavMessage>) {
        if let Some(tx) = &self.mail {
            for m in mail {
                let _ = tx.try_send(m);
            }
        }
    }

    /// A still asked for: its ticket, handed to the camera task.
    pub fn trigger(&mut self) -> Result<u32, LinkError> {
        let Some(orders) = &self.orders else {
            return Err(LinkError::Refused("the camera task is not running".into()));
        };
        self.next_ticket += 1;
        let ticket = self.next_ticket;
        orders
            .send(ticket)
            .map_err(|_| LinkError::Refused("the camera task has stopped".into()))?;
        Ok(ticket)
    }
}

/// The camera's (system, component), once both the vehicle and its camera are heard.
fn camera_of(s: &Shared) -> Option<(u8, u8)> {
    let v = &s.inbound.vehicle;
    Some((v.target?.0, v.components.camera?))
}

/// Starts the camera task on the link's runtime: its mailbox and trigger queue go into
/// the shared state.
pub(super) fn spawn(
    tasks: &crate::link::runtime::LinkTasks,
    conn: Conn,
    shared: Arc<Mutex<Shared>>,
) {
    let (mail_tx, mail) = mpsc::channel(MAIL);
    let (orders_tx, orders) = mpsc::unbounded_channel();
    {
        let mut s = shared.lock();
        s.camera.mail = Some(mail_tx);
        s.camera.orders = Some(orders_tx);
    }
    tasks.spawn(run(conn, shared, orders, mail));
}

/// The camera task: triggers, the camera's messages and the clock into the client, and
/// what it wants sent out or handed back.
async fn run(
    conn: Conn,
    shared: Arc<Mutex<Shared>>,
    mut orders: mpsc::UnboundedReceiver<u32>,
    mut mail: mpsc::Receiver<MavMessage>,
) {
    let start = Instant::now();
    let mut client = CameraClient::default();
    let mut tick = tokio::time::interval(TICK);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    enum Event {
        Order(u32),
        Mail(Box<MavMessage>),
        Tick,
    }
    loop {
        let event = tokio::select! {
            o = orders.recv() => match o {
                Some(t) => Event::Order(t),
                None => return,
            },
            m = mail.recv() => match m {
                Some(m) => Event::Mail(Box::new(m)),
                None => return,
            },
            _ = tick.tick(), if client.busy() => Event::Tick,
        };
        let camera = camera_of(&shared.lock());
        let now = start.elapsed().as_secs_f64();
        let outs = match (event, camera) {
            (Event::Order(t), Some(cam)) => client.trigger(t, cam, now),
            (Event::Order(t), None) => vec![failed(t, "no camera heard on the vehicle".into())],
            (Event::Mail(m), Some(cam)) => client.on_message(cam, &m, now),
            (Event::Mail(_), None) => vec![],
            (Event::Tick, cam) => client.on_tick(cam.unwrap_or_default(), now),
        };
        for out in outs {
            match out {
                Out::Send(m) => {
                    send(&conn, &shared, &m).await;
                }
                Out::Done(r) => {
                    match &r.outcome {
                        Ok(s) => tracing::info!(
                            ticket = r.ticket,
                            index = s.image_index,
                            bytes = s.jpeg.len(),
                            "still downloaded"
                        ),
                        Err(e) => tracing::warn!(ticket = r.ticket, "still failed: {e}"),
                    }
                    shared.lock().camera.results.push_back(r);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink_ftp::{FtpError, Opcode};

    const CAM: (u8, u8) = (1, 100);

    fn ack(result: MavResult) -> MavMessage {
        MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: MavCmd::MAV_CMD_IMAGE_START_CAPTURE,
            result,
        })
    }

    fn captured(index: i32, ok: bool, url: &str) -> MavMessage {
        MavMessage::CAMERA_IMAGE_CAPTURED(CAMERA_IMAGE_CAPTURED_DATA {
            image_index: index,
            time_utc: 1_800_000_000_000_000,
            capture_result: if ok {
                MavBool::MAV_BOOL_TRUE
            } else {
                MavBool::MAV_BOOL_FALSE
            },
            file_url: url.into(),
            ..Default::default()
        })
    }

    fn reply(p: Packet) -> MavMessage {
        ftp((STATION.0, STATION.1), &p)
    }

    fn sent_ftp(outs: &[Out]) -> Vec<(u8, Packet)> {
        outs.iter()
            .filter_map(|o| match o {
                Out::Send(MavMessage::FILE_TRANSFER_PROTOCOL(f)) => {
                    Some((f.target_component, Packet::parse(&f.payload).unwrap()))
                }
                _ => None,
            })
            .collect()
    }

    fn done(outs: &[Out]) -> Option<&StillResult> {
        outs.iter().find_map(|o| match o {
            Out::Done(r) => Some(r),
            _ => None,
        })
    }

    fn sequence_of(outs: &[Out]) -> Option<f32> {
        outs.iter().find_map(|o| match o {
            Out::Send(MavMessage::COMMAND_LONG(c))
                if c.command == MavCmd::MAV_CMD_IMAGE_START_CAPTURE =>
            {
                assert_eq!((c.target_system, c.target_component), CAM);
                assert_eq!((c.param2, c.param3), (0.0, 1.0), "one image");
                Some(c.param4)
            }
            _ => None,
        })
    }

    #[test]
    fn a_still_is_commanded_captured_and_downloaded() {
        let mut c = CameraClient::default();
        let outs = c.trigger(7, CAM, 0.0);
        assert_eq!(sequence_of(&outs), Some(1.0));
        assert!(c
            .on_message(CAM, &ack(MavResult::MAV_RESULT_ACCEPTED), 0.1)
            .is_empty());
        let outs = c.on_message(
            CAM,
            &captured(3, true, "mftp://[;comp=100]/DCIM/a.jpg"),
            0.5,
        );
        let [(comp, open)] = &sent_ftp(&outs)[..] else {
            panic!("{outs:?}")
        };
        assert_eq!(
            (*comp, open.op(), open.path()),
            (100, Some(Opcode::OpenFileRo), Some("/DCIM/a.jpg"))
        );
        let mut opened = open.ack(5u32.to_le_bytes().to_vec(), 0);
        opened.session = 1;
        let outs = c.on_message(CAM, &reply(opened), 0.6);
        let [(_, burst)] = &sent_ftp(&outs)[..] else {
            panic!("{outs:?}")
        };
        let mut data = burst.ack(b"hello".to_vec(), 0);
        data.burst_complete = true;
        let outs = c.on_message(CAM, &reply(data), 0.7);
        let [(_, close)] = &sent_ftp(&outs)[..] else {
            panic!("{outs:?}")
        };
        assert_eq!(close.op(), Some(Opcode::TerminateSession));
        let outs = c.on_message(CAM, &reply(close.ack(vec![], 0)), 0.8);
        let r = done(&outs).unwrap();
        let still = r.outcome.as_ref().unwrap();
        assert_eq!(
            (r.ticket, still.image_index, &still.jpeg[..]),
            (7, 3, &b"hello"[..])
        );
        assert!(!c.busy());
    }

    #[test]
    fn an_unanswered_command_is_sent_again_with_the_same_sequence_then_fails() {
        let mut c = CameraClient::default();
        let first = sequence_of(&c.trigger(1, CAM, 0.0));
        let again = sequence_of(&c.on_tick(CAM, 1.6));
        assert_eq!(first, again, "the same capture, not a second one");
        assert_eq!(sequence_of(&c.on_tick(CAM, 3.2)), first);
        let outs = c.on_tick(CAM, 4.8);
        let why = done(&outs).unwrap().outcome.clone().unwrap_err();
        assert!(
            why.0
                .contains("no COMMAND_ACK from the camera after 3 tries"),
            "{why}"
        );
    }

    #[test]
    fn a_refusal_a_failed_capture_and_a_bad_url_are_failures_with_the_reason() {
        let mut c = CameraClient::default();
        c.trigger(1, CAM, 0.0);
        let outs = c.on_message(CAM, &ack(MavResult::MAV_RESULT_TEMPORARILY_REJECTED), 0.1);
        let why = done(&outs).unwrap().outcome.clone().unwrap_err();
        assert!(why.0.contains("TEMPORARILY_REJECTED"), "{why}");
        c.trigger(2, CAM, 1.0);
        let outs = c.on_message(CAM, &captured(0, false, ""), 1.1);
        let why = done(&outs).unwrap().outcome.clone().unwrap_err();
        assert!(why.0.contains("failed the capture of image 0"), "{why}");
        c.trigger(3, CAM, 2.0);
        let outs = c.on_message(CAM, &captured(1, true, "http://x/a.jpg"), 2.1);
        let why = done(&outs).unwrap().outcome.clone().unwrap_err();
        assert!(why.0.contains("no mftp:// URL"), "{why}");
    }

    #[test]
    fn an_image_index_seen_before_is_not_taken_for_the_new_still() {
        let mut c = CameraClient::default();
        // Someone else's capture, heard while idle.
        assert!(c
            .on_message(CAM, &captured(5, true, "mftp:///DCIM/5.jpg"), 0.0)
            .is_empty());
        c.trigger(1, CAM, 1.0);
        assert!(c
            .on_message(CAM, &captured(5, true, "mftp:///DCIM/5.jpg"), 1.1)
            .is_empty());
        let outs = c.on_message(CAM, &captured(6, true, "mftp:///DCIM/6.jpg"), 1.2);
        let [(comp, open)] = &sent_ftp(&outs)[..] else {
            panic!("{outs:?}")
        };
        // No component in the URL: the camera's own.
        assert_eq!((*comp, open.path()), (100, Some("/DCIM/6.jpg")));
    }

    #[test]
    fn a_download_nak_and_a_silent_camera_fail_within_the_budget_and_the_next_still_begins() {
        let mut c = CameraClient::default();
        c.trigger(1, CAM, 0.0);
        let outs = c.trigger(2, CAM, 0.0);
        assert_eq!(sequence_of(&outs), None, "one still at a time");
        let outs = c.on_message(CAM, &captured(0, true, "mftp:///DCIM/0.jpg"), 0.2);
        let [(_, open)] = &sent_ftp(&outs)[..] else {
            panic!()
        };
        let outs = c.on_message(CAM, &reply(open.nak(FtpError::FileNotFound)), 0.3);
        let r = done(&outs).unwrap();
        assert_eq!(r.ticket, 1);
        let why = r.outcome.clone().unwrap_err();
        assert!(
            why.0.contains("FileNotFound") && why.0.contains("/DCIM/0.jpg"),
            "{why}"
        );
        // The second begins at once, and its camera then says nothing more.
        assert_eq!(sequence_of(&outs), Some(2.0));
        c.on_message(CAM, &ack(MavResult::MAV_RESULT_ACCEPTED), 0.4);
        let mut t = 0.4;
        let why = loop {
            t += 0.02;
            if let Some(r) = done(&c.on_tick(CAM, t)) {
                assert_eq!(r.ticket, 2);
                break r.outcome.clone().unwrap_err();
            }
            assert!(t < STILL_BUDGET_S + 1.0);
        };
        assert!(
            t > STILL_BUDGET_S && why.0.contains("CAMERA_IMAGE_CAPTURED"),
            "{t} {why}"
        );
    }

    #[test]
    fn ftp_replies_for_another_system_are_not_ours() {
        let mut c = CameraClient::default();
        c.trigger(1, CAM, 0.0);
        let outs = c.on_message(CAM, &captured(0, true, "mftp:///DCIM/0.jpg"), 0.2);
        let [(_, open)] = &sent_ftp(&outs)[..] else {
            panic!()
        };
        let other = ftp((42, 1), &open.ack(5u32.to_le_bytes().to_vec(), 0));
        assert!(c.on_message(CAM, &other, 0.3).is_empty());
        let outs = c.on_message(CAM, &reply(open.ack(5u32.to_le_bytes().to_vec(), 0)), 0.3);
        assert_eq!(sent_ftp(&outs)[0].1.op(), Some(Opcode::BurstReadFile));
    }
}
