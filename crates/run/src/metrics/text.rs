//! The metrics as the JSON object of docs/metrics.md and as a short table for the terminal.

use super::Metrics;

impl Metrics {
    /// True when the run completed and every `[[expect]]` check passed.
    pub fn passed(&self) -> bool {
        self.completed && self.expectations.iter().all(|e| e.passed)
    }

    /// The JSON object of docs/metrics.md.
    pub fn to_json(&self) -> serde_json::Value {
        let mut min_distance = serde_json::Map::new();
        min_distance.insert("overall".into(), self.min_distance_overall_m.into());
        for (pair, d) in &self.min_distance_m {
            min_distance.insert(pair.to_string(), (*d).into());
        }
        let mut json = serde_json::json!({
            "scene": self.scene,
            "seed": self.seed,
            "robot_collision": self.robot_collision,
            "completed": self.completed,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.real_time_factor,
            "ticks": self.ticks,
            "camera_frames": self.camera_frames,
            "min_distance_m": min_distance,
            "min_distance_time_s": self.min_distance_time_s,
            "contacts": self.contacts,
            "pfl": self.pfl,
            "ssm": self.ssm,
            "ee_error_m": self.ee_error_m,
            "joint_error_max_rad": self.joint_error_max_rad,
            "max_torque_ratio": self.max_torque_ratio,
            "max_torque_joint": self.max_torque_at.as_ref().map(|(j, _)| j),
            "max_torque_time_s": self.max_torque_at.as_ref().map(|(_, t)| t),
            "perception_error_m": self.perception_error_m,
            "max_repulsive_force_n": self.max_repulsive_force_n,
            "controller_signals": self.signals,
            "safe_stop_s": self.safe_stop_s,
            "safe_stop_reasons": self.safe_stop_reasons,
            "safe_stop_by_reason_s": self.safe_stop_by_reason_s,
            "sensor_health": self.sensor_health,
            "timing_us": self.timing_us,
            "expectations": self.expectations,
        });
        if !self.sensor_health_by_camera.is_empty() {
            json["sensor_health_by_camera"] = serde_json::json!(self.sensor_health_by_camera);
        }
        json
    }

    /// A short table for the terminal.
    pub fn summary(&self) -> String {
        let mut lines = vec![format!(
            "scene \"{}\" (seed {}): {:.3} s simulated in {:.3} s ({:.1}× real time), {} camera frames",
            self.scene,
            self.seed,
            self.sim_time_s,
            self.wall_time_s,
            self.real_time_factor,
            self.camera_frames
        )];
        if !self.completed {
            lines.push("  STOPPED EARLY: the figures cover the simulated part only".to_string());
        }
        if let (Some(d), Some(t)) = (self.min_distance_overall_m, self.min_distance_time_s) {
            lines.push(format!("  minimum distance      {d:.4} m at {t:.3} s"));
        }
        lines.push(format!("  contacts              {}", self.contacts.len()));
        lines.push(format!(
            "  EE error              max {:.4} m, rms {:.4} m, final {:.4} m",
            self.ee_error_m.max, self.ee_error_m.rms, self.ee_error_m.last
        ));
        let at = self
            .max_torque_at
            .as_ref()
            .map_or(String::new(), |(joint, t)| {
                format!(" ({joint} at {t:.3} s)")
            });
        lines.push(format!(
            "  max |τ| / limit       {:.3}{at}",
            self.max_torque_ratio
        ));
        if let Some(e) = &self.perception_error_m {
            lines.push(format!(
                "  perception error      mean {:.4} m, max {:.4} m over {} frames",
                e.mean, e.max, e.frames
            ));
        }
        if self.max_repulsive_force_n > 0.0 {
            lines.push(format!(
                "  max repulsive force   {:.2} N",
                self.max_repulsive_force_n
            ));
        }
        if self.safe_stop_s > 0.0 {
            lines.push(format!(
                "  safe stop             {:.3} s ({})",
                self.safe_stop_s,
                self.safe_stop_reasons.join(", ")
            ));
        }
        if let Some(s) = &self.ssm {
            let margin = s
                .min_margin_m
                .map_or("-".to_string(), |m| format!("{m:.3} m"));
            lines.push(format!(
                "  SSM ({})  violation {:.3} s, min S − S_p {margin}, {} stops ({:.3} s), mean speed scale {:.3}",
                if s.enabled { "on" } else { "off" },
                s.violation_s,
                s.stops,
                s.stopped_s,
                s.mean_speed_scale
            ));
            if let Some(end) = s.task_end_s {
                lines.push(format!(
                    "  task                  ends at {end:.3} s of its time; {}",
                    s.task_completed_s
                        .map_or("not reached".to_string(), |t| format!(
                            "reached at {t:.3} s"
                        ))
                ));
            }
        }
        if !self.pfl.is_empty() {
            let failed = self.pfl.iter().filter(|e| !e.passed).count();
            lines.push(format!(
                "  PFL                   {} contacts with people scored, {failed} over the limit",
                self.pfl.len()
            ));
        }
        for e in &self.expectations {
            lines.push(format!(
                "  expect {:<14} {} (value {:.4}, bound {:.4})",
                e.name,
                if e.passed { "passed" } else { "FAILED" },
                e.value,
                e.bound
            ));
        }
        lines.join("\n")
    }
}
