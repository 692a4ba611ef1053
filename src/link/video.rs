//! H.264 video, decoded (links) and encoded (emulators) with OpenH264 through the
//! `openh264` crate, built from its bundled source. No codec is written here.

use crate::drone::Image;
use openh264::decoder::Decoder;
use openh264::encoder::{Encoder, EncoderConfig};
use openh264::formats::{RgbSliceU8, YUVBuffer, YUVSource};
use openh264::OpenH264API;
use parking_lot::Mutex;
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::mpsc;

use crate::link::net::SharedHealth;
use crate::link::runtime::LinkTasks;

/// A video failure.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// OpenH264 refused.
    #[error("H.264: {0}")]
    Codec(String),
}

fn codec(e: impl std::fmt::Display) -> VideoError {
    VideoError::Codec(e.to_string())
}

/// Annex-B H.264 in, BGR images out.
pub(crate) struct H264Decoder {
    dec: Decoder,
    rgb: Vec<u8>,
}

impl H264Decoder {
    /// A fresh decoder.
    pub fn new() -> Result<H264Decoder, VideoError> {
        Ok(H264Decoder {
            dec: Decoder::new().map_err(codec)?,
            rgb: Vec::new(),
        })
    }

    /// Decodes one access unit (one frame's NAL units); `None` while the decoder still
    /// waits for a key frame or more data. A corrupt unit is an error and the decoder
    /// stays usable.
    pub fn decode(&mut self, annexb: &[u8]) -> Result<Option<Image>, VideoError> {
        let Some(yuv) = self.dec.decode(annexb).map_err(codec)? else {
            return Ok(None);
        };
        let (w, h) = yuv.dimensions();
        if w == 0 || h == 0 || w > 8192 || h > 8192 {
            return Err(VideoError::Codec(format!("decoded frame of {w}x{h}")));
        }
        self.rgb.resize(w * h * 3, 0);
        yuv.write_rgb8(&mut self.rgb);
        let mut img = Image::new(w as u32, h as u32);
        for (d, s) in img.bgr.chunks_exact_mut(3).zip(self.rgb.chunks_exact(3)) {
            d[0] = s[2];
            d[1] = s[1];
            d[2] = s[0];
        }
        Ok(Some(img))
    }
}

/// Access units waiting for the decoder; a full queue holds the socket task back (and
/// the kernel's buffer then drops datagrams), never the decoder's picture order.
const QUEUED_UNITS: usize = 16;

/// A link's newest decoded frame, shared by its decoder and the `Link` methods.
pub(crate) type SharedSlot = Arc<Mutex<FrameSlot>>;

/// Starts a decoder on the link's blocking pool: access units sent to the returned
/// channel are decoded in order, each picture (stamped with the time since `started`)
/// becomes the slot's newest frame, and `health` counts frames and units that would not
/// decode. It ends when the sender is dropped, that is when the link's tasks end.
pub(crate) fn start_decoder(
    tasks: &LinkTasks,
    health: SharedHealth,
    started: Instant,
) -> (mpsc::Sender<Vec<u8>>, SharedSlot) {
    let (units, mut queue) = mpsc::channel::<Vec<u8>>(QUEUED_UNITS);
    let slot = SharedSlot::default();
    let out = slot.clone();
    tasks.spawn_blocking(move || {
        let Ok(mut decoder) = H264Decoder::new() else {
            health.lock().bad();
            return;
        };
        while let Some(unit) = queue.blocking_recv() {
            match decoder.decode(&unit) {
                Ok(Some(img)) => {
                    health.lock().frame();
                    out.lock().put(img, started.elapsed().as_secs_f64());
                }
                Ok(None) => {}
                Err(_) => health.lock().bad(),
            }
        }
    });
    (units, slot)
}

/// The newest decoded frame of a link, numbered from 1 as they come.
#[derive(Debug, Default)]
pub(crate) struct FrameSlot {
    frame: Option<crate::drone::Frame>,
    count: u64,
}

impl FrameSlot {
    /// Keeps `image`, taken at link time `t`, as the newest frame.
    pub fn put(&mut self, image: Image, t: f64) {
        self.count += 1;
        self.frame = Some(crate::drone::Frame {
            index: self.count,
            t,
            image: image.into(),
        });
    }

    /// The newest frame not yet taken.
    pub fn take(&mut self) -> Option<crate::drone::Frame> {
        self.frame.take()
    }
}

/// BGR images in, Annex-B H.264 out (the emulators' cameras).
pub struct H264Encoder {
    enc: Encoder,
    yuv: Option<YUVBuffer>,
    rgb: Vec<u8>,
}

impl H264Encoder {
    /// An encoder for `fps` frames a second at about `bitrate_bps`.
    pub fn new(fps: f32, bitrate_bps: u32) -> Result<H264Encoder, VideoError> {
        let cfg = EncoderConfig::new()
            .max_frame_rate(openh264::encoder::FrameRate::from_hz(fps))
            .bitrate(openh264::encoder::BitRate::from_bps(bitrate_bps))
            .usage_type(openh264::encoder::UsageType::CameraVideoRealTime);
        Ok(H264Encoder {
            enc: Encoder::with_api_config(OpenH264API::from_source(), cfg).map_err(codec)?,
            yuv: None,
            rgb: Vec::new(),
        })
    }

    /// The next frame's bytes; with `key` a key frame (with SPS and PPS) is forced, so a
    /// receiver that joins or lost packets can start decoding again.
    pub fn encode(&mut self, img: &Image, key: bool) -> Result<Vec<u8>, VideoError> {
        let (w, h) = (img.width as usize, img.height as usize);
        self.rgb.resize(img.bgr.len(), 0);
        for (d, s) in self.rgb.chunks_exact_mut(3).zip(img.bgr.chunks_exact(3)) {
            d[0] = s[2];
            d[1] = s[1];
            d[2] = s[0];
        }
        let src = RgbSliceU8::new(&self.rgb, (w, h));
        match &mut self.yuv {
            Some(buf) if buf.dimensions() == (w, h) => buf.read_rgb8(src),
            _ => self.yuv = Some(YUVBuffer::from_rgb8_source(src)),
        }
        if key {
            self.enc.force_intra_frame();
        }
        let yuv = self.yuv.as_ref().expect("set above");
        Ok(self.enc.encode(yuv).map_err(codec)?.to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_survives_encode_and_decode() {
        let mut img = Image::new(320, 240);
        for y in 0..240usize {
            for x in 0..320usize {
                let i = (y * 320 + x) * 3;
                img.bgr[i] = (x % 256) as u8;
                img.bgr[i + 1] = (y % 256) as u8;
                img.bgr[i + 2] = 128;
            }
        }
        let mut enc = H264Encoder::new(30.0, 2_000_000).unwrap();
        let mut dec = H264Decoder::new().unwrap();
        let mut decoded = None;
        for i in 0..3 {
            let bytes = enc.encode(&img, i == 0).unwrap();
            assert!(bytes.starts_with(&[0, 0, 0, 1]) || bytes.starts_with(&[0, 0, 1]));
            if let Some(d) = dec.decode(&bytes).unwrap() {
                decoded = Some(d);
            }
        }
        let d = decoded.expect("a frame decoded");
        assert_eq!((d.width, d.height), (320, 240));
        let err: f64 = d
            .bgr
            .iter()
            .zip(&img.bgr)
            .map(|(a, b)| (*a as f64 - *b as f64).abs())
            .sum::<f64>()
            / d.bgr.len() as f64;
        assert!(err < 8.0, "mean error {err}");
    }

    #[test]
    fn garbage_is_an_error_or_nothing_never_a_crash() {
        let mut dec = H264Decoder::new().unwrap();
        for junk in [&b"\x00\x00\x00\x01\x65garbage"[..], &[0xff; 64], &[]] {
            let _ = dec.decode(junk);
        }
    }
}
