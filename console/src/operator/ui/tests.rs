//! Screens rendered into ratatui's `TestBackend` and compared with the insta snapshots in
//! `snapshots/`, plus the view state's key handling.
#![allow(clippy::unwrap_used)]

use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::style::Color;
use ratatui::Terminal;

use super::app::{Action, App, Request, KEYS_HINT};
use super::view;
use crate::operator::session::{FleetView, Level, Note, RobotView};

fn fleet(estop: bool) -> FleetView {
    let robot = |number: usize, p: Option<[f64; 2]>, task: Option<(&str, [f64; 2])>| RobotView {
        number,
        name: format!("robomaster_{number}"),
        position: p,
        task: task.map(|(t, g)| (t.to_string(), g)),
    };
    FleetView {
        fleet: "sim".into(),
        robots: vec![
            robot(1, Some([0.95, 0.0]), Some(("go to the north west corner", [1.1, -1.1]))),
            robot(2, Some([-1.05, 1.05]), Some(("reach the SE corner", [-1.1, 1.1]))),
            robot(3, None, None),
        ],
        estop,
        clock: 12.0,
        arena_half: 1.9,
        arrive_distance: 0.25,
        question: None,
    }
}

fn app(estop: bool, color: bool) -> App {
    let phrases =
        vec!["go to the north west corner".to_string(), "go to the north edge".to_string()];
    let mut a = App::new(fleet(estop), phrases, color);
    a.push_notes(vec![
        Note {
            level: Level::Info,
            text: "robot 1 \"go to the north west corner\" -> (+1.10 N, -1.10 E) +- 0.03 m".into(),
        },
        Note {
            level: Level::Error,
            text: "there is no robot 4: the fleet has 3 (numbered 1 to 3)".into(),
        },
    ]);
    a
}

fn draw(app: &App, w: u16, h: u16) -> Buffer {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| view::render(f, app)).unwrap();
    t.backend().buffer().clone()
}

fn text(buf: &Buffer) -> String {
    let area = buf.area;
    let mut s = String::new();
    for y in 0..area.height {
        let row: String = (0..area.width).map(|x| buf[(x, y)].symbol().to_string()).collect();
        s.push_str(row.trim_end());
        s.push('\n');
    }
    s
}

/// The screen against its snapshot in `snapshots/` (insta: a change fails the test and
/// writes a `.snap.new` beside it; `cargo insta review` or `INSTA_UPDATE=always` accepts it).
fn snapshot(name: &str, actual: &str) {
    insta::assert_snapshot!(name, actual);
}

#[test]
fn the_main_screen_at_80x24() {
    snapshot("main-80x24", &text(&draw(&app(false, true), 80, 24)));
}

#[test]
fn the_estop_is_on_screen_and_loud_when_engaged() {
    let buf = draw(&app(true, true), 80, 24);
    let top = text(&buf).lines().next().unwrap().to_string();
    assert!(top.contains("E-STOP ENGAGED: type release"), "{top}");
    let x = top.find("E-STOP").unwrap() as u16;
    assert_eq!(buf[(x, 0)].fg, Color::Red);
    snapshot("estop-80x24", &text(&buf));
}

#[test]
fn the_map_puts_north_up_and_east_right() {
    let buf = draw(&app(false, true), 80, 24);
    // The map's inside at 80x24: rows 2-13, columns 1-24 (the table starts at column 26).
    let inside = |c: char| -> Vec<(u16, u16)> {
        let mut at = Vec::new();
        for y in 2..14 {
            for x in 1..25 {
                if buf[(x, y)].symbol() == c.to_string() {
                    at.push((y, x));
                }
            }
        }
        at
    };
    let (one, two) = (inside('1'), inside('2'));
    assert_eq!((one.len(), two.len()), (1, 1), "{}", text(&buf));
    let ((y1, x1), (y2, x2)) = (one[0], two[0]);
    assert!(y1 < y2 && x1 < x2, "robot 1 (north, centre) above and left of robot 2 (south east)");
    assert!(x1 > 8 && x1 < 16, "robot 1 is at east 0: the middle column, not {x1}");
    assert!(inside('3').is_empty(), "robot 3 has no state: not drawn");
    // Robot 2 stands on its goal: the robot is drawn over the goal's `+`.
    assert_eq!(inside('+').len(), 1, "robot 1's goal only");
}

#[test]
fn no_color_leaves_no_colour_anywhere() {
    let buf = draw(&app(true, false), 80, 24);
    for cell in buf.content() {
        assert!(cell.fg == Color::Reset && cell.bg == Color::Reset, "coloured cell {cell:?}");
    }
    // Still visible: reverse video.
    assert!(text(&buf).lines().next().unwrap().contains("E-STOP ENGAGED"));
}

#[test]
fn help_covers_the_screen_centre_and_lists_the_keys() {
    let mut a = app(false, true);
    a.update(Action::ToggleHelp);
    let t = text(&draw(&a, 80, 24));
    for want in ["robot 2, go to the north west corner", "Esc", "release", "q  quit"] {
        assert!(t.contains(want), "{want}:\n{t}");
    }
    snapshot("help-80x24", &t);
}

#[test]
fn it_still_draws_when_the_terminal_is_tiny() {
    let t = text(&draw(&app(false, true), 30, 10));
    assert!(t.contains("murmur"), "{t}");
}

#[test]
fn typing_history_and_completion() {
    let mut a = app(false, true);
    for c in "robot 1, go to the north w".chars() {
        a.update(Action::Insert(c));
    }
    assert_eq!(a.update(Action::Complete), None);
    assert_eq!(a.input, "robot 1, go to the north west corner");
    let line = a.input.clone();
    assert_eq!(a.update(Action::Submit), Some(Request::Line(line.clone())));
    assert!(a.input.is_empty());
    assert_eq!(a.log.back().unwrap().text, format!("> {line}"));
    for c in "all, stop".chars() {
        a.update(Action::Insert(c));
    }
    a.update(Action::Submit);
    a.update(Action::HistoryUp);
    assert_eq!(a.input, "all, stop");
    a.update(Action::HistoryUp);
    assert_eq!(a.input, line);
    a.update(Action::HistoryDown);
    a.update(Action::HistoryDown);
    assert!(a.input.is_empty(), "past the newest: an empty line");
    a.update(Action::Insert('r'));
    a.update(Action::Insert('o'));
    a.update(Action::Complete);
    assert!(a.hint.contains("2 matches"), "{}", a.hint);
    a.update(Action::Backspace);
    assert_eq!(a.hint, KEYS_HINT);
    assert_eq!(a.update(Action::Submit), Some(Request::Line("robo".into())));
    assert_eq!(a.update(Action::Submit), None, "an empty line does nothing");
    assert_eq!(a.update(Action::EStop), Some(Request::EStop));
}

#[test]
fn long_notes_wrap_at_words_and_the_newest_stay_in_view() {
    assert_eq!(view::wrap("aa bb cc", 5), ["aa bb", "cc"]);
    assert_eq!(view::wrap("abcdefgh", 3), ["abc", "def", "gh"]);
    assert_eq!(view::wrap("", 5), [""]);
    let mut a = app(false, true);
    let question = "robot 3 \"reach the west\" -> (+0.00 N, -1.10 E), as the training task \"reach the west edge\" (cosine 0.93): this policy was not trained on this sentence. Move anyway? y / n";
    a.push_notes(vec![Note { level: Level::Ask, text: question.into() }]);
    let t = text(&draw(&a, 80, 24));
    assert!(t.contains("Move anyway? y / n"), "the question's end is on screen:\n{t}");
    assert!(t.contains("? robot 3 \"reach the west\""), "{t}");
}
