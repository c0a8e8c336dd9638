//! A fixed latency: a ring of the last samples, allocated once, so that a sensor's reading
//! arrives `latency` after the state it measured.

/// Delays values by a whole number of pushes.
#[derive(Debug, Clone)]
pub(crate) struct Delay<T: Copy> {
    ring: Vec<T>,
    next: usize,
    filled: usize,
}

impl<T: Copy> Delay<T> {
    /// A delay of `steps` pushes (0: none).
    pub(crate) fn new(steps: usize, fill: T) -> Self {
        Self {
            ring: vec![fill; steps + 1],
            next: 0,
            filled: 0,
        }
    }

    /// Pushes `value` and returns the one pushed `steps` pushes ago (`None` until there is one).
    pub(crate) fn push(&mut self, value: T) -> Option<T> {
        let n = self.ring.len();
        self.ring[self.next] = value;
        self.next = (self.next + 1) % n;
        self.filled = (self.filled + 1).min(n);
        (self.filled == n).then(|| self.ring[self.next % n])
    }
}

/// The number of steps of `dt_s` nearest to `latency_s`.
pub(crate) fn steps_of(latency_s: f64, dt_s: f64) -> usize {
    (latency_s / dt_s).round().max(0.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_out_after_the_latency() {
        let mut d = Delay::new(2, 0.0);
        assert_eq!(d.push(1.0), None);
        assert_eq!(d.push(2.0), None);
        assert_eq!(d.push(3.0), Some(1.0));
        assert_eq!(d.push(4.0), Some(2.0));
        let mut z = Delay::new(0, 0.0);
        assert_eq!(z.push(5.0), Some(5.0));
    }
}
