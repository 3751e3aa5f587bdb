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
/// as a constant deceleration would: time in proportion to the speed, distance to its
/// square; but the time no longer than the longest stop the arm can make, when that is known
/// ([`StoppingTable::with_longest`]), and the distance then in proportion to the speed.
#[derive(Debug, Clone, PartialEq)]
pub struct StoppingTable {
    stops: Vec<MeasuredStop>,
    /// The longest any stop of the arm takes (s; infinite when not known).
    longest: f64,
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
        Some(StoppingTable {
            stops,
            longest: f64::INFINITY,
        })
    }

    /// The table with the longest stop the arm can make (s): a point moves faster than the
    /// fastest measured stop only because more joints move or a longer lever turns, not
    /// because a joint goes faster than its limit, so with each joint's ramp bounded the stop
    /// is (at least as long as the longest measured, which is kept).
    pub fn with_longest(mut self, longest: f64) -> Self {
        let measured = self.stops.iter().map(|s| s.time).fold(0.0, f64::max);
        self.longest = if longest.is_nan() {
            f64::INFINITY
        } else {
            longest.max(measured)
        };
        self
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
            // The travel grows with the speed and with the time the stop takes.
            let time = (last.time * r).min(self.longest);
            let stretch = if last.time > 0.0 { time / last.time } else { r };
            return (time, last.distance * r * stretch);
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
