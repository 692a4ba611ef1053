//! The preview panel: the newest rendered frame, or a word about why there is none.

use super::super::app::App;
use super::super::preview::{Content, PreviewMode, Rendered};
use super::super::styles::Palette;
use super::panel;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Draws the panel; returns the inner area the preview should be made for.
pub fn draw(
    f: &mut Frame,
    area: Rect,
    app: &App,
    rendered: Option<&Rendered>,
    p: &Palette,
) -> Rect {
    let frame_no = app.snap.frame.as_ref().map(|f| f.0);
    let within = rendered
        .filter(|r| r.mode == app.preview)
        .and_then(|r| r.kept_within)
        .map_or(String::new(), |(w, h)| format!(" ≤{w}x{h} px"));
    let title = format!(
        "Preview · {}{within}{}",
        app.preview.name(),
        frame_no.map_or(String::new(), |n| format!(" · frame {n}"))
    );
    let mut block = panel(&title, p);
    if app.review.is_none() {
        if let Some(advice) = super::map::advice_line(&app.snap, p, area.width) {
            block = block.title_bottom(advice);
        }
    }
    let inner = block.inner(area);
    f.render_widget(block, area);
    let usable = rendered.filter(|r| r.mode == app.preview && app.preview != PreviewMode::Off);
    match usable {
        Some(r) => {
            let w = inner.width.min(r.cols);
            let h = inner.height.min(r.rows);
            let at = Rect {
                width: w,
                height: h,
                ..inner
            };
            match &r.content {
                Content::Text(lines) => {
                    f.render_widget(Paragraph::new(lines.clone()).style(p.text()), at);
                }
                // A terminal draws sixel, kitty and iTerm2 pictures over the text cells,
                // so while the help or a dialog is up the picture is left out: it would
                // cover them. Halfblocks are text cells, and the overlay draws over them.
                Content::Image(_) if covered(app) => {
                    let why = "preview hidden under the overlay";
                    f.render_widget(Paragraph::new(Line::from(Span::styled(why, p.dim()))), at);
                }
                Content::Image(proto) => {
                    f.render_widget(ratatui_image::Image::new(proto), at);
                }
            }
        }
        None => {
            let why = match (app.preview, frame_no) {
                (PreviewMode::Off, _) => "preview off (p cycles the modes)",
                (_, None) => "no video yet",
                _ => "drawing…",
            };
            f.render_widget(
                Paragraph::new(Line::from(Span::styled(why, p.dim()))),
                inner,
            );
        }
    }
    inner
}

/// The help or a dialog is drawn over the screen, and the preview is a terminal graphic.
fn covered(app: &App) -> bool {
    (app.help || app.dialog.is_some()) && app.preview.graphics()
}
