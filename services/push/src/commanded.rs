//! The velocity the radio commanded at a pose's time. The detector compares
//! each pose with the command then in force; taking the newest command for
//! every pose of a batch (as a process that woke late on a loaded machine
//! would) judges poses flown under the old command against the new one, and
//! a commitment that turns the blimp round looks like a push.

use std::collections::VecDeque;

/// Commands kept: about two seconds at the radio's 50 Hz.
const KEPT: usize = 128;

#[derive(Debug, Default)]
pub struct CommandHistory {
    /// (stamp_ns, commanded velocity), oldest first.
    commands: VecDeque<(u64, [f64; 2])>,
}

impl CommandHistory {
    /// A command published at `stamp_ns` (out-of-order ones are dropped).
    pub fn push(&mut self, stamp_ns: u64, velocity: [f64; 2]) {
        if self.commands.back().is_some_and(|&(t, _)| t > stamp_ns) {
            return;
        }
        if self.commands.len() >= KEPT {
            self.commands.pop_front();
        }
        self.commands.push_back((stamp_ns, velocity));
    }

    /// The command in force at `stamp_ns`: the newest not after it (the
    /// oldest kept if all are after it; zero before any). Older commands are
    /// forgotten, as poses come in order.
    pub fn at(&mut self, stamp_ns: u64) -> [f64; 2] {
        while self.commands.len() >= 2 && self.commands[1].0 <= stamp_ns {
            self.commands.pop_front();
        }
        self.commands.front().map_or([0.0; 2], |&(_, v)| v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_is_judged_against_the_command_in_force_at_its_time() {
        let mut h = CommandHistory::default();
        assert_eq!(h.at(5), [0.0, 0.0]);
        h.push(10, [0.3, 0.0]);
        h.push(20, [-0.3, 0.0]);
        // A batch read after both commands: the poses before the turn keep the old one.
        assert_eq!(h.at(15), [0.3, 0.0]);
        assert_eq!(h.at(19), [0.3, 0.0]);
        assert_eq!(h.at(20), [-0.3, 0.0]);
        assert_eq!(h.at(99), [-0.3, 0.0]);
        // Stale or out of order: ignored.
        h.push(18, [9.0, 9.0]);
        assert_eq!(h.at(100), [-0.3, 0.0]);
    }
}
