//! The one clock every header stamp uses.

/// Nanoseconds of `CLOCK_MONOTONIC`.
///
/// Every process on one host reads the same monotonic clock, so a stamp made
/// in one process can be subtracted from `monotonic_ns()` in another to get a
/// latency; wall-clock time would jump with NTP. Across hosts (a bridge) the
/// stamps are not comparable.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0, "clock_gettime(CLOCK_MONOTONIC) failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_monotonic_clock_never_goes_back() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(a > 0);
        assert!(b >= a, "{b} < {a}");
    }
}
