//! A constant-velocity Kalman filter on the nearest obstacle point.

use nalgebra::{Matrix2, Point3, Vector2, Vector3};

/// Noise levels of [`ConstantVelocityKalman`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanSettings {
    /// Spectral density of the white-noise acceleration, (m/s²)²·s: how quickly the obstacle
    /// may change velocity.
    pub acceleration_density: f64,
    /// Standard deviation of a position measurement (m).
    pub measurement_std: f64,
    /// Standard deviation of the velocity when a track starts (m/s).
    pub initial_velocity_std: f64,
}

impl Default for KalmanSettings {
    fn default() -> Self {
        KalmanSettings {
            acceleration_density: 4.0,
            measurement_std: 0.01,
            initial_velocity_std: 1.0,
        }
    }
}

/// Position and velocity of one point, filtered per axis (the axes decouple: the same
/// dynamics and isotropic noise). The state is explicit: [`ConstantVelocityKalman::reset`]
/// forgets the track, e.g. when the supervised zone empties.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantVelocityKalman {
    pub settings: KalmanSettings,
    /// Per axis [position, velocity] and its covariance; `None` before the first measurement.
    track: Option<([Vector2<f64>; 3], Matrix2<f64>)>,
    time: f64,
}

impl ConstantVelocityKalman {
    pub fn new(settings: KalmanSettings) -> Self {
        ConstantVelocityKalman {
            settings,
            track: None,
            time: 0.0,
        }
    }

    /// Forgets the track.
    pub fn reset(&mut self) {
        self.track = None;
    }

    pub fn is_tracking(&self) -> bool {
        self.track.is_some()
    }

    /// Feeds the measurement `z` taken at `time` (seconds, not decreasing) and returns the
    /// filtered position.
    pub fn update(&mut self, time: f64, z: &Point3<f64>) -> Point3<f64> {
        let s = self.settings;
        let r = s.measurement_std * s.measurement_std;
        let Some((states, covariance)) = &mut self.track else {
            let v0 = s.initial_velocity_std * s.initial_velocity_std;
            self.track = Some((
                [0, 1, 2].map(|k| Vector2::new(z[k], 0.0)),
                Matrix2::new(r, 0.0, 0.0, v0),
            ));
            self.time = time;
            return *z;
        };
        let dt = (time - self.time).max(0.0);
        self.time = time;
        // Predict: x ← F x, P ← F P Fᵀ + Q with white-noise acceleration.
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let q = s.acceleration_density
            * Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt);
        let predicted = f * *covariance * f.transpose() + q;
        // Update with H = [1 0]: the covariance is the same for every axis.
        let innovation_variance = predicted[(0, 0)] + r;
        let gain = Vector2::new(predicted[(0, 0)], predicted[(1, 0)]) / innovation_variance;
        for (k, x) in states.iter_mut().enumerate() {
            let prior = f * *x;
            *x = prior + gain * (z[k] - prior[0]);
        }
        let ikh = Matrix2::new(1.0 - gain[0], 0.0, -gain[1], 1.0);
        // Joseph form keeps the covariance symmetric and positive.
        *covariance = ikh * predicted * ikh.transpose() + gain * gain.transpose() * r;
        self.position().expect("tracking")
    }

    /// The filtered position, if tracking.
    pub fn position(&self) -> Option<Point3<f64>> {
        self.track
            .as_ref()
            .map(|(x, _)| Point3::new(x[0][0], x[1][0], x[2][0]))
    }

    /// The estimated velocity (m/s), if tracking.
    pub fn velocity(&self) -> Option<Vector3<f64>> {
        self.track
            .as_ref()
            .map(|(x, _)| Vector3::new(x[0][1], x[1][1], x[2][1]))
    }

    /// The position extrapolated to `time` at the estimated velocity.
    pub fn predict(&self, time: f64) -> Option<Point3<f64>> {
        Some(self.position()? + self.velocity()? * (time - self.time))
    }
}
