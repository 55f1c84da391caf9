//! Drawing the screen from [`App`] alone. 80x24 is the smallest layout it is made for: a
//! status line with the e-stop, the arena map beside the robot table, the log, the command
//! line and a hint line. `NO_COLOR` leaves bold and reverse video only.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Cell, Clear, Paragraph, Row, Table};
use ratatui::Frame;

use super::app::App;
use crate::operator::session::{Arrival, Level, RobotStatus, RobotView};

/// The smallest window that shows the e-stop, the table's numbers and the prompt.
pub const MIN_SIZE: (u16, u16) = (60, 18);

/// Draw everything.
pub fn render(f: &mut Frame, app: &App) {
    let area = f.area();
    if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
        too_small(f, app);
        return;
    }
    let [status, middle, log, input, hint] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(8),
        Constraint::Length(log_height(area.height)),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(f.area());
    // The map keeps its aspect up to half the width, two fifths on wide screens, so the
    // table gains the room.
    let share = if middle.width >= 100 { middle.width * 2 / 5 } else { middle.width / 2 };
    let map_w = (middle.height.saturating_sub(2) * 2 + 2).min(share);
    let [map, table] =
        Layout::horizontal([Constraint::Length(map_w), Constraint::Min(20)]).areas(middle);
    status_line(f, app, status);
    f.render_widget(arena_map(app, map), map);
    f.render_widget(robot_table(app, table.width.saturating_sub(2)), table);
    f.render_widget(log_lines(app, log), log);
    f.render_widget(Paragraph::new(format!("> {}", app.input)), input);
    f.set_cursor_position((input.x + 2 + app.input.chars().count() as u16, input.y));
    f.render_widget(hint_line(app), hint);
    if app.help {
        help(f, app);
    }
}

/// The log's rows: 7 up to 24 rows of terminal, then half of each row more, up to 16, so a
/// tall window shows more of what was said and asked.
fn log_height(rows: u16) -> u16 {
    (7 + rows.saturating_sub(24) / 2).min(16)
}

fn paint(app: &App, color: Color) -> Style {
    if app.color {
        Style::default().fg(color)
    } else {
        Style::default()
    }
}

/// A window too small for the layout: say so, with the e-stop key, in what room there is.
fn too_small(f: &mut Frame, app: &App) {
    let area = f.area();
    let (label, style) = estop_label(app);
    let text = vec![
        Line::from(Span::styled(label, style)),
        Line::raw(format!(
            "window {}x{}: murmur needs {}x{} to show the robots and the prompt; Esc still \
             stops every robot",
            area.width, area.height, MIN_SIZE.0, MIN_SIZE.1
        )),
    ];
    f.render_widget(Paragraph::new(text).wrap(ratatui::widgets::Wrap { trim: true }), area);
}

fn estop_label(app: &App) -> (&'static str, Style) {
    if app.fleet.estop {
        let s = Style::default().add_modifier(Modifier::BOLD | Modifier::REVERSED);
        (" E-STOP ENGAGED: type release ", if app.color { s.fg(Color::Red) } else { s })
    } else {
        (
            " [Esc] E-STOP ",
            paint(app, Color::Yellow).add_modifier(Modifier::BOLD | Modifier::REVERSED),
        )
    }
}

/// The fleet, its clock and the link's health on the left; the e-stop, never cut, on the
/// right.
fn status_line(f: &mut Frame, app: &App, area: Rect) {
    let v = &app.fleet;
    let (label, style) = estop_label(app);
    // Most important first; what does not fit beside the e-stop is left out.
    let mut parts =
        vec![v.fleet.clone(), format!("{} robots", v.robots.len()), format!("{:.0} s", v.clock)];
    parts.extend(v.link.state_age.map(|a| format!("state {a:.2} s old")));
    parts.extend(v.link.rate_hz.map(|hz| format!("{hz:.1} Hz")));
    parts.extend(v.link.latency_ms.map(|ms| {
        let digits = if ms < 1.0 { 2 } else { 1 };
        format!("act {ms:.digits$} ms")
    }));
    parts.push("murmur".into());
    let room = usize::from(area.width).saturating_sub(label.len() + 2);
    let mut shown: Vec<&str> = Vec::new();
    for p in &parts {
        let len: usize =
            shown.iter().map(|s| s.chars().count() + 3).sum::<usize>() + p.chars().count();
        if len <= room {
            shown.push(p);
        }
    }
    // "murmur" leads when it fits.
    if shown.last() == Some(&"murmur") {
        shown.rotate_right(1);
    }
    let left = format!(" {}", shown.join(" · "));
    let [l, r] = Layout::horizontal([Constraint::Min(0), Constraint::Length(label.len() as u16)])
        .areas(area);
    f.render_widget(Paragraph::new(left), l);
    f.render_widget(Paragraph::new(Span::styled(label, style)), r);
}

/// The arena, north up: robots as their digit, goals as `+`, the site's places as `o`, the
/// plan's paths as `·` and each robot's last few places as `.`.
fn arena_map(app: &App, area: Rect) -> Paragraph<'static> {
    let (w, h) = (area.width.saturating_sub(2) as usize, area.height.saturating_sub(2) as usize);
    let mut grid = vec![vec![' '; w]; h];
    let v = &app.fleet;
    let cell = |p: [f64; 2]| -> Option<(usize, usize)> {
        if w == 0 || h == 0 {
            return None;
        }
        let half = v.arena_half.max(1e-6);
        let row = ((half - p[0]) / (2.0 * half) * (h - 1) as f64).round();
        let col = ((p[1] + half) / (2.0 * half) * (w - 1) as f64).round();
        (row >= 0.0 && col >= 0.0).then(|| ((row as usize).min(h - 1), (col as usize).min(w - 1)))
    };
    // Later marks draw over earlier ones: places, trails, the plan, goals, then robots.
    let places = v.places.iter().map(|p| (*p, 'o'));
    let trails = v.trails.iter().flatten().map(|p| (*p, '.'));
    let paths = v.paths.iter().flatten().map(|p| (*p, '·'));
    for (p, mark) in places.chain(trails).chain(paths) {
        if let Some((row, col)) = cell(p) {
            grid[row][col] = mark;
        }
    }
    for r in &v.robots {
        if let Some((row, col)) = r.task.as_ref().and_then(|t| cell(t.1)) {
            grid[row][col] = '+';
        }
    }
    for r in &v.robots {
        if let Some((row, col)) = r.position.and_then(cell) {
            grid[row][col] = char::from_digit(r.number as u32 % 10, 10).unwrap_or('?');
        }
    }
    let lines: Vec<Line> =
        grid.into_iter().map(|row| Line::raw(row.into_iter().collect::<String>())).collect();
    // The legend in the title, as much of it as the map's width holds.
    let plan = v.paths.iter().any(|p| !p.is_empty());
    let title = match (w >= 30, plan) {
        (true, true) => " N ^  o place + goal · plan ",
        (true, false) => " N ^  o place + goal . trail ",
        (false, true) => " N ^ arena · plan ",
        (false, false) => " N ^ arena ",
    };
    Paragraph::new(lines).block(Block::bordered().title(title))
}

/// The table's columns for an inside `width`: numbers first and never cut, the goal, then the
/// task text in what is left; wider tables show two decimals, the widest each robot's name.
fn robot_table(app: &App, width: u16) -> Table<'static> {
    let (wide, named) = (width >= 64, width >= 90);
    let rows: Vec<Row> = app.fleet.robots.iter().map(|r| robot_row(app, r, wide, named)).collect();
    let at_w = if wide { 11 } else { 9 };
    let mut widths = vec![Constraint::Length(1)];
    let mut header = vec!["#"];
    if named {
        widths.push(Constraint::Length(12));
        header.push("robot");
    }
    widths.extend([
        Constraint::Length(at_w),
        Constraint::Length(5),
        Constraint::Length(11),
        Constraint::Length(5),
        // A place name, or coordinates as wide as the "at" column's.
        Constraint::Length(if named { 17 } else { at_w.max(10) }),
        Constraint::Min(4),
    ]);
    header.extend(["at N,E", "to go", "status", "ETA", "goal", "task"]);
    Table::new(rows, widths)
        .header(Row::new(header).style(Style::default().add_modifier(Modifier::BOLD)))
        .block(Block::bordered().title(" robots "))
}

fn robot_row(app: &App, r: &RobotView, wide: bool, named: bool) -> Row<'static> {
    let xy = |p: [f64; 2]| {
        if wide {
            format!("{:+.2},{:+.2}", p[0], p[1])
        } else {
            format!("{:+.1},{:+.1}", p[0], p[1])
        }
    };
    let at = r.position.map_or("-".into(), xy);
    let to_go = r.goal_distance().map_or(String::new(), |d| format!("{d:.2}"));
    let eta = match r.arrival {
        // Past its predicted time and not there yet: due, not "~0s".
        Some(Arrival::In(t)) if t < 0.5 => "due".into(),
        Some(Arrival::In(t)) => format!("~{t:.0}s"),
        Some(Arrival::Took(t)) => format!("{t:.1}s"),
        None => String::new(),
    };
    let goal = match (&r.goal_name, &r.task) {
        (Some(n), _) => n.clone(),
        (None, Some((_, g))) => xy(*g),
        (None, None) => String::new(),
    };
    let task = r.task.as_ref().map_or(String::new(), |(t, _)| t.clone());
    let status = Cell::from(r.status.label()).style(status_style(app, r.status));
    let mut cells = vec![Cell::from(r.number.to_string())];
    if named {
        cells.push(Cell::from(r.name.clone()));
    }
    cells.extend([Cell::from(at), Cell::from(to_go), status, Cell::from(eta), Cell::from(goal)]);
    cells.push(Cell::from(task));
    Row::new(cells)
}

fn status_style(app: &App, s: RobotStatus) -> Style {
    match s {
        RobotStatus::NotStopped => {
            paint(app, Color::Red).add_modifier(Modifier::BOLD | Modifier::REVERSED)
        }
        RobotStatus::Stale => paint(app, Color::Red),
        RobotStatus::Arrived => paint(app, Color::Green),
        RobotStatus::EStopped | RobotStatus::Stopped => paint(app, Color::Yellow),
        _ => Style::default(),
    }
}

/// The newest notes that fit, each wrapped at word boundaries to the width (a question or an
/// error is read whole, not cut at the edge).
fn log_lines(app: &App, area: Rect) -> Paragraph<'static> {
    let (rows, width) = (area.height.saturating_sub(1) as usize, area.width as usize);
    let mut lines: Vec<Line> = Vec::new();
    for n in app.log.iter().rev() {
        let (tag, color) = match n.level {
            Level::Info => ("  ", Color::Reset),
            Level::Warn => ("~ ", Color::Yellow),
            Level::Error => ("! ", Color::Red),
            Level::Ask => ("? ", Color::Cyan),
        };
        let wrapped = wrap(&n.text, width.saturating_sub(2).max(8));
        for (i, part) in wrapped.into_iter().enumerate().rev() {
            let lead = if i == 0 { tag } else { "  " };
            lines.push(Line::styled(format!("{lead}{part}"), paint(app, color)));
        }
        if lines.len() >= rows {
            break;
        }
    }
    // Gathered newest first: keep the first `rows` (the oldest note shown may lose its top).
    lines.truncate(rows);
    let lines: Vec<Line> = lines.into_iter().rev().collect();
    Paragraph::new(lines).block(Block::default().borders(Borders::TOP).title(" log "))
}

/// Greedy word wrap at `width` characters; a word longer than the width is split.
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let mut word: Vec<char> = word.chars().collect();
        while word.len() > width {
            if !line.is_empty() {
                out.push(std::mem::take(&mut line));
            }
            out.push(word.drain(..width).collect());
        }
        let word: String = word.into_iter().collect();
        let len = line.chars().count();
        if len > 0 && len + 1 + word.chars().count() > width {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(&word);
    }
    out.push(line);
    out
}

fn hint_line(app: &App) -> Paragraph<'static> {
    let text = if app.fleet.question.is_some() && app.input.is_empty() {
        "y move · n do not move · Esc E-STOP".to_string()
    } else {
        app.hint.clone()
    };
    Paragraph::new(text).style(Style::default().add_modifier(Modifier::DIM))
}

/// The help, over the middle of the screen.
pub const HELP: [&str; 20] = [
    "robot 2, go to the north west corner   one robot, any sentence",
    "robots 1 and 3, reach the top edge     several (1, 3 / 1-3)",
    "all, navigate to the SW corner         every robot",
    "robot 1, go to 0.5, -0.3               a point: north, east in m",
    "robot 1, move 0.5 m north | 30 cm left from where it is",
    "robot 1, come back                     to where its task started",
    "robot 1, go to robot 2 | follow robot 2",
    "all, spread out | gather at <place> | line up along the north edge",
    "robot 1, go to <place>, then <place>   legs (also: wait 5 s, then)",
    "robot 2, patrol between <place> and <place>     until stopped",
    "swap robots 1 and 2 | cancel (queues) | undo (the last command)",
    "stop | robot 2, stop                   stop and drop the task",
    "estop (or Esc, any time)               stop everything",
    "release                                end the e-stop",
    "status | places                        the robots | the places",
    "Each task shows its goal and plan (paths, arrival); unsure: y / n.",
    "Map: 1-9 robots  + goals  o places  · plan  . trails (north up)",
    "Tab  complete     Up/Down  history    Ctrl-U  clear line",
    "?    this help    q  quit (stops every robot)",
    "? or Enter closes this help (Esc: e-stop, closes it too)",
];

fn help(f: &mut Frame, app: &App) {
    let area = f.area();
    let w = 68.min(area.width);
    let h = (HELP.len() as u16 + 2).min(area.height);
    let rect = Rect { x: (area.width - w) / 2, y: (area.height - h) / 2, width: w, height: h };
    let lines: Vec<Line> = HELP.iter().map(|l| Line::raw(*l)).collect();
    f.render_widget(Clear, rect);
    f.render_widget(
        Paragraph::new(lines)
            .block(Block::bordered().title(" help ").border_style(paint(app, Color::Cyan))),
        rect,
    );
}
