//! How far each point of a campaign has got, for a monitor on another thread: a sweep's
//! points take tens of seconds each, and the explorer's status line shows the ones under way
//! (simulated time against the point's end, or its error estimate) rather than only the
//! count of points done.
//!
//! The runner writes it with relaxed atomics; a reader may see a point's time one step
//! behind its stage, which is harmless for a status line.

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};

/// Where one point is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointStage {
    /// Not started.
    Waiting,
    /// Its run has reached simulated time `time` of `end` (s).
    Running { time: f64, end: f64 },
    /// Its run is done and the companion runs of its error estimate are on.
    Estimating,
    /// Finished (or failed, or cancelled).
    Done,
}

#[derive(Debug, Default)]
struct Slot {
    stage: AtomicU8,
    time: AtomicU64,
    end: AtomicU64,
}

/// The stages of a campaign's points, by point index.
#[derive(Debug, Default)]
pub struct PointsProgress {
    slots: Vec<Slot>,
}

impl PointsProgress {
    /// `count` points, all waiting.
    pub fn new(count: usize) -> PointsProgress {
        PointsProgress {
            slots: (0..count).map(|_| Slot::default()).collect(),
        }
    }

    /// Point `index` has reached simulated `time` of `end` (s). Out-of-range indices are
    /// ignored (a monitor must not stop a run).
    pub fn running(&self, index: usize, time: f64, end: f64) {
        if let Some(s) = self.slots.get(index) {
            s.time.store(time.to_bits(), Ordering::Relaxed);
            s.end.store(end.to_bits(), Ordering::Relaxed);
            s.stage.store(1, Ordering::Relaxed);
        }
    }

    /// Point `index` is estimating its velocity's error.
    pub fn estimating(&self, index: usize) {
        self.set(index, 2);
    }

    /// Point `index` is finished.
    pub fn done(&self, index: usize) {
        self.set(index, 3);
    }

    fn set(&self, index: usize, stage: u8) {
        if let Some(s) = self.slots.get(index) {
            s.stage.store(stage, Ordering::Relaxed);
        }
    }

    /// The stage of every point, by index.
    pub fn read(&self) -> Vec<PointStage> {
        self.slots
            .iter()
            .map(|s| match s.stage.load(Ordering::Relaxed) {
                0 => PointStage::Waiting,
                1 => PointStage::Running {
                    time: f64::from_bits(s.time.load(Ordering::Relaxed)),
                    end: f64::from_bits(s.end.load(Ordering::Relaxed)),
                },
                2 => PointStage::Estimating,
                _ => PointStage::Done,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_go_from_waiting_through_running_and_estimating_to_done() {
        let p = PointsProgress::new(3);
        p.running(1, 0.5, 2.0);
        p.estimating(2);
        p.done(0);
        p.running(7, 1.0, 1.0);
        let running = PointStage::Running {
            time: 0.5,
            end: 2.0,
        };
        assert_eq!(
            p.read(),
            [PointStage::Done, running, PointStage::Estimating]
        );
    }
}
