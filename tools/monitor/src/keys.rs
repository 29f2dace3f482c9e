//! What each key does, apart from the terminal so a test can check it.

/// An operator's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Engage the emergency stop for every radio (as `hint-radio estop`).
    EngageEStop,
    /// Release it (as `hint-radio estop --reset`): a capital R, so it is not hit by chance.
    ReleaseEStop,
    Quit,
}

/// `e` or space: e-stop; `R`: release; `q`, Esc or Ctrl-C: quit.
pub fn action(key: char, ctrl: bool) -> Option<Action> {
    match (key, ctrl) {
        ('c', true) => Some(Action::Quit),
        (_, true) => None,
        ('e' | 'E' | ' ', false) => Some(Action::EngageEStop),
        ('R', false) => Some(Action::ReleaseEStop),
        ('q' | 'Q' | '\x1b', false) => Some(Action::Quit),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn e_stops_only_capital_r_releases_and_q_quits() {
        assert_eq!(action('e', false), Some(Action::EngageEStop));
        assert_eq!(action(' ', false), Some(Action::EngageEStop));
        assert_eq!(action('R', false), Some(Action::ReleaseEStop));
        assert_eq!(action('r', false), None);
        assert_eq!(action('q', false), Some(Action::Quit));
        assert_eq!(action('c', true), Some(Action::Quit));
        assert_eq!(action('e', true), None);
    }
}
