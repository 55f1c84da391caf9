//! Drawing the screen from [`App`] alone. 80x24 is the smallest layout it is made for: a
//! status line with the e-stop, the arena map beside the robot table, the log, the command
//! line and a hint line. `NO_COLOR` leaves bold and reverse video only.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Row, Table};
use ratatui::Frame;

use super::app::App;
use crate::operator::session::{FleetView, Level, RobotView};

/// Draw everything.
pub fn render(f: &mut Frame, app: &App) {
    let [status, middle, log, input, hint] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(8),
        Constraint::Length(7),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(f.area());
    let map_w = (middle.height.saturating_sub(2) * 2 + 2).min(middle.width / 2);
    let [map, table] =
        Layout::horizontal([Constraint::Length(map_w), Constraint::Min(20)]).areas(middle);
    f.render_widget(status_line(app), status);
    f.render_widget(arena_map(app, map), map);
    f.render_widget(robot_table(app), table);
    f.render_widget(log_lines(app, log), log);
    f.render_widget(Paragraph::new(format!("> {}", app.input)), input);
    f.set_cursor_position((input.x + 2 + app.input.chars().count() as u16, input.y));
    f.render_widget(hint_line(app), hint);
    if app.help {
        help(f, app);
    }
}

fn paint(app: &App, color: Color) -> Style {
    if app.color {
        Style::default().fg(color)
    } else {
        Style::default()
    }
}

fn status_line(app: &App) -> Paragraph<'static> {
    let v = &app.fleet;
    let left = format!(" murmur · {} · {} robots · {:.0} s ", v.fleet, v.robots.len(), v.clock);
    let (label, style) = if v.estop {
        let s = Style::default().add_modifier(Modifier::BOLD | Modifier::REVERSED);
        (" E-STOP ENGAGED: type release ", if app.color { s.fg(Color::Red) } else { s })
    } else {
        (
            " [Esc] E-STOP ",
            paint(app, Color::Yellow).add_modifier(Modifier::BOLD | Modifier::REVERSED),
        )
    };
    Paragraph::new(Line::from(vec![Span::raw(left), Span::styled(label, style)]))
}

/// The arena, north up: robots as their digit, goals as `+`.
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
    Paragraph::new(lines).block(Block::bordered().title(" N ^ arena "))
}

fn status_of(r: &RobotView, v: &FleetView) -> &'static str {
    match (r.position, &r.task, r.goal_distance()) {
        (None, _, _) => "no state",
        (Some(_), None, _) => "idle",
        (_, _, Some(d)) if d < v.arrive_distance => "arrived",
        _ => "moving",
    }
}

fn robot_table(app: &App) -> Table<'static> {
    let v = &app.fleet;
    let rows: Vec<Row> = v
        .robots
        .iter()
        .map(|r| {
            let at = r.position.map_or("-".into(), |p| format!("{:+.1},{:+.1}", p[0], p[1]));
            let task = r
                .task
                .as_ref()
                .map_or(String::new(), |(t, g)| format!("{t} ({:+.1},{:+.1})", g[0], g[1]));
            let status = status_of(r, v);
            let style = match status {
                "no state" => paint(app, Color::Red),
                "arrived" => paint(app, Color::Green),
                _ => Style::default(),
            };
            Row::new(vec![r.number.to_string(), r.name.clone(), at, status.to_string(), task])
                .style(style)
        })
        .collect();
    let widths = [
        Constraint::Length(1),
        Constraint::Length(12),
        Constraint::Length(10),
        Constraint::Length(8),
        Constraint::Min(10),
    ];
    Table::new(rows, widths)
        .header(
            Row::new(["#", "robot", "at N,E", "status", "task (goal N,E)"])
                .style(Style::default().add_modifier(Modifier::BOLD)),
        )
        .block(Block::bordered().title(" robots "))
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
        "y move anyway · n do not move · Esc E-STOP".to_string()
    } else {
        app.hint.clone()
    };
    Paragraph::new(text).style(Style::default().add_modifier(Modifier::DIM))
}

/// The help, over the middle of the screen.
pub const HELP: [&str; 15] = [
    "robot 2, go to the north west corner   one robot, any sentence",
    "robots 1 and 3, reach the top edge     several (1, 3 / 1-3)",
    "all, navigate to the SW corner         every robot",
    "stop | robot 2, stop                   stop and drop the task",
    "estop (or Esc, any time)               stop everything",
    "release                                end the e-stop",
    "status                                 each robot's place and task",
    "",
    "Before robots move, the log shows where a sentence was",
    "understood to point. If the decoders disagree, it asks: y / n.",
    "",
    "Tab  complete     Up/Down  history    Ctrl-U  clear line",
    "?    this help    q  quit (stops every robot)",
    "",
    "? or Enter closes this help",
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
