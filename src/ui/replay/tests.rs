use super::*;
use crossterm::event::KeyCode;

fn screen() -> ReplayScreen {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/portrait-single-thirds");
    let rec = crate::record::reader::open(&dir).expect("the sample recording");
    let theme = crate::config::themes::load("dark", false).expect("the shipped theme");
    let vision = PipelineConfig::default();
    ReplayScreen::new(&rec, 1.0, vision, Palette::new(theme), PreviewMode::Ascii)
        .expect("the replay screen")
}

/// Turns until vision has seen the frame shown.
fn until_seen(s: &mut ReplayScreen) {
    let until = Instant::now() + Duration::from_secs(20);
    while s.current().is_none() {
        assert!(Instant::now() < until, "vision never saw frame {}", s.i);
        s.tick();
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn the_replay_changes_its_screen_only_when_what_it_shows_changes() {
    let mut s = screen();
    assert!(s.tick(), "the first turn sets the screen up");
    assert!(s.app.notice.as_deref().is_some_and(|n| n.starts_with("▶")));
    // Paused: only keys and vision's answers change the screen.
    assert!(s.key(&KeyEvent::from(KeyCode::Char(' '))), "the pause");
    assert!(s.app.notice.as_deref().is_some_and(|n| n.starts_with("⏸")));
    until_seen(&mut s);
    for _ in 0..20 {
        assert!(
            !s.tick(),
            "nothing changed, yet the screen would be redrawn"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // The preview is of the frame shown, with what vision saw on it.
    let req = s.preview(80, 20).expect("a preview once the frame is seen");
    assert_eq!(req.frame.0, s.tl.frames[0].1);
    assert!(req.layout.is_some());
    assert_eq!((req.cols, req.rows, req.mode), (80, 20, PreviewMode::Ascii));
    // A step is a change; so is vision's answer for the new frame; then nothing again.
    assert!(s.key(&KeyEvent::from(KeyCode::Right)), "the step");
    assert_eq!(s.i, 1);
    assert!(s.preview(80, 20).is_none(), "frame 1 is not seen yet");
    until_seen(&mut s);
    assert!(!s.tick());
    // A key the replay does not bind changes nothing.
    assert!(!s.key(&KeyEvent::from(KeyCode::Char('z'))));
    assert!(!s.tick());
    assert!(s.stop().is_none());
    // SIGTERM ends the replay quietly, as Q does.
    s.terminate("SIGTERM");
    assert!(matches!(s.stop(), Some(Ok(()))));
}
