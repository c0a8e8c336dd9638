//! A sensor's rate and latency: [`SampleClock`] says when a reading is due; [`Delay`] holds the
//! readings, stamped with the time they measured, in a ring allocated once and releases each once
//! `latency` has passed — at the step it has, whatever the sensor's own rate.

/// When a sensor of a fixed rate takes its next reading.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SampleClock {
    period_s: f64,
    next_s: f64,
}

impl SampleClock {
    /// A clock of `rate_hz`, its first reading at t = 0.
    pub(crate) fn new(rate_hz: f64) -> Self {
        Self {
            period_s: 1.0 / rate_hz,
            next_s: 0.0,
        }
    }

    /// The sample period, s.
    pub(crate) fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Whether a reading is due at `t_s`.
    pub(crate) fn due(&self, t_s: f64) -> bool {
        t_s + 1e-9 >= self.next_s
    }

    /// Books the reading that was due: the next one is a period later.
    pub(crate) fn advance(&mut self) {
        self.next_s += self.period_s;
    }

    /// Whether a reading is due at `t_s`, booking it when it is.
    pub(crate) fn tick(&mut self, t_s: f64) -> bool {
        let due = self.due(t_s);
        if due {
            self.advance();
        }
        due
    }
}

/// Holds timestamped values until their latency has passed.
#[derive(Debug, Clone)]
pub(crate) struct Delay<T: Copy> {
    ring: Vec<(f64, T)>,
    head: usize,
    len: usize,
    latency_s: f64,
}

impl<T: Copy> Delay<T> {
    /// A delay of `latency_s` for values pushed every `period_s` (`fill` only sizes the ring).
    pub(crate) fn new(latency_s: f64, period_s: f64, fill: T) -> Self {
        let capacity = (latency_s / period_s).ceil().max(0.0) as usize + 2;
        Self {
            ring: vec![(f64::NEG_INFINITY, fill); capacity],
            head: 0,
            len: 0,
            latency_s,
        }
    }

    /// Holds `value`, measured at `t_s` (the oldest is dropped if the ring is full).
    pub(crate) fn push(&mut self, t_s: f64, value: T) {
        let n = self.ring.len();
        if self.len == n {
            self.head = (self.head + 1) % n;
            self.len -= 1;
        }
        self.ring[(self.head + self.len) % n] = (t_s, value);
        self.len += 1;
    }

    /// The oldest value whose latency has passed at `now_s`, with the time it measured.
    pub(crate) fn pop_ready(&mut self, now_s: f64) -> Option<(f64, T)> {
        if self.len == 0 {
            return None;
        }
        let (t, v) = self.ring[self.head];
        if t + self.latency_s > now_s + 1e-9 {
            return None;
        }
        self.head = (self.head + 1) % self.ring.len();
        self.len -= 1;
        Some((t, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_out_after_the_latency_not_after_a_whole_period() {
        // 10 Hz readings 50 ms late, stepped at 1 ms: each comes out 50 ms after it measured.
        let mut d = Delay::new(0.05, 0.1, 0.0);
        let mut out = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 0.001;
            if k % 100 == 0 {
                d.push(t, t);
            }
            if let Some((tm, v)) = d.pop_ready(t) {
                out.push((t, tm, v));
            }
        }
        assert_eq!(out.len(), 3);
        for (t, tm, v) in out {
            assert!((t - tm - 0.05).abs() < 1e-9 && v == tm);
        }
        let mut none = Delay::new(0.0, 0.01, 0.0);
        none.push(1.0, 5.0);
        assert_eq!(none.pop_ready(1.0), Some((1.0, 5.0)));
    }
}
