//! Coverage as the table `workcell coverage` prints and its JSON object.

use super::{Coverage, OVER_RUN_INTERVAL};

/// Height bands (m) the unseen fraction is given for.
const BAND: f64 = 0.5;

impl Coverage {
    /// The cylinder's height in bands of [`BAND`], from the floor up.
    fn bands(&self) -> Vec<(f64, f64)> {
        let height = self.settings.height;
        let n = (height / BAND).ceil() as usize;
        (0..n)
            .map(|k| (k as f64 * BAND, ((k + 1) as f64 * BAND).min(height)))
            .collect()
    }

    /// The fractions as a table, for the scene called `scene`.
    pub fn table(&self, scene: &str) -> String {
        let mut lines = Vec::new();
        lines.push(format!(
            "coverage of scene \"{}\": a cylinder of radius {} m and height {} m about the \
             robot's base, grid {} m: {} points ({} inside the robot left out), the robot at \
             its initial posture",
            scene,
            self.settings.radius,
            self.settings.height,
            self.settings.spacing,
            self.points.len(),
            self.inside_robot
        ));
        for (c, name) in self.cameras.iter().enumerate() {
            lines.push(format!(
                "  {:<28} {:>6.1} %",
                format!("seen by {name}"),
                100.0 * self.seen_by_camera(c)
            ));
        }
        lines.push(format!(
            "  {:<28} {:>6.1} %",
            "seen by at least one",
            100.0 * self.seen()
        ));
        lines.push(format!(
            "  {:<28} {:>6.1} %",
            "seen by none",
            100.0 * self.unseen()
        ));
        for (low, high) in self.bands() {
            lines.push(format!(
                "    {:<26} {:>6.1} %",
                format!("unseen at {low:.1}-{high:.1} m"),
                100.0 * self.unseen_between(low, high)
            ));
        }
        if let Some(run) = &self.over_run {
            lines.push(format!(
                "  over the run ({} postures, every {OVER_RUN_INTERVAL} s):",
                run.postures
            ));
            lines.push(format!(
                "    {:<26} {:>6.1} %",
                "unseen at some time",
                100.0 * run.unseen_sometimes()
            ));
            lines.push(format!(
                "    {:<26} {:>6.1} %",
                "unseen throughout",
                100.0 * run.unseen_always()
            ));
        }
        if let Some(envelope) = &self.envelope {
            lines.push(format!(
                "  S_p envelope (within {:.2} m of the robot over {} postures, {} points), \
                 seen by some camera at every posture:",
                envelope.distance,
                envelope.postures,
                self.envelope_points()
            ));
            let percent =
                |f: Option<f64>| f.map_or("-".to_string(), |f| format!("{:.1} %", 100.0 * f));
            lines.push(format!(
                "    {:<26} {:>8}",
                "in all",
                percent(self.envelope_seen_between(None))
            ));
            for (low, high) in self.bands() {
                lines.push(format!(
                    "    {:<26} {:>8}",
                    format!("at {low:.1}-{high:.1} m"),
                    percent(self.envelope_seen_between(Some((low, high))))
                ));
            }
        }
        lines.join("\n") + "\n"
    }

    /// The fractions as one JSON object, for the scene called `scene`.
    pub fn to_json(&self, scene: &str) -> serde_json::Value {
        let cameras: serde_json::Map<String, serde_json::Value> = self
            .cameras
            .iter()
            .enumerate()
            .map(|(c, name)| (name.clone(), self.seen_by_camera(c).into()))
            .collect();
        let by_height: Vec<serde_json::Value> = self
            .bands()
            .into_iter()
            .map(|(low, high)| {
                serde_json::json!({ "from_m": low, "to_m": high, "unseen": self.unseen_between(low, high) })
            })
            .collect();
        serde_json::json!({
            "scene": scene,
            "radius_m": self.settings.radius,
            "height_m": self.settings.height,
            "spacing_m": self.settings.spacing,
            "points": self.points.len(),
            "inside_robot": self.inside_robot,
            "seen_by_camera": cameras,
            "seen": self.seen(),
            "unseen": self.unseen(),
            "unseen_by_height": by_height,
            "envelope": self.envelope.as_ref().map(|e| serde_json::json!({
                "distance_m": e.distance,
                "postures": e.postures,
                "points": self.envelope_points(),
                "seen": self.envelope_seen_between(None),
                "seen_by_height": self.bands().into_iter().map(|(low, high)| serde_json::json!({
                    "from_m": low, "to_m": high,
                    "seen": self.envelope_seen_between(Some((low, high))),
                })).collect::<Vec<_>>(),
            })),
            "over_run": self.over_run.as_ref().map(|o| serde_json::json!({
                "postures": o.postures,
                "interval_s": OVER_RUN_INTERVAL,
                "unseen_sometimes": o.unseen_sometimes(),
                "unseen_always": o.unseen_always(),
            })),
        })
    }
}
