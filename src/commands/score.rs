//! `skyframe score`: the score of photos (detected with OpenCV) or of a layout file.

use super::{score_video, term, to_json, Context, Failure, FailureKind};
use crate::cli::{ScoreArgs, VisionArgs};
use crate::compose::{score, Layout, ScoreReport, Style};
use crate::config::profiles::VisionSettings;
use crate::config::styles;
use crate::config::{paths, settings::DetectorChoice};
use crate::record::photos::PhotoStore;
use crate::vision::video_file::is_video;
use crate::vision::{annotate, image_file, Detector, FaceDetectorKind, Pipeline, PipelineConfig};
use opencv::imgcodecs;
use std::path::Path;

/// The detector a command runs with, why (when `auto` chose), and the pipeline's settings.
#[derive(Debug, Clone)]
pub(crate) struct Chosen {
    /// The detector.
    pub detector: Detector,
    /// What `auto` chose and why, for the event log.
    pub note: Option<String>,
    /// The pipeline's settings (its face detector set to match).
    pub pipeline: PipelineConfig,
}

/// The detector and vision settings the command line asks for, over a profile's: the
/// model is `--model`, else the profile's, else the data folder's; `auto` takes YuNet when
/// that file is there, else Haar.
pub(crate) fn choose_vision(
    v: &VisionArgs,
    profile: Option<&VisionSettings>,
) -> Result<Chosen, Failure> {
    let mut cfg = pipeline_config_of(v)?;
    let model = v
        .model
        .clone()
        .or_else(|| profile.and_then(|p| p.model.clone()))
        .unwrap_or_else(paths::installed_model);
    let choice = v
        .detector
        .or(profile.map(|p| p.detector))
        .unwrap_or_default();
    let (detector, note) = match choice {
        DetectorChoice::Yunet => (Detector::Yunet, None),
        DetectorChoice::Haar => (Detector::Haar, None),
        DetectorChoice::Truth => (Detector::Truth, None),
        DetectorChoice::Auto if model.is_file() => (
            Detector::Yunet,
            Some(format!(
                "detector auto: yunet, the model {} is installed",
                model.display()
            )),
        ),
        DetectorChoice::Auto => (
            Detector::Haar,
            Some(format!(
                "detector auto: haar, since the face model {} is not installed (scripts/setup \
                 installs it; --model FILE gives another copy)",
                model.display()
            )),
        ),
    };
    cfg.model = Some(model);
    cfg.detector = match detector {
        Detector::Yunet => FaceDetectorKind::Yunet,
        Detector::Haar | Detector::Truth => FaceDetectorKind::Haar,
    };
    Ok(Chosen {
        detector,
        note,
        pipeline: cfg,
    })
}

/// The vision configuration the command line asks for, on pixels (not `--detector truth`,
/// which only a simulated flight has).
pub(crate) fn pipeline_config(v: &VisionArgs) -> Result<PipelineConfig, Failure> {
    let chosen = choose_vision(v, None)?;
    if chosen.detector == Detector::Truth {
        return Err(Failure::input(
            "--detector truth needs the simulator's geometry: only `fly` on the simulator has it; \
             use yunet, haar or auto",
        ));
    }
    Ok(chosen.pipeline)
}

fn pipeline_config_of(v: &VisionArgs) -> Result<PipelineConfig, Failure> {
    let mut cfg = PipelineConfig::default();
    if let Some(c) = &v.cascade {
        cfg.cascade = c.clone();
    }
    if !(v.detect_scale.is_finite() && v.detect_scale > 0.0 && v.detect_scale <= 1.0) {
        return Err(Failure::input(format!(
            "--detect-scale {} is out of range; use a factor greater than 0 and at most 1",
            v.detect_scale
        )));
    }
    cfg.faces.detect_scale = v.detect_scale;
    cfg.faces.verify_eyes = !v.no_eye_check;
    cfg.faces.profiles = !v.no_profiles;
    cfg.faces.far = !v.no_far;
    Ok(cfg)
}

/// Runs `score` and returns what to print on stdout.
pub fn run(args: &ScoreArgs) -> Result<String, Failure> {
    let style = styles::load(&args.style)?;
    match &args.layout {
        Some(path) => score_layout(path, &style, args.json),
        None => score_images(args, &style),
    }
}

fn score_layout(path: &Path, style: &Style, json: bool) -> Result<String, Failure> {
    let shown = path.display();
    let text = crate::config::input_file::read_text(path, crate::config::input_file::DATA_MAX)
        .with_input(|| format!("{shown}: cannot read the layout file; give a JSON layout file"))?;
    let layout = Layout::from_json(&text).with_input(|| {
        format!(
            "{shown}: not a layout; a layout is {{\"width\", \"height\", \"subjects\": [...], \"lines\": [...]}} \
             (see `skyframe score --help`)"
        )
    })?;
    let report = ScoreReport::new(&layout, &style.name, score(&layout, style));
    if json {
        to_json(&report)
    } else {
        Ok(table(&shown.to_string(), &report, style))
    }
}

/// What one input gave: a photo's score, or a video's kept frames.
#[derive(serde::Serialize)]
#[serde(untagged)]
enum Scored {
    Image(ScoreReport),
    Video(score_video::VideoReport),
}

fn score_images(args: &ScoreArgs, style: &Style) -> Result<String, Failure> {
    let videos = args.images.iter().filter(|p| is_video(p)).count();
    if args.annotate.is_some() && (args.images.len() != 1 || videos > 0) {
        return Err(Failure::input(
            "--annotate writes one picture: give exactly one IMAGE (not a video) with it",
        ));
    }
    if videos > 0 && !(1..=1000).contains(&args.best) {
        return Err(Failure::input(format!(
            "--best {} is out of range; keep 1 to 1000 frames",
            args.best
        )));
    }
    let store = if videos > 0 {
        let dir = args
            .photos
            .clone()
            .unwrap_or_else(crate::record::photos::default_dir);
        Some(PhotoStore::open(&dir).map_err(|e| Failure::of(FailureKind::Input, e))?)
    } else {
        None
    };
    let mut cfg = pipeline_config(&args.vision)?;
    cfg.background = false;
    cfg.circles = style.circles.then(Default::default);
    let video_cfg = cfg.clone();
    let mut pipeline = Pipeline::new(cfg)?;
    let mut outputs = Vec::with_capacity(args.images.len());
    let mut texts = Vec::with_capacity(args.images.len());
    for path in &args.images {
        if let Some(store) = store.as_ref().filter(|_| is_video(path)) {
            let r = score_video::run(path, style, video_cfg.clone(), args.best, store)?;
            texts.push(score_video::table(&r));
            outputs.push(Scored::Video(r));
            continue;
        }
        let frame = image_file::load(path)?;
        let seen = pipeline.still(&frame)?;
        let layout = seen.layout();
        let s = score(&layout, style);
        if let Some(out) = &args.annotate {
            let drawn =
                annotate::annotate(&frame, &layout.subjects, &layout.lines, &s, &style.name)?;
            let written = imgcodecs::imwrite_def(out.as_os_str(), &drawn).unwrap_or(false);
            if !written {
                return Err(Failure::input(format!(
                    "{}: cannot write the annotated copy; give a writable path ending in .png or .jpg",
                    out.display()
                )));
            }
        }
        let mut report = ScoreReport::new(&layout, &style.name, s);
        report.image = Some(path.display().to_string());
        texts.push(image_table(&report, style));
        outputs.push(Scored::Image(report));
    }
    match (args.json, outputs.as_slice()) {
        (true, [one]) => to_json(one),
        (true, _) => to_json(&outputs),
        (false, _) => Ok(texts.join("\n\n")),
    }
}

fn image_table(r: &ScoreReport, style: &Style) -> String {
    let mut t = table(r.image.as_deref().unwrap_or("image"), r, style);
    for (i, s) in r.subjects.iter().enumerate() {
        let [x, y, w, h] = s.bbox;
        t.push_str(&format!(
            "\n  subject {}: body ({x:.0}, {y:.0}, {w:.0}, {h:.0})",
            i + 1
        ));
        if let Some([x, y, w, h]) = s.face {
            t.push_str(&format!(", face ({x:.0}, {y:.0}, {w:.0}, {h:.0})"));
        }
    }
    t
}

/// The readable breakdown: one term a line, with the weight it carries in this style.
pub fn table(what: &str, r: &ScoreReport, style: &Style) -> String {
    let s = &r.score;
    let w = &style.weights;
    let t = &style.thirds;
    let mut out = String::new();
    out.push_str(&format!(
        "{what}: {}x{}, {} subject(s), {} line(s), style {}\n",
        r.width,
        r.height,
        r.subjects.len(),
        r.lines.len(),
        r.style
    ));
    out.push_str(&format!("  E        {}", term(Some(s.e))));
    // Each term, indented under what it is part of, with what it carries in the style.
    let rows = [
        ("  E_RT   ", s.e_rt, "weight", w.rt),
        ("    E_point", s.e_point, "lambda", t.point),
        ("    E_line ", s.e_line, "lambda", t.line),
        ("  E_VB   ", s.e_vb, "weight", w.vb),
        ("  E_RS   ", s.e_rs, "weight", w.rs),
    ];
    for (name, value, carries, by) in rows {
        out.push_str(&format!("\n{name}  {:<7}  {carries} {by:.2}", term(value)));
    }
    out
}
