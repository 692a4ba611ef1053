use super::*;
use crate::drone::FlightState;
use crate::proto::mavlink_ftp::{FtpError, Opcode, Packet};

const GCS: (u8, u8) = (255, 190);

fn tel() -> Telemetry {
    Telemetry {
        t: 1.0,
        state: FlightState::Flying,
        altitude: 2.0,
        roll_deg: 3.0,
        pitch_deg: 5.0,
        yaw_deg: 90.0,
        velocity: [0.0; 3],
        battery: 90.0,
        position: Some([1.0, 2.0, 2.0]),
        gps: None,
        vehicle: None,
        health: Default::default(),
    }
}

fn long(command: MavCmd, p: [f32; 7]) -> MavMessage {
    crate::proto::mavlink::command_long(command, p, (1, CAMERA_COMPONENT), 0)
}

fn result_of(out: &[MavMessage]) -> MavResult {
    match out.first() {
        Some(MavMessage::COMMAND_ACK(a)) => a.result,
        other => panic!("no acknowledgement first: {other:?}"),
    }
}

fn capture(cam: &mut Camera, sequence: f32) -> Vec<MavMessage> {
    let cmd = long(
        MavCmd::MAV_CMD_IMAGE_START_CAPTURE,
        [0.0, 0.0, 1.0, sequence, 0.0, 0.0, 0.0],
    );
    cam.handle(&cmd, GCS, 10, 0.0)
}

fn taken() -> Taken {
    Taken {
        time_boot_ms: 1234,
        time_utc_us: 1_700_000_000_000_000,
        tel: tel(),
    }
}

#[test]
fn it_beats_once_a_second_as_a_camera() {
    let mut cam = Camera::new(CameraSpec::default());
    let beats = (0..300)
        .filter_map(|i| cam.heartbeat(i as f64 * 0.01))
        .collect::<Vec<_>>();
    assert_eq!(beats.len(), 3);
    let MavMessage::HEARTBEAT(hb) = &beats[0] else {
        panic!()
    };
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_CAMERA);
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_INVALID);
}

#[test]
fn camera_information_by_request_message_and_by_the_old_command() {
    let mut cam = Camera::new(CameraSpec::default());
    #[allow(deprecated)]
    for cmd in [
        long(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [259.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        long(
            MavCmd::MAV_CMD_REQUEST_CAMERA_INFORMATION,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
    ] {
        let out = cam.handle(&cmd, GCS, 10, 0.0);
        assert_eq!(result_of(&out), MavResult::MAV_RESULT_ACCEPTED);
        let Some(MavMessage::CAMERA_INFORMATION(info)) = out.get(1) else {
            panic!("{out:?}")
        };
        assert_eq!((info.resolution_h, info.resolution_v), (4000, 2250));
        assert_eq!(info.flags, CameraCapFlags::CAMERA_CAP_FLAGS_CAPTURE_IMAGE);
        let optics = Optics {
            focal_mm: info.focal_length,
            sensor_w_mm: info.sensor_size_h,
            sensor_h_mm: info.sensor_size_v,
        };
        // The simulator's field of view, from the optics it reports.
        assert!((optics.hfov_deg().unwrap() - 80.0).abs() < 0.01);
        assert!(info.vendor_name.starts_with(b"skyframe\0"));
    }
    #[allow(deprecated)]
    for (cmd, id) in [
        (MavCmd::MAV_CMD_REQUEST_CAMERA_SETTINGS, 260),
        (MavCmd::MAV_CMD_REQUEST_CAMERA_CAPTURE_STATUS, 262),
        (MavCmd::MAV_CMD_REQUEST_STORAGE_INFORMATION, 261),
    ] {
        let old = cam.handle(
            &long(cmd, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            GCS,
            10,
            0.0,
        );
        let new = cam.handle(
            &long(
                MavCmd::MAV_CMD_REQUEST_MESSAGE,
                [id as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            GCS,
            10,
            0.0,
        );
        // Each acknowledges its own command, then the same message.
        assert_eq!(result_of(&old), MavResult::MAV_RESULT_ACCEPTED);
        // (Compared as text: the unknown card speeds are NaN.)
        assert_eq!(
            format!("{:?}", &old[1..]),
            format!("{:?}", &new[1..]),
            "{cmd:?}"
        );
        assert_eq!(new.len(), 2, "{new:?}");
    }
}

#[test]
fn what_it_does_not_have_or_do_is_unsupported() {
    let mut cam = Camera::new(CameraSpec::default());
    for p1 in [0.0, 269.0, f32::NAN, -5.0, 1e12] {
        let out = cam.handle(
            &long(
                MavCmd::MAV_CMD_REQUEST_MESSAGE,
                [p1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            GCS,
            0,
            0.0,
        );
        assert_eq!(out.len(), 1);
        assert_eq!(result_of(&out), MavResult::MAV_RESULT_UNSUPPORTED, "{p1}");
    }
    let out = cam.handle(
        &long(MavCmd::MAV_CMD_VIDEO_START_CAPTURE, [0.0; 7]),
        GCS,
        0,
        0.0,
    );
    assert_eq!(result_of(&out), MavResult::MAV_RESULT_UNSUPPORTED);
    // Interval capture is not built.
    let out = cam.handle(
        &long(
            MavCmd::MAV_CMD_IMAGE_START_CAPTURE,
            [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        GCS,
        0,
        0.0,
    );
    assert_eq!(result_of(&out), MavResult::MAV_RESULT_UNSUPPORTED);
    assert!(cam.take_orders().is_empty());
}

#[test]
fn a_capture_is_taken_once_per_sequence_number_and_told_with_its_file() {
    let mut cam = Camera::new(CameraSpec::default());
    assert_eq!(
        result_of(&capture(&mut cam, 1.0)),
        MavResult::MAV_RESULT_ACCEPTED
    );
    // The same command again (its acknowledgement lost): accepted, no second image.
    assert_eq!(
        result_of(&capture(&mut cam, 1.0)),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let orders = cam.take_orders();
    assert_eq!(orders.len(), 1);
    assert_eq!(orders[0].index, 0);
    let told = cam.developed(orders[0], &taken(), Ok(vec![0xff, 0xd8, 1, 2, 3]));
    let MavMessage::CAMERA_IMAGE_CAPTURED(c) = told else {
        panic!()
    };
    assert_eq!(
        (c.image_index, c.capture_result),
        (0, MavBool::MAV_BOOL_TRUE)
    );
    assert_eq!((c.time_boot_ms, c.time_utc), (1234, 1_700_000_000_000_000));
    let url = FileUrl::parse(c.file_url.to_str().unwrap()).unwrap();
    assert_eq!(url.component, Some(CAMERA_COMPONENT));
    assert_eq!(url.path, "/DCIM/IMG_0000.jpg");
    assert_eq!(c.relative_alt, 2000);
    let fix = geo_of([1.0, 2.0, 2.0]);
    assert_eq!(c.lat, (fix.lat_deg * 1e7).round() as i32);
    // A stabilised camera: level, looking down by its tilt, turned with the vehicle.
    assert_eq!(c.q, quaternion(0.0, -8.0, 90.0));
    // The next capture is the next index; asked again by index, the first is repeated.
    assert_eq!(
        result_of(&capture(&mut cam, 2.0)),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(cam.take_orders()[0].index, 1);
    let again = cam.handle(
        &long(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [263.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        GCS,
        0,
        0.0,
    );
    assert!(matches!(&again[1], MavMessage::CAMERA_IMAGE_CAPTURED(x) if x.image_index == 0));
}

#[test]
fn a_body_mounted_camera_tilts_with_the_body_and_a_failed_still_is_told_as_failed() {
    let spec = CameraSpec {
        mount: Mount::Body,
        ..CameraSpec::default()
    };
    let mut cam = Camera::new(spec);
    capture(&mut cam, 0.0);
    let order = cam.take_orders()[0];
    let MavMessage::CAMERA_IMAGE_CAPTURED(c) =
        cam.developed(order, &taken(), Err(still::StillError::NoFrame))
    else {
        panic!()
    };
    assert_eq!(c.q, quaternion(3.0, -13.0, 90.0));
    assert_eq!(c.capture_result, MavBool::MAV_BOOL_FALSE);
    assert!(c.file_url.to_str().unwrap().is_empty());
}

#[test]
fn captures_beyond_those_in_hand_are_refused_for_now() {
    let mut cam = Camera::new(CameraSpec::default());
    for s in 1..=MAX_IN_HAND {
        assert_eq!(
            result_of(&capture(&mut cam, s as f32)),
            MavResult::MAV_RESULT_ACCEPTED
        );
    }
    assert_eq!(
        result_of(&capture(&mut cam, 99.0)),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
}

/// The camera's FTP replies to `req`.
fn ftp(cam: &mut Camera, req: &Packet, now: f64) -> Vec<Packet> {
    let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: 1,
        target_component: CAMERA_COMPONENT,
        payload: req.encode(),
    });
    cam.handle(&msg, GCS, 0, now)
        .into_iter()
        .map(|m| match m {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => {
                assert_eq!((f.target_system, f.target_component), GCS);
                Packet::parse(&f.payload).unwrap()
            }
            other => panic!("{other:?}"),
        })
        .collect()
}

fn request(op: Opcode, seq: u16, offset: u32, data: &[u8]) -> Packet {
    Packet {
        seq,
        opcode: op.byte(),
        offset,
        data: data.to_vec(),
        ..Packet::default()
    }
}

fn with_file(bytes: Vec<u8>) -> Camera {
    let mut cam = Camera::new(CameraSpec::default());
    capture(&mut cam, 0.0);
    let order = cam.take_orders()[0];
    cam.developed(order, &taken(), Ok(bytes));
    cam
}

#[test]
fn ftp_lists_the_card_and_ends_each_listing_with_eof() {
    let mut cam = with_file(vec![7; 1000]);
    let root = ftp(&mut cam, &request(Opcode::ListDirectory, 1, 0, b"/\0"), 0.0);
    assert_eq!(root[0].op(), Some(Opcode::Ack));
    assert_eq!(root[0].seq, 2);
    assert_eq!(root[0].data, b"DDCIM\0");
    let dcim = ftp(
        &mut cam,
        &request(Opcode::ListDirectory, 3, 0, b"/DCIM\0"),
        0.0,
    );
    assert_eq!(dcim[0].data, b"FIMG_0000.jpg\t1000\0");
    let end = ftp(
        &mut cam,
        &request(Opcode::ListDirectory, 5, 1, b"/DCIM/\0"),
        0.0,
    );
    assert_eq!(end[0].nak_error(), Some(FtpError::Eof));
    let none = ftp(
        &mut cam,
        &request(Opcode::ListDirectory, 7, 0, b"/nope\0"),
        0.0,
    );
    assert_eq!(none[0].nak_error(), Some(FtpError::FileNotFound));
}

#[test]
fn ftp_reads_a_file_whole_by_packets_and_by_bursts() {
    let bytes: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
    let mut cam = with_file(bytes.clone());
    let missing = ftp(
        &mut cam,
        &request(Opcode::OpenFileRo, 1, 0, b"/DCIM/IMG_0009.jpg\0"),
        0.0,
    );
    assert_eq!(missing[0].nak_error(), Some(FtpError::FileNotFound));
    let open = ftp(
        &mut cam,
        &request(Opcode::OpenFileRo, 1, 0, b"/DCIM/IMG_0000.jpg\0"),
        0.0,
    );
    assert_eq!(open[0].op(), Some(Opcode::Ack));
    assert_eq!(open[0].data, 100_000u32.to_le_bytes());
    // Another client cannot open while the session is busy.
    let busy = ftp(
        &mut cam,
        &request(Opcode::OpenFileRo, 1, 0, b"/DCIM/IMG_0000.jpg\0"),
        1.0,
    );
    assert_eq!(busy[0].nak_error(), Some(FtpError::NoSessionsAvailable));
    // Packet by packet.
    let mut got = Vec::new();
    while got.len() < bytes.len() {
        let want = 239.min(bytes.len() - got.len());
        let r = ftp(
            &mut cam,
            &request(Opcode::ReadFile, 9, got.len() as u32, &vec![0; want]),
            1.0,
        );
        assert_eq!(
            (r[0].op(), r[0].offset as usize),
            (Some(Opcode::Ack), got.len())
        );
        got.extend_from_slice(&r[0].data);
    }
    assert_eq!(got, bytes);
    let past = ftp(
        &mut cam,
        &request(Opcode::ReadFile, 9, 100_000, &[0; 239]),
        1.0,
    );
    assert_eq!(past[0].nak_error(), Some(FtpError::Eof));
    // In bursts: each ends with burst_complete, the last at the end of the file.
    let mut got = Vec::new();
    let mut bursts = 0;
    while got.len() < bytes.len() {
        let r = ftp(
            &mut cam,
            &request(Opcode::BurstReadFile, 20, got.len() as u32, &[0; 239]),
            1.0,
        );
        bursts += 1;
        for (i, p) in r.iter().enumerate() {
            assert_eq!(p.offset as usize, got.len());
            assert_eq!(p.seq, 21 + i as u16);
            assert_eq!(p.burst_complete, i == r.len() - 1);
            got.extend_from_slice(&p.data);
        }
    }
    assert_eq!(got, bytes);
    assert_eq!(
        bursts,
        100_000usize.div_ceil(239).div_ceil(ftp::BURST_PACKETS)
    );
    let wrong = Packet {
        session: 3,
        ..request(Opcode::ReadFile, 30, 0, &[0; 10])
    };
    assert_eq!(
        ftp(&mut cam, &wrong, 1.0)[0].nak_error(),
        Some(FtpError::InvalidSession)
    );
    let end = ftp(
        &mut cam,
        &request(Opcode::TerminateSession, 31, 0, &[]),
        1.0,
    );
    assert_eq!(end[0].op(), Some(Opcode::Ack));
    let again = ftp(
        &mut cam,
        &request(Opcode::TerminateSession, 32, 0, &[]),
        1.0,
    );
    assert_eq!(again[0].nak_error(), Some(FtpError::InvalidSession));
    let read = ftp(&mut cam, &request(Opcode::ReadFile, 33, 0, &[0; 10]), 1.0);
    assert_eq!(read[0].nak_error(), Some(FtpError::InvalidSession));
}

#[test]
fn a_session_left_idle_gives_way_and_reset_closes_it() {
    let mut cam = with_file(vec![1; 10]);
    let open = |cam: &mut Camera, now| {
        ftp(
            cam,
            &request(Opcode::OpenFileRo, 1, 0, b"/DCIM/IMG_0000.jpg\0"),
            now,
        )[0]
        .op()
    };
    assert_eq!(open(&mut cam, 0.0), Some(Opcode::Ack));
    assert_eq!(open(&mut cam, 1.0), Some(Opcode::Nak));
    assert_eq!(open(&mut cam, 1.0 + ftp::SESSION_IDLE_S), Some(Opcode::Ack));
    let reset = ftp(&mut cam, &request(Opcode::ResetSessions, 2, 0, &[]), 5.0);
    assert_eq!(reset[0].op(), Some(Opcode::Ack));
    assert_eq!(open(&mut cam, 5.0), Some(Opcode::Ack));
}

#[test]
fn ftp_refuses_what_it_does_not_do_and_a_size_that_lies() {
    let mut cam = with_file(vec![1; 10]);
    for op in [16u8, 6, 7, 8, 14, 128, 129, 200] {
        let req = Packet {
            opcode: op,
            seq: 4,
            ..Packet::default()
        };
        let r = ftp(&mut cam, &req, 0.0);
        assert_eq!(r[0].nak_error(), Some(FtpError::UnknownCommand), "{op}");
        assert_eq!((r[0].req_opcode, r[0].seq), (op, 5));
    }
    let mut raw = request(Opcode::ListDirectory, 8, 0, b"/").encode();
    raw[4] = 250;
    let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: 1,
        target_component: CAMERA_COMPONENT,
        payload: raw,
    });
    let out = cam.handle(&msg, GCS, 0, 0.0);
    let MavMessage::FILE_TRANSFER_PROTOCOL(f) = &out[0] else {
        panic!()
    };
    let r = Packet::parse(&f.payload).unwrap();
    assert_eq!((r.nak_error(), r.seq), (Some(FtpError::InvalidDataSize), 9));
}

#[test]
fn pointed_by_the_gimbal_its_attitude_follows_and_a_nan_changes_nothing() {
    let mut cam = Camera::new(CameraSpec::default());
    cam.point(30.0);
    assert_eq!(cam.attitude(&tel()).1, -30.0);
    cam.point(f64::NAN);
    assert_eq!(cam.attitude(&tel()).1, -30.0);
}
