//! Stopping time and distance as functions of speed, from stop-test figures
//! (docs/safety.md, "Stop test").

/// One measured stop: the speed when the stop was commanded, and the time and distance it
/// took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredStop {
    pub speed: f64,
    pub time: f64,
    pub distance: f64,
}

/// T_s and S_s at any speed, interpolated linearly between measured stops (sorted by speed),
/// from a standstill (no time, no distance) below the slowest, and growing beyond the fastest
/// as a constant deceleration would: time in proportion to the speed, distance to its square.
#[derive(Debug, Clone, PartialEq)]
pub struct StoppingTable {
    stops: Vec<MeasuredStop>,
}

impl StoppingTable {
    /// A table of `stops`; `None` when there is none, or one with a speed, time or distance
    /// that is negative or not finite.
    pub fn new(mut stops: Vec<MeasuredStop>) -> Option<Self> {
        let valid = |s: &MeasuredStop| {
            [s.speed, s.time, s.distance]
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0)
        };
        if stops.is_empty() || !stops.iter().all(valid) {
            return None;
        }
        stops.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        Some(StoppingTable { stops })
    }

    /// (T_s, S_s) from `speed` (clamped at 0).
    pub fn at(&self, speed: f64) -> (f64, f64) {
        let v = if speed.is_nan() { 0.0 } else { speed.max(0.0) };
        let zero = MeasuredStop {
            speed: 0.0,
            time: 0.0,
            distance: 0.0,
        };
        let last = *self.stops.last().expect("a table has a stop");
        if v >= last.speed {
            if last.speed <= 0.0 {
                return (last.time, last.distance);
            }
            let r = v / last.speed;
            return (last.time * r, last.distance * r * r);
        }
        let upper = self.stops.partition_point(|s| s.speed <= v);
        let below = if upper == 0 {
            zero
        } else {
            self.stops[upper - 1]
        };
        let above = self.stops[upper];
        let span = above.speed - below.speed;
        let f = if span > 0.0 {
            (v - below.speed) / span
        } else {
            1.0
        };
        (
            below.time + f * (above.time - below.time),
            below.distance + f * (above.distance - below.distance),
        )
    }
}
