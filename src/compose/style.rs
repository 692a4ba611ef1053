//! A style: the weights and constants of the score, as one plain value.
//!
//! The four built-in styles come from the table in `composition.md`; files under
//! `profiles/styles/` restate them with comments, and `config::styles` loads and
//! overrides them.

use serde::{Deserialize, Serialize};

/// Where a style wants its subjects: what the preview marks and the finders aim at.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The power point nearest the main subject.
    #[default]
    Thirds,
    /// The image centre.
    Centre,
}

/// The four power points (u, v) of the rule of thirds, normalised.
pub const POWER_POINTS: [(f64, f64); 4] = [
    (1.0 / 3.0, 1.0 / 3.0),
    (2.0 / 3.0, 1.0 / 3.0),
    (1.0 / 3.0, 2.0 / 3.0),
    (2.0 / 3.0, 2.0 / 3.0),
];

/// The region-size peaks of Liu et al. 2010, which every built-in style uses.
pub const SIZE_PEAKS: [f64; 3] = [0.10, 0.56, 0.82];

/// The peaks as Xiong et al. 2017 print them (their 0.8 for Liu et al.'s 0.82): the
/// `paper-strict` style's.
pub const PAPER_SIZE_PEAKS: [f64; 3] = [0.10, 0.56, 0.80];

/// How much each term counts in E.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StyleWeights {
    /// w_RT: rule of thirds.
    pub rt: f64,
    /// w_VB: visual balance.
    pub vb: f64,
    /// w_RS: region size.
    pub rs: f64,
}

/// How much points and lines count inside E_RT.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RtWeights {
    /// lambda_point.
    pub point: f64,
    /// lambda_line.
    pub line: f64,
}

/// Every number the score depends on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Style {
    /// The style's name, as the CLI and UI show it.
    pub name: String,
    /// One line saying what the style is for.
    pub description: String,
    /// Weights of the three terms in E.
    pub weights: StyleWeights,
    /// Weights of points and lines in E_RT.
    pub thirds: RtWeights,
    /// Spread of the point term's Gaussian, normalised units.
    pub sigma_point: f64,
    /// Spread of the line term's Gaussian, normalised units.
    pub sigma_line: f64,
    /// Spread of the balance term's Gaussian, normalised units.
    pub sigma_balance: f64,
    /// Spread of the region-size term's Gaussian, as an area fraction.
    pub sigma_size: f64,
    /// Ideal area fractions of the subject region.
    pub size_peaks: Vec<f64>,
    /// Segments at most this many degrees from horizontal count as horizontal lines.
    pub horizontal_max_deg: f64,
    /// Segments at least this many degrees from horizontal count as vertical lines.
    pub vertical_min_deg: f64,
    /// Where the subjects should sit.
    pub target: Target,
    /// Whether vision looks for the concentric-circle target (the validation run).
    pub circles: bool,
}

impl Style {
    /// Names of the built-in styles, in the order the UI cycles them (keys 1 to 4).
    pub const BUILTIN: [&'static str; 4] =
        ["single-thirds", "single-center", "group", "validation"];

    /// A built-in style by name, with the constants of `composition.md`: a row of
    /// `BUILTIN_ROWS`, every value the style carries (its size peaks too) in its row.
    pub fn builtin(name: &str) -> Option<Style> {
        BUILTIN_ROWS
            .iter()
            .find(|row| row.name == name)
            .map(BuiltinRow::style)
    }

    /// The default constants with every weight at zero: the base a new style builds on.
    pub fn constants() -> Style {
        Style {
            name: String::new(),
            description: String::new(),
            weights: StyleWeights {
                rt: 0.0,
                vb: 0.0,
                rs: 0.0,
            },
            thirds: RtWeights {
                point: 0.0,
                line: 0.0,
            },
            sigma_point: 0.17,
            sigma_line: 0.17,
            sigma_balance: 0.20,
            sigma_size: 0.10,
            size_peaks: SIZE_PEAKS.to_vec(),
            horizontal_max_deg: 15.0,
            vertical_min_deg: 75.0,
            target: Target::Thirds,
            circles: false,
        }
    }
}

/// One built-in style, as the table of `composition.md` (and the paper) gives it.
struct BuiltinRow {
    name: &'static str,
    description: &'static str,
    /// w_RT, w_VB, w_RS.
    weights: (f64, f64, f64),
    /// lambda_point, lambda_line.
    thirds: (f64, f64),
    target: Target,
    circles: bool,
    size_peaks: [f64; 3],
}

/// single-thirds, the first built-in style (and the default).
const SINGLE_THIRDS: BuiltinRow = BuiltinRow {
    name: "single-thirds",
    description: "one subject near a third point",
    weights: (1.0, 0.0, 0.5),
    thirds: (0.7, 0.3),
    target: Target::Thirds,
    circles: false,
    size_peaks: SIZE_PEAKS,
};

/// The built-in styles: the four of `composition.md`, then `paper-strict`, which is
/// single-thirds with the region-size peaks Xiong et al. 2017 print (0.8, not Liu et
/// al.'s 0.82), for reproducing the paper's experiments. Rows of data, alike by nature.
const BUILTIN_ROWS: [BuiltinRow; 5] = [
    SINGLE_THIRDS,
    BuiltinRow {
        name: "single-center",
        description: "one subject at the centre",
        weights: (1.0, 1.0, 0.5),
        thirds: (0.0, 1.0),
        target: Target::Centre,
        ..SINGLE_THIRDS
    },
    BuiltinRow {
        name: "group",
        description: "several subjects, balance first",
        weights: (0.5, 1.0, 0.5),
        thirds: (0.0, 1.0),
        target: Target::Centre,
        ..SINGLE_THIRDS
    },
    BuiltinRow {
        name: "validation",
        description: "the paper's check: concentric circles brought to the centre",
        weights: (0.0, 1.0, 0.0),
        thirds: (0.0, 0.0),
        target: Target::Centre,
        circles: true,
        ..SINGLE_THIRDS
    },
    BuiltinRow {
        name: "paper-strict",
        description: "single-thirds with the paper's printed size peaks",
        size_peaks: PAPER_SIZE_PEAKS,
        ..SINGLE_THIRDS
    },
];

impl BuiltinRow {
    /// The style this row describes, over the shared constants.
    fn style(&self) -> Style {
        Style {
            name: self.name.to_string(),
            description: self.description.to_string(),
            weights: StyleWeights {
                rt: self.weights.0,
                vb: self.weights.1,
                rs: self.weights.2,
            },
            thirds: RtWeights {
                point: self.thirds.0,
                line: self.thirds.1,
            },
            target: self.target,
            circles: self.circles,
            size_peaks: self.size_peaks.to_vec(),
            ..Style::constants()
        }
    }
}

impl Default for Style {
    fn default() -> Self {
        Style::builtin("single-thirds").expect("single-thirds is built in")
    }
}
