//! A team of two threads for the per-vehicle stages of a step: the caller's thread and one
//! helper that spins between jobs instead of sleeping. On a small virtual machine, waking a
//! sleeping worker (a futex and a reschedule) costs more than the per-vehicle stages of a
//! step save; a helper that keeps spinning through the serial physics step and the observers
//! between steps is there when the next stage starts. After a while without work it parks, and
//! the next job wakes it.
//!
//! [`Team::join`] runs one closure on the helper and one on the caller and returns when both
//! are done, so the closures may borrow the caller's stack: the job is handed over as a raw
//! pointer that is only dereferenced while `join` waits for it.

use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long the helper spins for the next job before it parks.
const SPIN: Duration = Duration::from_millis(2);

type Job = *mut (dyn FnMut() + Send);

struct Shared {
    /// The job of the current epoch, written before `posted` is raised.
    job: UnsafeCell<Option<Job>>,
    posted: AtomicU64,
    done: AtomicU64,
    panicked: AtomicBool,
    stop: AtomicBool,
}

// SAFETY: `job` is written by the caller only while the helper is idle (before raising `posted`
// with Release) and read by the helper only after seeing `posted` (Acquire); the caller waits for
// `done` (Acquire) before the job's borrow ends.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// The caller's thread plus one spinning helper.
pub(crate) struct Team {
    shared: Arc<Shared>,
    helper: Option<JoinHandle<()>>,
    epoch: u64,
}

impl Team {
    /// Starts the helper thread.
    pub(crate) fn new() -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            job: UnsafeCell::new(None),
            posted: AtomicU64::new(0),
            done: AtomicU64::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let s = shared.clone();
        let helper = std::thread::Builder::new()
            .name("dronecoil-team".into())
            .spawn(move || helper_loop(&s))?;
        Ok(Self {
            shared,
            helper: Some(helper),
            epoch: 0,
        })
    }

    /// Runs `on_helper` on the helper thread and `on_caller` here, and returns when both are done.
    /// A panic on the helper is resumed here.
    pub(crate) fn join<A, B>(&mut self, mut on_helper: A, on_caller: B)
    where
        A: FnMut() + Send,
        B: FnOnce(),
    {
        let job: &mut (dyn FnMut() + Send) = &mut on_helper;
        // SAFETY: the lifetime is erased only for the hand-over; `join` does not return before
        // the helper has finished with the job (`done` reaches this epoch).
        let job: Job = unsafe { std::mem::transmute::<&mut (dyn FnMut() + Send), Job>(job) };
        self.epoch += 1;
        // SAFETY: the helper is idle (it finished the previous epoch), so nothing reads `job`.
        unsafe { *self.shared.job.get() = Some(job) };
        self.shared.posted.store(self.epoch, Ordering::Release);
        if let Some(h) = &self.helper {
            h.thread().unpark();
        }
        // Wait for the helper even if the caller's half panics: the job borrows this frame.
        let mine = catch_unwind(AssertUnwindSafe(on_caller));
        while self.shared.done.load(Ordering::Acquire) != self.epoch {
            std::hint::spin_loop();
        }
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if self.shared.panicked.swap(false, Ordering::AcqRel) {
            panic!("a per-vehicle stage panicked on the helper thread");
        }
    }
}

fn helper_loop(s: &Shared) {
    let mut seen = 0u64;
    loop {
        let started = Instant::now();
        let mut spins = 0u32;
        let epoch = loop {
            let p = s.posted.load(Ordering::Acquire);
            if p != seen {
                break p;
            }
            if s.stop.load(Ordering::Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            // The clock only every 256 spins: reading it is far slower than a spin.
            if !spins.is_multiple_of(256) || started.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park_timeout(Duration::from_millis(50));
            }
        };
        seen = epoch;
        // SAFETY: the caller wrote the job before raising `posted` and waits for `done`.
        if let Some(job) = unsafe { *s.job.get() } {
            let run = AssertUnwindSafe(|| unsafe { (*job)() });
            if catch_unwind(run).is_err() {
                s.panicked.store(true, Ordering::Release);
            }
        }
        s.done.store(epoch, Ordering::Release);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(h) = self.helper.take() {
            h.thread().unpark();
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_halves_run_and_see_the_callers_borrows() {
        let mut team = Team::new().unwrap();
        let mut v: Vec<u64> = (0..1000).collect();
        for round in 0..200u64 {
            let (a, b) = v.split_at_mut(500);
            team.join(
                || a.iter_mut().for_each(|x| *x += round),
                || b.iter_mut().for_each(|x| *x += 2 * round),
            );
        }
        let s: u64 = (0..200).sum();
        assert_eq!(v[0], s);
        assert_eq!(v[999], 999 + 2 * s);
    }
}
