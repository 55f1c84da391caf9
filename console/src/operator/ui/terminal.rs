//! The terminal loop: one `tokio::select!` over terminal events, the control tick, and a
//! cancellation token that signals (SIGTERM, SIGHUP when the SSH link drops, SIGINT) trigger.
//! Every way out stops the robots first and gives the terminal back, a panic included.

use std::io::Stdout;
use std::time::{Duration, Instant};

use crossterm::event::{Event, EventStream};
use crossterm::terminal::{
    disable_raw_mode, enable_raw_mode, EnterAlternateScreen, LeaveAlternateScreen,
};
use crossterm::{cursor, execute};
use futures_util::StreamExt;
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use tokio::time::MissedTickBehavior;
use tokio_util::sync::CancellationToken;

use super::app::{App, Request};
use super::{keys, view};
use crate::operator::session::{Flow, Level, Note, Session};
use crate::operator::FlagThreshold;

/// How the loop runs.
#[derive(Debug, Clone, Copy)]
pub struct LoopSettings {
    /// Control and redraw tick.
    pub tick: Duration,
    /// Simulated seconds per real second (a simulated fleet only).
    pub speed: f64,
}

/// Raw mode and the alternate screen while alive; restored on drop and on panic.
struct TerminalGuard;

impl TerminalGuard {
    fn enter() -> anyhow::Result<Self> {
        enable_raw_mode()?;
        if let Err(e) = execute!(std::io::stdout(), EnterAlternateScreen) {
            restore();
            return Err(e.into());
        }
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore();
            previous(info);
        }));
        Ok(Self)
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore();
    }
}

fn restore() {
    let _ = disable_raw_mode();
    let _ = execute!(std::io::stdout(), LeaveAlternateScreen, cursor::Show);
}

/// Cancel `token` on SIGTERM, SIGHUP or SIGINT.
fn watch_signals(token: CancellationToken) -> anyhow::Result<()> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut streams = [
        signal(SignalKind::terminate())?,
        signal(SignalKind::hangup())?,
        signal(SignalKind::interrupt())?,
    ];
    tokio::spawn(async move {
        let [a, b, c] = &mut streams;
        tokio::select! {
            _ = a.recv() => {}
            _ = b.recv() => {}
            _ = c.recv() => {}
        }
        token.cancel();
    });
    Ok(())
}

/// Run the TUI until the operator quits or a signal arrives; robots are stopped on the way out.
pub async fn run(session: &mut Session, mut app: App, set: LoopSettings) -> anyhow::Result<()> {
    let cancel = CancellationToken::new();
    watch_signals(cancel.clone())?;
    let guard = TerminalGuard::enter()?;
    let result = event_loop(session, &mut app, set, &cancel).await;
    session.shutdown();
    drop(guard);
    result
}

async fn event_loop(
    session: &mut Session,
    app: &mut App,
    set: LoopSettings,
    cancel: &CancellationToken,
) -> anyhow::Result<()> {
    let mut terminal: Terminal<CrosstermBackend<Stdout>> =
        Terminal::new(CrosstermBackend::new(std::io::stdout()))?;
    let mut events = EventStream::new();
    let mut ticker = tokio::time::interval(set.tick);
    ticker.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let speed = if session.simulated() { set.speed } else { 1.0 };
    let mut last = Instant::now();
    loop {
        terminal.draw(|f| view::render(f, app))?;
        tokio::select! {
            () = cancel.cancelled() => return Ok(()),
            _ = ticker.tick() => {
                let dt = last.elapsed().as_secs_f64() * speed;
                last = Instant::now();
                app.push_notes(session.tick(dt));
                app.set_fleet(session.view());
            }
            event = events.next() => match event {
                Some(Ok(Event::Key(key))) => {
                    let Some(action) = keys::action(key, app.mode()) else { continue };
                    let Some(request) = app.update(action) else { continue };
                    if handle(session, app, request) == Flow::Quit {
                        return Ok(());
                    }
                }
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(anyhow::anyhow!("reading the terminal: {e}")),
                None => return Ok(()),
            }
        }
    }
}

/// Carry out `request` on the session and show what it said.
pub fn handle(session: &mut Session, app: &mut App, request: Request) -> Flow {
    let (notes, flow) = match request {
        Request::Line(line) => session.submit(&line),
        Request::EStop => (session.estop(), Flow::Continue),
        Request::Answer(yes) => (session.answer(yes), Flow::Continue),
        Request::Quit => (session.shutdown(), Flow::Quit),
    };
    app.push_notes(notes);
    app.set_fleet(session.view());
    flow
}

/// The first log lines: the fleet, and a warning when a decoding stage has no flag threshold
/// (every sentence will be asked about; better said once up front than at every line).
pub fn welcome(robots: usize, flag: Option<FlagThreshold>) -> Vec<Note> {
    let mut notes = vec![Note {
        level: Level::Info,
        text: format!(
            "{robots} robots ready. Try \"robot 1, go to the north west corner\"; ? for help"
        ),
    }];
    if flag == Some(FlagThreshold::Missing) {
        notes.push(Note {
            level: Level::Warn,
            text: "this policy's stage has no flag threshold: every sentence is asked about \
                   first (--flag-spread M sets one)"
                .into(),
        });
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_welcome_warns_once_when_a_decoding_stage_has_no_flag_threshold() {
        let levels = |f| welcome(3, f).iter().map(|n| n.level).collect::<Vec<_>>();
        assert_eq!(levels(None), vec![Level::Info]);
        assert_eq!(levels(Some(FlagThreshold::Calibrated(0.14))), vec![Level::Info]);
        assert_eq!(levels(Some(FlagThreshold::Missing)), vec![Level::Info, Level::Warn]);
        assert!(welcome(3, Some(FlagThreshold::Missing))[1].text.contains("--flag-spread M"));
    }
}
