//! Keys to [`Action`]s. Esc is the e-stop whatever the screen shows (one key, reachable over
//! any SSH terminal). On an empty line single keys are shortcuts: `?` help, `q` quit, `y` / `n`
//! answer a question, `:` starts a command (typing does too).

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

use super::app::{Action, Mode};

/// What `key` means in `mode`; `None` for keys that do nothing.
pub fn action(key: KeyEvent, mode: Mode) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    // A line feed is Enter too: lines typed ahead while the console was still loading reach
    // it as "text, LF" (the terminal was not raw yet), and some terminals send LF for Enter.
    let code = match key.code {
        KeyCode::Char('j') if ctrl => KeyCode::Enter,
        other => other,
    };
    match code {
        KeyCode::Esc => Some(Action::EStop),
        KeyCode::Char('c' | 'd') if ctrl => Some(Action::Quit),
        KeyCode::Char('u') if ctrl => Some(Action::ClearLine),
        _ if mode.help => help_key(code),
        KeyCode::Enter => Some(Action::Submit),
        KeyCode::Backspace => Some(Action::Backspace),
        KeyCode::Up => Some(Action::HistoryUp),
        KeyCode::Down => Some(Action::HistoryDown),
        KeyCode::Tab => Some(Action::Complete),
        KeyCode::Char(c) if mode.input_empty => shortcut(c, mode),
        KeyCode::Char(c) if !ctrl => Some(Action::Insert(c)),
        _ => None,
    }
}

fn help_key(code: KeyCode) -> Option<Action> {
    matches!(code, KeyCode::Char('?' | 'q') | KeyCode::Enter).then_some(Action::ToggleHelp)
}

fn shortcut(c: char, mode: Mode) -> Option<Action> {
    match c {
        '?' => Some(Action::ToggleHelp),
        'q' => Some(Action::Quit),
        ':' => None,
        'y' | 'Y' if mode.asking => Some(Action::Answer(true)),
        'n' | 'N' if mode.asking => Some(Action::Answer(false)),
        c => Some(Action::Insert(c)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    const EMPTY: Mode = Mode { input_empty: true, help: false, asking: false };
    const TYPING: Mode = Mode { input_empty: false, help: false, asking: false };

    #[test]
    fn a_line_feed_submits_like_enter() {
        let lf = KeyEvent::new(KeyCode::Char('j'), KeyModifiers::CONTROL);
        assert_eq!(action(lf, TYPING), Some(Action::Submit));
        assert_eq!(action(key(KeyCode::Char('j')), TYPING), Some(Action::Insert('j')));
    }

    #[test]
    fn shortcuts_only_on_an_empty_line_and_esc_always_stops() {
        assert_eq!(action(key(KeyCode::Char('q')), EMPTY), Some(Action::Quit));
        assert_eq!(action(key(KeyCode::Char('q')), TYPING), Some(Action::Insert('q')));
        assert_eq!(action(key(KeyCode::Char('?')), EMPTY), Some(Action::ToggleHelp));
        assert_eq!(action(key(KeyCode::Char(':')), EMPTY), None);
        assert_eq!(action(key(KeyCode::Char('r')), EMPTY), Some(Action::Insert('r')));
        for mode in [EMPTY, TYPING, Mode { help: true, ..EMPTY }] {
            assert_eq!(action(key(KeyCode::Esc), mode), Some(Action::EStop), "{mode:?}");
        }
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action(ctrl_c, TYPING), Some(Action::Quit));
    }

    #[test]
    fn questions_take_y_or_n_and_help_closes_with_its_keys() {
        let asking = Mode { asking: true, ..EMPTY };
        assert_eq!(action(key(KeyCode::Char('y')), asking), Some(Action::Answer(true)));
        assert_eq!(action(key(KeyCode::Char('n')), asking), Some(Action::Answer(false)));
        assert_eq!(action(key(KeyCode::Char('y')), EMPTY), Some(Action::Insert('y')));
        let help = Mode { help: true, ..EMPTY };
        assert_eq!(action(key(KeyCode::Char('?')), help), Some(Action::ToggleHelp));
        assert_eq!(action(key(KeyCode::Char('x')), help), None, "help swallows other keys");
        assert_eq!(action(key(KeyCode::Tab), TYPING), Some(Action::Complete));
        assert_eq!(action(key(KeyCode::Up), TYPING), Some(Action::HistoryUp));
    }
}
