//! The CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID): what a step
//! cost this thread, whatever else the machine is running.

use std::time::Duration;

pub struct ThreadTime(Duration);

fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl ThreadTime {
    pub fn now() -> Self {
        Self(thread_cpu_time())
    }

    pub fn elapsed_s(&self) -> f64 {
        (thread_cpu_time() - self.0).as_secs_f64()
    }

    /// This reading in seconds.
    pub fn seconds(&self) -> f64 {
        self.0.as_secs_f64()
    }
}
