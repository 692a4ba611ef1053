//! The command line, as clap parses it. Only commands that work are offered here.

use crate::config::settings::PreviewChoice;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// A terminal ground station that flies a camera drone to the best-composed view.
///
/// With no sub-command it is `skyframe fly`: the ground station on the built-in
/// simulator, ready to fly.
#[derive(Debug, Parser)]
#[command(
    name = "skyframe",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    /// What to do (default: fly).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// `fly`'s options, when no sub-command is given.
    #[command(flatten)]
    pub fly: FlyArgs,
    /// How much goes to the log (the state folder's skyframe.log).
    #[arg(long, global = true, value_enum, default_value_t = LogLevel::Info)]
    pub log_level: LogLevel,
}

/// How much the log keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogLevel {
    /// Errors only.
    Error,
    /// Errors and warnings.
    Warn,
    /// What happened: intents, events, modes, failsafes (the default).
    Info,
    /// Also the sticks sent and the link's health.
    Debug,
    /// Everything.
    Trace,
}

impl LogLevel {
    /// The matching `tracing` filter.
    pub fn filter(self) -> tracing::level_filters::LevelFilter {
        use tracing::level_filters::LevelFilter;
        match self {
            LogLevel::Error => LevelFilter::ERROR,
            LogLevel::Warn => LevelFilter::WARN,
            LogLevel::Info => LevelFilter::INFO,
            LogLevel::Debug => LevelFilter::DEBUG,
            LogLevel::Trace => LevelFilter::TRACE,
        }
    }
}

/// The sub-commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The ground station on the built-in simulator, or a headless mission (--headless).
    Fly(Box<FlyArgs>),
    /// Score the composition of photos (faces and lines detected) or of a layout file.
    Score(ScoreArgs),
    /// List what can be named on the command line.
    List(ListArgs),
    /// The best E reachable anywhere in a scene's flight volume, from its geometry.
    Oracle(OracleArgs),
    /// Replay a recording through today's vision and scorer.
    Replay(ReplayArgs),
    /// Serve the simulator over a drone's own protocol on real sockets.
    Emulate(EmulateArgs),
    /// Measure performance (search, vision, the ground station).
    Bench(BenchArgs),
    /// Draw a `fly --trace` file: E and its terms, the sticks, tau, convergence and photos.
    Plot(PlotArgs),
    /// Print a shell's completion script: `skyframe completions bash > ~/.local/share/bash-completion/completions/skyframe`.
    Completions(CompletionsArgs),
    /// Print the manual page (roff): `skyframe man | man -l -`.
    Man,
}

/// `skyframe completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: CompletionShell,
}

/// The shells `skyframe completions` writes for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CompletionShell {
    /// GNU Bash.
    Bash,
    /// Z shell.
    Zsh,
    /// The friendly interactive shell.
    Fish,
}

/// `skyframe plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The trace: what `skyframe fly --headless --auto --trace FILE` wrote.
    #[arg(value_name = "TRACE.jsonl")]
    pub trace: PathBuf,
    /// The figure to write: its name's extension picks PNG or SVG.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub out: PathBuf,
}

/// `skyframe score`.
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("input").required(true).args(["images", "layout"]))]
pub struct ScoreArgs {
    /// Photos to score (PNG, JPEG): faces, bodies and lines are detected with OpenCV. A
    /// video (MP4, MOV, AVI, MKV) is scored frame by frame with tracking, and its --best
    /// frames are kept as photos.
    #[arg(value_name = "IMAGE|VIDEO")]
    pub images: Vec<PathBuf>,
    /// Video: how many of the best-composed frames to keep (at least 1 s apart).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub best: usize,
    /// Video: where the kept frames go [default: the pictures folder's skyframe/].
    #[arg(long, value_name = "DIR")]
    pub photos: Option<PathBuf>,
    /// Score a layout file instead: {"width", "height", "subjects":
    /// [{"x","y","w","h","anchor"?,"weight"?}], "lines": [{"x1","y1","x2","y2"}]}.
    #[arg(long, value_name = "FILE.json", conflicts_with_all = ["images", "annotate"])]
    pub layout: Option<PathBuf>,
    /// The style: a name (see `skyframe list styles`) or the path of a style file.
    #[arg(long, value_name = "NAME|FILE", default_value = "single-thirds")]
    pub style: String,
    /// Print JSON instead of a table: one object, or an array for several images.
    #[arg(long)]
    pub json: bool,
    /// Write a copy of the image with the thirds grid, boxes, anchors, lines, the mass
    /// centroid and the score drawn on it (one image only).
    #[arg(long, value_name = "OUT.png")]
    pub annotate: Option<PathBuf>,
    #[command(flatten)]
    pub vision: VisionArgs,
}

/// Options of the vision pipeline.
#[derive(Debug, Args, Clone)]
pub struct VisionArgs {
    /// Where faces come from [default: the profile's, auto]: yunet (the learned
    /// detector; its model is installed by scripts/setup, or give --model), haar (the
    /// paper's cascade), auto (yunet when its model is installed, else haar), truth (the
    /// simulator's geometry; simulator flights only).
    #[arg(long, value_enum, value_name = "DETECTOR")]
    pub detector: Option<crate::config::settings::DetectorChoice>,
    /// The YuNet model file [default: face_detection_yunet_2023mar.onnx in the data
    /// folder's models/, where scripts/setup installs it].
    #[arg(long, value_name = "FILE.onnx")]
    pub model: Option<PathBuf>,
    /// The Haar frontal-face cascade [default: haarcascade_frontalface_default.xml from
    /// Debian's opencv-data, /usr/share/opencv4/haarcascades/].
    #[arg(long, value_name = "FILE.xml")]
    pub cascade: Option<PathBuf>,
    /// Detect faces on the frame scaled by this factor (the paper: 0.5).
    #[arg(long, value_name = "FACTOR", default_value_t = 2.0 / 3.0)]
    pub detect_scale: f64,
    /// Keep frontal faces that show no eye (the eye check removes false faces).
    #[arg(long)]
    pub no_eye_check: bool,
    /// Do not look for faces turned side-on (the profile cascade and its mirror).
    #[arg(long)]
    pub no_profiles: bool,
    /// Do not look for people too far for the face cascade (by their upper body, then
    /// the face upscaled), while nobody is tracked.
    #[arg(long)]
    pub no_far: bool,
}

/// `skyframe list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Which kind of thing to list.
    pub what: ListWhat,
    /// Print JSON instead of a table: an array (an object for paths).
    #[arg(long)]
    pub json: bool,
}

/// What `skyframe list` can list.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ListWhat {
    /// Composition styles: shipped, and the user's in ~/.config/skyframe/styles.
    Styles,
    /// Built-in simulator scenes (`--scene` also takes a file).
    Scenes,
    /// Colour themes: shipped, and the user's in ~/.config/skyframe/themes.
    Themes,
    /// Drone profiles: shipped, and the user's in ~/.config/skyframe/profiles.
    Profiles,
    /// The photos in the photo folder (the pictures folder's skyframe/), newest first,
    /// with E and its terms, the style, the strategy and the detector.
    Photos,
    /// The recordings in the recordings folder, newest first, with when, the link, the
    /// style, the strategy, how long, frames, photos and size (`replay NAME` takes the
    /// name).
    Recordings,
    /// The folders skyframe reads and writes: config, data, state (the log), photos,
    /// recordings.
    Paths,
}

/// `skyframe oracle`.
#[derive(Debug, Args)]
pub struct OracleArgs {
    /// The scene: a built-in name (see `skyframe list scenes`) or a scene file.
    #[arg(long, value_name = "NAME|FILE")]
    pub scene: String,
    /// The style: a name (see `skyframe list styles`) or the path of a style file.
    #[arg(long, value_name = "NAME|FILE", default_value = "single-thirds")]
    pub style: String,
    /// Print one JSON object instead of a sentence.
    #[arg(long)]
    pub json: bool,
    /// With a pitch gimbal (-90 to +30 degrees): the tilt is a fifth axis of the search,
    /// as the servo flies it on a vehicle with a gimbal.
    #[arg(long)]
    pub gimbal: bool,
}

/// `skyframe bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// What to measure.
    #[command(subcommand)]
    pub what: BenchWhat,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchWhat {
    /// Every built-in scene x strategy x detector, headless, with the oracle beside.
    Search {
        /// Print one JSON object instead of tables.
        #[arg(long)]
        json: bool,
        /// Give up on each search after this many simulated seconds.
        #[arg(long, value_name = "SECS", default_value_t = 90.0)]
        max_time: f64,
        /// Flights at once [default: the number of cores]; the rows are the same
        /// whatever it is.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Only the rows of this detector [default: both]: the truth rows alone take
        /// seconds, the cascade's minutes.
        #[arg(long, value_enum)]
        detector: Option<crate::vision::Detector>,
    },
    /// The experiments of the paper's Fig. 6, start to end: the pushed circles, one person
    /// in single-thirds and in single-center, the group as the paper flew it (a third
    /// person found at the left edge) and a group joined by a walker; flown by paper,
    /// paper-alg1, paper-tuned and servo beside the paper's figures.
    Paper {
        /// Also draw each flight in the paper's layout (E and x_y against the step: Fig.
        /// 6(d) and Fig. 5), one PNG per experiment and strategy, into DIR.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Where subjects come from.
        #[arg(long, value_enum, default_value = "truth")]
        detector: crate::vision::Detector,
        /// Give up on each flight after this many simulated seconds.
        #[arg(long, value_name = "SECS", default_value_t = 60.0)]
        max_time: f64,
        /// Flights at once [default: the number of cores]; the rows are the same
        /// whatever it is.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
    },
    /// Each emulator's video over loopback into its link: latency, frame rate, loss.
    Video {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Seconds to measure each protocol.
        #[arg(long, value_name = "SECS", default_value_t = 60.0)]
        seconds: f64,
    },
    /// The vehicle camera's still: trigger to still on disk through the MAVLink emulator
    /// over MAVLink FTP, and the still's E against the frame's on every built-in scene.
    Still {
        /// Print one JSON object instead of tables.
        #[arg(long)]
        json: bool,
        /// Captures to time.
        #[arg(long, value_name = "N", default_value_t = 12)]
        captures: usize,
    },
    /// The ground station: draw time, bytes to the terminal, abort latency.
    Ui {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Simulated seconds of flight to draw.
        #[arg(long, value_name = "SECS", default_value_t = 20.0)]
        seconds: f64,
    },
    /// The per-frame vision pipeline of each detector (yunet and haar side by side, or
    /// the one --detector names) against the naive baseline on synthetic footage, with
    /// the detection range; or precision and recall on a folder of labelled photos
    /// (--photos); or speed, and with --labels precision and recall, on a video (--video).
    Vision {
        /// Frames to run (each contender runs them all).
        #[arg(long, default_value_t = 600)]
        frames: usize,
        /// Measure face detection on the labelled photos in DIR instead (DIR/faces.toml
        /// lists each photo's face boxes; tests/fixtures/photos is such a folder).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["frames", "video"])]
        photos: Option<PathBuf>,
        /// Time the pipeline on the frames of a real video instead (MP4, MOV, AVI, MKV),
        /// at its own resolution and at 1280x720.
        #[arg(long, value_name = "FILE", conflicts_with = "frames")]
        video: Option<PathBuf>,
        /// With --video: the clip's hand-labelled faces (TOML, one [[frame]] table per
        /// labelled frame; tests/fixtures/video has such files), for precision and recall.
        #[arg(long, value_name = "FILE", requires = "video")]
        labels: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        vision: VisionArgs,
    },
}

/// `skyframe replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The recording: a folder made by `fly --record`.
    #[arg(value_name = "RECORDING")]
    pub recording: PathBuf,
    /// Replay with no terminal UI: print what today's vision and scorer make of it.
    #[arg(long)]
    pub headless: bool,
    /// Headless: print one JSON object.
    #[arg(long, requires = "headless")]
    pub json: bool,
    /// The replay screen: play at this many times the recorded speed (1/16 to 16).
    #[arg(
        long,
        value_name = "X",
        default_value_t = 1.0,
        conflicts_with = "headless"
    )]
    pub speed: f64,
    /// The replay screen's colour theme, a name or a file. NO_COLOR is honoured.
    #[arg(
        long,
        value_name = "NAME|FILE",
        default_value = "dark",
        conflicts_with = "headless"
    )]
    pub theme: String,
    /// The replay screen's preview.
    #[arg(
        long,
        value_name = "MODE",
        value_enum,
        default_value = "auto",
        conflicts_with = "headless"
    )]
    pub preview: PreviewChoice,
    #[command(flatten)]
    pub vision: VisionArgs,
}

/// `skyframe emulate`.
#[derive(Debug, Args)]
pub struct EmulateArgs {
    /// The drone to pretend to be.
    #[arg(long, value_enum)]
    pub protocol: crate::sim::emulate::Protocol,
    /// The address to serve on (another than loopback prints a warning).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// The scene: a built-in name (see `skyframe list scenes`) or a scene file.
    #[arg(long, value_name = "NAME|FILE", default_value = "portrait")]
    pub scene: String,
    /// Seed of the simulator's wind and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Inject a fault to drill the ground station's failsafes: link-silence@SECS[+DUR]
    /// (telemetry and video stop), battery-drain@SECS[+DUR] (10 % a second, down to 5 %), push@SECS
    /// (a 1 m/s shove to the right), gimbal-silence@SECS[+DUR] (the gimbal's device stops
    /// reporting and turning) or, MAVLink only, pilot-hold@SECS (its pilot switches it to
    /// Hold), seconds after take-off. Repeatable.
    #[arg(long, value_name = "FAULT")]
    pub inject: Vec<crate::sim::faults::Fault>,
    /// MAVLink only: the ground station's UDP port to send to
    #[arg(long, value_name = "PORT", default_value_t = crate::proto::mavlink::GCS_PORT)]
    pub gcs_port: u16,
    /// MAVLink only: the UDP port to send the video to
    #[arg(long, value_name = "PORT", default_value_t = crate::proto::mavlink::VIDEO_PORT)]
    pub video_port: u16,
    /// MAVLink only: sign with the key in this file (64 hex digits) from the start, and
    /// take only messages signed with it
    #[arg(long, value_name = "FILE")]
    pub signing_key_file: Option<std::path::PathBuf>,
    /// MAVLink only: a vehicle with no gimbal (by default a gimbal manager on the
    /// autopilot drives a gimbal device, component 154, as MAVLink's gimbal protocol v2)
    #[arg(long)]
    pub no_gimbal: bool,
    /// MAVLink only: the profile whose `[gimbal] rate_deg_s` the emulated gimbal turns
    /// at, a name or a file [default: the shipped profile's, 60 degrees a second]
    #[arg(long, value_name = "NAME|FILE")]
    pub profile: Option<String>,
    /// MAVLink only: a vehicle without a camera of its own (no camera component, no
    /// stills over MAVLink FTP), as most hobby vehicles
    #[arg(long)]
    pub no_camera: bool,
}

/// `skyframe fly`.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// The drone [default: the profile's link, sim for the default profile].
    #[arg(long, value_enum)]
    pub link: Option<crate::drone::LinkKind>,
    /// The drone's address: host or host:port [default: the profile's, else the drone's
    /// usual address]. `127.0.0.1` reaches `skyframe emulate` on this machine.
    #[arg(long, value_name = "ADDR")]
    pub addr: Option<String>,
    /// The simulator's scene: a built-in name (see `skyframe list scenes`) or a scene file
    /// [default: portrait].
    #[arg(long, value_name = "NAME|FILE")]
    pub scene: Option<String>,
    /// The drone profile: limits, search settings, keys, preview (see `skyframe list
    /// profiles`), or a profile file [default: the shipped profile of --link: sim,
    /// ardrone, tello, mavlink-px4].
    #[arg(long, value_name = "NAME|FILE")]
    pub profile: Option<String>,
    /// The style [default: the profile's]: a name (see `skyframe list styles`) or a file.
    #[arg(long, value_name = "NAME|FILE")]
    pub style: Option<String>,
    /// The view-finding strategy [default: the profile's].
    #[arg(long, value_enum)]
    pub strategy: Option<crate::config::settings::StrategyKind>,
    /// Where photos go [default: the pictures folder's skyframe/].
    #[arg(long, value_name = "DIR")]
    pub photos: Option<PathBuf>,
    /// Seed of the simulator's wind and noise: the same seed gives the same flight.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Take-off point and hover height instead of the scene's: X,Y,Z,YAW_DEG.
    #[arg(long, value_name = "X,Y,Z,YAW_DEG")]
    pub start: Option<String>,
    /// The colour theme (see `skyframe list themes`) or a theme file. NO_COLOR is honoured.
    #[arg(long, value_name = "NAME|FILE", default_value = "dark")]
    pub theme: String,
    /// The preview [default: the profile's, auto]: auto asks the terminal for sixel,
    /// kitty or iTerm2 graphics and falls back to halfblocks.
    #[arg(long, value_name = "MODE", value_enum)]
    pub preview: Option<PreviewChoice>,
    /// Run with no terminal UI: the same flight core, driven by a script (needs --auto).
    #[arg(long, requires = "auto")]
    pub headless: bool,
    /// Headless: take off, find the view, capture, land.
    #[arg(long, requires = "headless")]
    pub auto: bool,
    /// Headless: print one JSON object at the end.
    #[arg(long, requires = "headless")]
    pub json: bool,
    /// Headless: give up on the search after this many (simulated) seconds of auto view
    /// finding.
    #[arg(
        long,
        value_name = "SECS",
        default_value_t = 60.0,
        requires = "headless"
    )]
    pub max_time: f64,
    /// Record the flight (frames and everything the core did) as NAME [default: the
    /// time] in the recordings folder, from the start (the ground station's `r` key
    /// starts and stops it too).
    #[arg(long, value_name = "NAME", num_args = 0..=1, default_missing_value = "")]
    pub record: Option<String>,
    /// Where recordings go [default: the data folder's recordings/].
    #[arg(long, value_name = "DIR")]
    pub record_dir: Option<PathBuf>,
    /// Keep a frame at most this often, seconds (0.1: 10 frames a second).
    #[arg(long, value_name = "SECS", default_value_t = 0.1)]
    pub record_every: f64,
    /// Headless: write one JSON line per control tick (time, mode, phase, pose, stick, E
    /// and its terms, subjects, tau, the strategy's step, events); `skyframe plot` draws it.
    #[arg(long, value_name = "FILE", requires = "headless")]
    pub trace: Option<PathBuf>,
    /// Inject a fault to drill the failsafes, seconds after take-off: vision-stall@SECS[+DUR]
    /// or vision-panic@SECS on any link; link-silence@SECS[+DUR], battery-drain@SECS,
    /// push@SECS (a 1 m/s shove to the right) or gimbal-silence@SECS (the simulator's
    /// gimbal, with the profile's gimbal.simulated) on the simulator (for a drone
    /// emulator, give them to `skyframe emulate`). Repeatable.
    #[arg(long, value_name = "FAULT")]
    pub inject: Vec<crate::sim::faults::Fault>,
    #[command(flatten)]
    pub vision: VisionArgs,
}
