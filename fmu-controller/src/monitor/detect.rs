//! Building blocks of the monitor: a sliding-window min/max of fixed size (independent of the
//! step size), a first-order low-pass filter and a persistence timer. No heap, `Copy`, serde.

use serde::{Deserialize, Serialize};

/// Sub-blocks per window of [`Window`].
pub const NB: usize = 10;

/// Sliding min/max over the last `window` seconds, in `NB` sub-blocks of `window / NB` each:
/// the spread covers between `window` and `window * (1 + 1/NB)` of history (at least `NB + 1`
/// samples when the step is longer than a sub-block). Fixed size, any step size, no heap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    min: [f64; NB + 1],
    max: [f64; NB + 1],
    filled: [bool; NB + 1],
    cur: usize,
    /// Time accumulated in the current sub-block [s].
    t_cur: f64,
    /// Completed sub-blocks since the last reset (saturates at NB).
    full: usize,
}

impl Default for Window {
    fn default() -> Self {
        Window {
            min: [0.0; NB + 1],
            max: [0.0; NB + 1],
            filled: [false; NB + 1],
            cur: 0,
            t_cur: 0.0,
            full: 0,
        }
    }
}

impl Window {
    /// Add the sample `x` that holds over the step `h` of a window `window` long.
    pub fn push(&mut self, x: f64, h: f64, window: f64) {
        let c = self.cur;
        if self.filled[c] {
            self.min[c] = self.min[c].min(x);
            self.max[c] = self.max[c].max(x);
        } else {
            self.min[c] = x;
            self.max[c] = x;
            self.filled[c] = true;
        }
        self.t_cur += h;
        let block = window / NB as f64;
        if self.t_cur >= block * (1.0 - 1e-9) || block.is_nan() || block <= 0.0 {
            self.t_cur = 0.0;
            self.cur = (c + 1) % (NB + 1);
            self.filled[self.cur] = false;
            self.full = (self.full + 1).min(NB);
        }
    }

    /// true once the window holds a full window of history.
    pub fn ready(&self) -> bool {
        self.full >= NB
    }

    /// max - min over the window (0 before the first sample).
    pub fn spread(&self) -> f64 {
        let (lo, hi) = self.range();
        hi - lo
    }

    /// (min, max) over the window ((0, 0) before the first sample).
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for k in 0..=NB {
            if self.filled[k] {
                lo = lo.min(self.min[k]);
                hi = hi.max(self.max[k]);
            }
        }
        if lo <= hi {
            (lo, hi)
        } else {
            (0.0, 0.0)
        }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        *self = Window::default();
    }
}

/// Discrete first-order low-pass y' = (x - y) / tau, exact for x held over the step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Lp {
    pub y: f64,
}

/// exp(-h / tau), 0 for tau <= 0 (no filtering).
pub fn decay(h: f64, tau: f64) -> f64 {
    if tau > 0.0 {
        (-h / tau).exp()
    } else {
        0.0
    }
}

impl Lp {
    pub fn step(&mut self, x: f64, h: f64, tau: f64) -> f64 {
        let a = decay(h, tau);
        self.y = a * self.y + (1.0 - a) * x;
        self.y
    }
}

/// Time a condition has held without interruption.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Persist {
    pub t: f64,
}

impl Persist {
    /// Update with this step's condition; true once it has held for at least `t_min` (a
    /// condition true for one step fires at once when t_min <= h).
    pub fn step(&mut self, cond: bool, h: f64, t_min: f64) -> bool {
        if cond {
            self.t = (self.t + h).min(1e9);
            self.t >= t_min - 1e-9
        } else {
            self.t = 0.0;
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_spread_covers_the_window_for_any_step() {
        for h in [0.001, 0.01, 0.03, 0.2] {
            let mut w = Window::default();
            let mut t = 0.0;
            // ramp x = t: the spread is the window length (within one sub-block / one step)
            while t < 5.0 {
                w.push(t, h, 1.0);
                t += h;
            }
            assert!(w.ready());
            let s = w.spread();
            // each sub-block lasts ceil(block / h) steps; NB + 1 of them are kept
            let block = (0.1 / h - 1e-9).ceil() * h;
            let hi = (NB + 1) as f64 * block;
            assert!(
                s >= 1.0 - h - 1e-9 && s <= hi + 1e-9,
                "h {h}: spread {s}, max {hi}"
            );
        }
        let mut w = Window::default();
        assert_eq!(w.spread(), 0.0);
        w.push(3.0, 0.01, 1.0);
        assert_eq!(w.range(), (3.0, 3.0));
        assert!(!w.ready());
    }

    #[test]
    fn persist_and_lp() {
        let mut p = Persist::default();
        let fired: Vec<bool> = (0..5).map(|_| p.step(true, 0.1, 0.3)).collect();
        assert_eq!(fired, [false, false, true, true, true]);
        assert!(!p.step(false, 0.1, 0.3));
        assert!(p.step(true, 0.1, 0.0));
        let mut f = Lp::default();
        for _ in 0..1000 {
            f.step(2.0, 0.01, 0.5);
        }
        assert!((f.y - 2.0).abs() < 1e-6);
        assert_eq!(Lp::default().step(5.0, 0.01, 0.0), 5.0);
    }
}
