//! `skyframe replay RECORDING --headless`: the recording through today's vision and
//! scorer, beside what the flight recorded.

use super::score::pipeline_config;
use super::{Failure, FailureKind};
use crate::cli::ReplayArgs;
use crate::record::{reader, replay};
use std::io::IsTerminal;

fn screen(args: &ReplayArgs, rec: &reader::Recording) -> Result<String, Failure> {
    if !(args.speed.is_finite() && (0.0625..=16.0).contains(&args.speed)) {
        return Err(Failure::input(format!(
            "--speed {} is out of range; use 0.0625 to 16",
            args.speed
        )));
    }
    let theme = crate::config::themes::load(&args.theme, crate::config::themes::no_color_env())?;
    let vision = pipeline_config(&args.vision)?;
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(Failure::input("the replay screen needs a terminal; for scripts use `skyframe replay RECORDING --headless --json`"));
    }
    crate::vision::use_single_threaded_opencv()?;
    let (painter, modes) =
        super::station::preview_modes(args.preview, theme.monochrome, theme.overlay);
    let first = modes
        .first()
        .copied()
        .unwrap_or(crate::ui::preview::PreviewMode::Off);
    crate::ui::replay::run(
        rec,
        args.speed,
        vision,
        crate::ui::styles::Palette::new(theme),
        painter,
        first,
    )
    .map_err(|e| Failure::of(FailureKind::Runtime, e))?;
    Ok("skyframe: replay ended".into())
}

/// Replays: on the replay screen, or headless (JSON or a summary). What the reader
/// skipped is one warning on stderr, and each frame that could not be replayed another.
pub fn run(args: &ReplayArgs) -> Result<String, Failure> {
    let rec = reader::open_named(&args.recording, &crate::record::writer::default_dir())
        .map_err(|e| Failure::of(FailureKind::Input, e))?;
    if let Some(w) = &rec.warning {
        eprintln!("skyframe: warning: {w}");
    }
    if !args.headless {
        return screen(args, &rec);
    }
    crate::vision::use_single_threaded_opencv()?;
    let r = replay::run(&rec, pipeline_config(&args.vision)?)
        .map_err(|e| Failure::of(FailureKind::Runtime, e))?;
    for frame in &r.dropped_frames {
        eprintln!("skyframe: warning: frame not replayed: {frame}");
    }
    if args.json {
        return super::to_json(&r);
    }
    let e = r.e.map_or("no frames".to_string(), |s| {
        format!("E {:.3} to {:.3}, mean {:.3}", s.min, s.max, s.mean)
    });
    Ok(format!(
        "{}: {} frames over {:.1} s, {e}\nbest: {}\nrescored observations: {} (largest |dE| {:.2e}); recomputed from frames: {} (mean |dE| {:.3}, largest {:.3})",
        r.recording,
        r.frames,
        r.duration_s,
        r.best
            .as_ref()
            .map_or("-".into(), |b| format!("frame {} at {:.1} s, E {:.3}: {}", b.frame, b.t, b.score.e, b.file)),
        r.rescored.compared,
        r.rescored.max_abs_d_e,
        r.recomputed.compared,
        r.recomputed.mean_abs_d_e,
        r.recomputed.max_abs_d_e,
    ))
}
