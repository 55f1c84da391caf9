//! Screens rendered into ratatui's `TestBackend` and compared with the insta snapshots in
//! `snapshots/`, plus the view state's key handling.
#![allow(clippy::unwrap_used)]

use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::style::Color;
use ratatui::Terminal;

use super::app::{Action, App, Request, KEYS_HINT};
use super::view;
use crate::operator::session::{Arrival, FleetView, Level, LinkView, Note, RobotStatus, RobotView};

fn robot(
    number: usize,
    p: Option<[f64; 2]>,
    task: Option<(&str, [f64; 2])>,
    status: RobotStatus,
) -> RobotView {
    RobotView {
        number,
        name: format!("robomaster_{number}"),
        position: p,
        task: task.map(|(t, g)| (t.to_string(), g)),
        goal_name: task.map(|(_, g)| if g[1] < 0.0 { "NW corner" } else { "SE corner" }.into()),
        status,
        arrival: match status {
            RobotStatus::Arrived => Some(Arrival::Took(6.4)),
            RobotStatus::Moving => Some(Arrival::In(3.0)),
            _ => None,
        },
    }
}

fn fleet(estop: bool) -> FleetView {
    let (one, two) = if estop {
        (RobotStatus::EStopped, RobotStatus::NotStopped)
    } else {
        (RobotStatus::Moving, RobotStatus::Arrived)
    };
    FleetView {
        fleet: "sim".into(),
        robots: vec![
            robot(1, Some([0.95, 0.0]), Some(("go to the north west corner", [1.1, -1.1])), one),
            robot(2, Some([-1.05, 1.05]), Some(("reach the SE corner", [-1.1, 1.1])), two),
            robot(3, None, None, RobotStatus::Stale),
        ],
        estop,
        clock: 12.0,
        arena_half: 1.9,
        arrive_distance: 0.25,
        question: None,
        link: LinkView { state_age: Some(0.02), rate_hz: Some(1.0), latency_ms: Some(1.4) },
        paths: vec![vec![[1.0, -0.3], [1.05, -0.7]], vec![], vec![]],
        places: vec![[1.1, -1.1], [-1.1, 1.1], [0.0, 1.1], [-0.5, -0.5]],
        trails: vec![vec![[0.55, 0.0], [0.75, 0.0]], vec![], vec![]],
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
    assert_eq!(inside('·').len(), 2, "robot 1's predicted path:\n{}", text(&buf));
}

#[test]
fn the_table_shows_every_number_at_80x24_and_uses_the_width_at_120() {
    let t = text(&draw(&app(false, true), 80, 24));
    let row =
        |t: &str, n: &str| t.lines().find(|l| l.contains(&format!("│{n} "))).unwrap().to_string();
    let one = row(&t, "1");
    for want in ["+0.9,+0.0", "1.11", "moving", "~3s", "NW corner"] {
        assert!(one.contains(want), "{want} in {one:?}\n{t}");
    }
    let two = row(&t, "2");
    for want in ["-1.1,+1.1", "0.07", "arrived", "6.4s", "SE corner"] {
        assert!(two.contains(want), "{want} in {two:?}");
    }
    assert!(row(&t, "3").contains("stale"), "{t}");
    let mut late = app(false, true);
    late.fleet.robots[0].arrival = Some(Arrival::In(0.2));
    assert!(row(&text(&draw(&late, 80, 24)), "1").contains(" due "), "past its predicted time");
    let wide = text(&draw(&app(false, true), 120, 40));
    let one = row(&wide, "1");
    for want in ["+0.95,+0.00", "go to the north west"] {
        assert!(one.contains(want), "{want} in {one:?}\n{wide}");
    }
    let widest = text(&draw(&app(false, true), 160, 40));
    assert!(row(&widest, "1").contains("robomaster_1"), "{widest}");
    let top = wide.lines().next().unwrap();
    for want in ["murmur · sim", "1.0 Hz", "act 1.4 ms", "state 0.02 s old", "[Esc] E-STOP"] {
        assert!(top.contains(want), "{want} in {top:?}");
    }
}

#[test]
fn a_robot_still_moving_under_the_estop_is_loud_in_colour_and_without() {
    for color in [true, false] {
        let buf = draw(&app(true, color), 80, 24);
        let t = text(&buf);
        let y = t.lines().position(|l| l.contains("NOT STOPPED")).expect("shown") as u16;
        let x = t.lines().nth(y as usize).unwrap().find("NOT STOPPED").unwrap();
        let x = t.lines().nth(y as usize).unwrap()[..x].chars().count() as u16;
        let cell = &buf[(x, y)];
        assert!(cell.modifier.contains(ratatui::style::Modifier::REVERSED), "{cell:?}");
        if color {
            assert_eq!(cell.fg, Color::Red);
        }
        assert!(t.contains("e-stopped"), "{t}");
    }
}

#[test]
fn a_window_too_small_says_so_and_keeps_the_estop() {
    let t = text(&draw(&app(false, true), 50, 12));
    assert!(t.contains("[Esc] E-STOP") && t.contains("murmur needs 60x18"), "{t}");
}

#[test]
fn the_log_keeps_its_newest_notes_in_view_when_the_oldest_wraps() {
    let mut a = app(false, true);
    let long = "robot 1 \"scoot over to the upper left hand corner\" -> (+1.10 N, -1.10 E) +- 0.01 m, arrives in ~6 s (path on the map), and some more words so that it wraps";
    a.push_notes(vec![Note { level: Level::Info, text: long.into() }]);
    for i in 1..=4 {
        a.push_notes(vec![Note { level: Level::Info, text: format!("note {i}") }]);
    }
    let t = text(&draw(&a, 80, 24));
    assert!(t.contains("note 4"), "the newest note is on screen:\n{t}");
    assert!(t.contains("note 1"), "{t}");
    snapshot("log-80x24", &t);
}

#[test]
fn a_tall_window_shows_more_of_the_log() {
    let mut a = app(false, true);
    for i in 1..=14 {
        a.push_notes(vec![Note { level: Level::Info, text: format!("note {i:02}") }]);
    }
    let shown = |w, h| {
        let t = text(&draw(&a, w, h));
        (1..=14).filter(|i| t.contains(&format!("note {i:02}"))).count()
    };
    assert_eq!(shown(80, 24), 6, "six lines at 80x24");
    assert_eq!(shown(120, 40), 14, "fourteen at 120x40");
    let t = text(&draw(&a, 120, 40));
    assert!(t.contains("note 14") && t.contains("robots"), "{t}");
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
    a.update(Action::ToggleHelp);
    assert!(a.help);
    assert_eq!(a.update(Action::EStop), Some(Request::EStop));
    assert!(!a.help, "Esc closes the help as it stops the robots");
    assert!(t.contains("? robot 3 \"reach the west\""), "{t}");
}
