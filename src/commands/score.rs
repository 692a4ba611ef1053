//! `skyframe score --layout`: the score of a layout file, as a table or JSON.

use super::{term, Failure};
use crate::cli::ScoreArgs;
use crate::compose::{score, Layout, ScoreReport, Style};
use crate::config::styles;

/// Runs `score` and returns what to print on stdout.
pub fn run(args: &ScoreArgs) -> Result<String, Failure> {
    let style = styles::load(&args.style)?;
    let shown = args.layout.display();
    let text = std::fs::read_to_string(&args.layout)
        .map_err(|e| Failure::Input(format!("{shown}: cannot read the layout file: {e}")))?;
    let layout = Layout::from_json(&text).map_err(|e| {
        Failure::Input(format!(
            "{shown}: {e}. A layout is {{\"width\", \"height\", \"subjects\": [...], \"lines\": [...]}} \
             (see `skyframe score --help`)"
        ))
    })?;
    let report = ScoreReport::new(&layout, &style.name, score(&layout, &style));
    if args.json {
        serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
    } else {
        Ok(table(&shown.to_string(), &report, &style))
    }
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
    out.push_str(&format!("  E        {}\n", term(Some(s.e))));
    out.push_str(&format!(
        "  E_RT     {:<7}  weight {:.2}\n",
        term(s.e_rt),
        w.rt
    ));
    out.push_str(&format!(
        "    E_point  {:<7}  lambda {:.2}\n",
        term(s.e_point),
        t.point
    ));
    out.push_str(&format!(
        "    E_line   {:<7}  lambda {:.2}\n",
        term(s.e_line),
        t.line
    ));
    out.push_str(&format!(
        "  E_VB     {:<7}  weight {:.2}\n",
        term(s.e_vb),
        w.vb
    ));
    out.push_str(&format!(
        "  E_RS     {:<7}  weight {:.2}",
        term(s.e_rs),
        w.rs
    ));
    out
}
