//! Where the cameras see the cell, and where none does (docs/perception.md, "Placing
//! cameras"): a grid of points in an upright cylinder about the robot's base, each seen by
//! a camera when it lies in its image and range and nothing of the cell (the floor, the
//! obstacles where they start, the robot at its posture) stands between. People are left
//! out: they come and go. So are points inside the robot, where no one can be.

mod text;

use nalgebra::Point3;
use workcell_model::{Data, PosedCapsule};
use workcell_perception::SelfFilter;
use workcell_scene::{Camera, ObjectId, Scene, Snapshot};
use workcell_sensor::{CameraModel, Frame, render_ideal};
use workcell_sim::Simulation;

use crate::observer::{Observer, Progress};
use crate::runner::run_observed;

/// The grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverageSettings {
    /// Radius (m) of the cylinder about the robot's base, and its height above the floor.
    pub radius: f64,
    pub height: f64,
    /// Grid spacing (m).
    pub spacing: f64,
}

impl Default for CoverageSettings {
    fn default() -> Self {
        CoverageSettings {
            radius: 1.5,
            height: 2.0,
            spacing: 0.05,
        }
    }
}

impl CoverageSettings {
    /// The settings' own errors, naming the option.
    pub fn check(&self) -> Result<(), String> {
        for (name, value) in [
            ("--radius", self.radius),
            ("--height", self.height),
            ("--spacing", self.spacing),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!(
                    "{name} must be a positive number of metres, not {value}"
                ));
            }
        }
        let columns = (2.0 * self.radius / self.spacing).powi(2);
        let layers = self.height / self.spacing;
        if columns * layers > 2e7 {
            return Err(format!(
                "a {} m grid in a cylinder of radius {} m and height {} m has about {:.0} \
                 million points (at most 20): take a larger --spacing",
                self.spacing,
                self.radius,
                self.height,
                columns * layers * std::f64::consts::FRAC_PI_4 / 1e6
            ));
        }
        Ok(())
    }
}

/// Which cameras see each grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    pub settings: CoverageSettings,
    /// The cylinder's axis (the robot base's x, y).
    pub centre: [f64; 2],
    pub cameras: Vec<String>,
    /// The grid points (world), and per point a bit per camera that sees it.
    pub points: Vec<Point3<f64>>,
    pub seen_by: Vec<u64>,
    /// Grid points left out for lying inside the robot.
    pub inside_robot: usize,
    /// Over the postures of a run, if measured: per point, whether some posture left it
    /// unseen by every camera, and whether every posture did.
    pub over_run: Option<OverRun>,
    /// The S_p envelope, if measured.
    pub envelope: Option<Envelope>,
}

/// The S_p envelope: the grid points within `distance` of the robot at one of its
/// postures along the task (the robot's surface; points inside it left out), where a
/// person must be seen for speed and separation monitoring to work.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Its reach from the robot's surface (m), and the postures it was measured over.
    pub distance: f64,
    pub postures: usize,
    /// Per grid point, whether it lies in the envelope.
    pub inside: Vec<bool>,
}

impl Coverage {
    /// The fraction of the envelope's points between heights `low` and `high` (all when
    /// `None`) that some camera sees (at every posture, when measured over a run); `None`
    /// without an envelope or without points there.
    pub fn envelope_seen_between(&self, band: Option<(f64, f64)>) -> Option<f64> {
        let envelope = self.envelope.as_ref()?;
        let (mut inside, mut seen) = (0usize, 0usize);
        for (k, p) in self.points.iter().enumerate() {
            if !envelope.inside[k] || band.is_some_and(|(lo, hi)| p.z < lo || p.z >= hi) {
                continue;
            }
            inside += 1;
            let unseen = match &self.over_run {
                Some(run) => run.unseen_sometimes[k],
                None => self.seen_by[k] == 0,
            };
            seen += usize::from(!unseen);
        }
        (inside > 0).then(|| seen as f64 / inside as f64)
    }

    /// How many grid points the envelope holds.
    pub fn envelope_points(&self) -> usize {
        self.envelope
            .as_ref()
            .map_or(0, |e| e.inside.iter().filter(|i| **i).count())
    }
}

/// The envelope of `distance` (m) about the robot at `postures` over `points`.
fn envelope_of(
    scene: &Scene,
    points: &[Point3<f64>],
    postures: &[nalgebra::DVector<f64>],
    distance: f64,
) -> Envelope {
    let mut inside = vec![false; points.len()];
    let within = SelfFilter { margin: distance };
    for q in postures {
        let capsules = capsules_at(scene, q);
        for (k, p) in points.iter().enumerate() {
            inside[k] = inside[k] || within.is_robot(&capsules, p);
        }
    }
    Envelope {
        distance,
        postures: postures.len(),
        inside,
    }
}

/// The S_p a scene's cell must see about its robot (m): a person walking in at the
/// scene's walking speed while the robot reacts and makes its longest controlled stop,
/// v_h (T_r + T_s) + C + Z_d + Z_r with the terms of the scene's `[ssm]` (docs/perception.md,
/// "Placing cameras").
pub fn protective_envelope(scene: &Scene) -> Result<f64, String> {
    let cameras = crate::assembly::cameras_read(scene);
    let mut settled = scene.clone();
    settled.ssm.enabled = true;
    let plan = crate::ssm::SsmPlan::new(&settled, &cameras, 0.2, None)?
        .ok_or("no speed and separation plan")?;
    let p = &plan.settings.parameters;
    let stop = crate::stopping::longest_controlled_stop(&scene.robot.model, &scene.robot.braking);
    Ok(p.human_speed.walking * (p.reaction_time + stop)
        + p.intrusion
        + p.sensing_uncertainty
        + p.robot_uncertainty)
}

/// Coverage over the robot's postures during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct OverRun {
    /// Postures measured (every [`OVER_RUN_INTERVAL`] s of the run).
    pub postures: usize,
    pub unseen_sometimes: Vec<bool>,
    pub unseen_always: Vec<bool>,
}

/// How often (s of simulated time) a run's posture is measured.
pub const OVER_RUN_INTERVAL: f64 = 0.1;

impl OverRun {
    /// The fraction of the points some posture leaves unseen.
    pub fn unseen_sometimes(&self) -> f64 {
        share(&self.unseen_sometimes)
    }

    /// The fraction every posture leaves unseen.
    pub fn unseen_always(&self) -> f64 {
        share(&self.unseen_always)
    }
}

fn share(flags: &[bool]) -> f64 {
    if flags.is_empty() {
        return 0.0;
    }
    flags.iter().filter(|f| **f).count() as f64 / flags.len() as f64
}

impl Coverage {
    /// The fraction of the points camera `c` sees.
    pub fn seen_by_camera(&self, c: usize) -> f64 {
        self.fraction(|bits| bits & (1 << c) != 0)
    }

    /// The fraction seen by at least one camera.
    pub fn seen(&self) -> f64 {
        self.fraction(|bits| bits != 0)
    }

    /// The fraction no camera sees.
    pub fn unseen(&self) -> f64 {
        self.fraction(|bits| bits == 0)
    }

    /// The points no camera sees.
    pub fn unseen_points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.points
            .iter()
            .zip(&self.seen_by)
            .filter(|(_, bits)| **bits == 0)
            .map(|(p, _)| p)
    }

    /// The fraction no camera sees between heights `low` and `high`.
    pub fn unseen_between(&self, low: f64, high: f64) -> f64 {
        let band: Vec<u64> = self
            .points
            .iter()
            .zip(&self.seen_by)
            .filter(|(p, _)| p.z >= low && p.z < high)
            .map(|(_, b)| *b)
            .collect();
        if band.is_empty() {
            return 0.0;
        }
        band.iter().filter(|b| **b == 0).count() as f64 / band.len() as f64
    }

    /// The grid's columns seen from above: per column (its centre x, y), the points in it
    /// and how many of them no camera sees.
    pub fn columns(&self) -> Vec<([f64; 2], u32, u32)> {
        let s = self.settings.spacing;
        let mut columns: std::collections::BTreeMap<(i64, i64), (u32, u32)> = Default::default();
        for (p, bits) in self.points.iter().zip(&self.seen_by) {
            let key = (
                ((p.x - self.centre[0]) / s).round() as i64,
                ((p.y - self.centre[1]) / s).round() as i64,
            );
            let entry = columns.entry(key).or_default();
            entry.0 += 1;
            entry.1 += u32::from(*bits == 0);
        }
        columns
            .into_iter()
            .map(|((i, j), (total, unseen))| {
                let at = [self.centre[0] + i as f64 * s, self.centre[1] + j as f64 * s];
                (at, total, unseen)
            })
            .collect()
    }

    fn fraction(&self, keep: impl Fn(u64) -> bool) -> f64 {
        if self.seen_by.is_empty() {
            return 0.0;
        }
        self.seen_by.iter().filter(|b| keep(**b)).count() as f64 / self.seen_by.len() as f64
    }
}

/// The grid points of `settings` about `centre`, bottom layer half a spacing above the floor.
fn grid(settings: &CoverageSettings, centre: [f64; 2]) -> Vec<Point3<f64>> {
    let s = settings.spacing;
    let n = (settings.radius / s).floor() as i64;
    let layers = (settings.height / s).floor() as i64;
    let mut points = Vec::new();
    for k in 0..layers {
        let z = (k as f64 + 0.5) * s;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * s, j as f64 * s);
                if x * x + y * y <= settings.radius * settings.radius {
                    points.push(Point3::new(centre[0] + x, centre[1] + y, z));
                }
            }
        }
    }
    points
}

/// The cell as the coverage sees it: everything at the start but the people, the robot at
/// `q`.
fn layout(scene: &Scene, q: &nalgebra::DVector<f64>) -> Snapshot {
    let mut posed = scene.clone();
    posed.robot.initial_q = q.clone();
    let mut snapshot = Simulation::new(&posed).snapshot();
    snapshot
        .shapes
        .retain(|shape| !matches!(shape.object, ObjectId::Person { .. }));
    snapshot
}

/// The robot's capsules at `q`.
fn capsules_at(scene: &Scene, q: &nalgebra::DVector<f64>) -> Vec<PosedCapsule> {
    let model = &scene.robot.model;
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    capsules
}

/// Whether `p` lies inside the robot's `capsules` (not inflated).
fn inside(capsules: &[PosedCapsule], p: &Point3<f64>) -> bool {
    SelfFilter { margin: 0.0 }.is_robot(capsules, p)
}

/// Per point, a bit for each camera that sees it with the robot at `q`.
fn seen_at(
    scene: &Scene,
    q: &nalgebra::DVector<f64>,
    points: &[Point3<f64>],
    tolerance: f64,
) -> Vec<u64> {
    let snapshot = layout(scene, q);
    let mut seen_by = vec![0u64; points.len()];
    for (c, camera) in measured_cameras(scene).enumerate() {
        let model = CameraModel::from_scene(camera);
        let frame = render_ideal(&model, &snapshot, true);
        for (p, bits) in points.iter().zip(&mut seen_by) {
            if sees(&model, &frame, p, tolerance) {
                *bits |= 1 << c;
            }
        }
    }
    seen_by
}

/// Whether camera `camera`, whose ideal frame of the layout is `frame`, sees `p`: it lies
/// in the image and the range, and the first surface along its pixel's ray is at `p` or
/// beyond it (within `tolerance`), or there is none.
fn sees(camera: &CameraModel, frame: &Frame, p: &Point3<f64>, tolerance: f64) -> bool {
    let Some((u, v, z)) = camera.pixel_of(p) else {
        return false;
    };
    if z < camera.range.0 || z > camera.range.1 {
        return false;
    }
    let depth = frame.depth[frame.index(u, v)] as f64;
    depth == 0.0 || depth >= z - tolerance
}

/// The cameras whose coverage counts: those perception reads (`[perception] cameras`,
/// every camera of the scene by default).
pub fn measured_cameras(scene: &Scene) -> impl Iterator<Item = &Camera> {
    let read = &scene.perception.cameras;
    (scene.cameras.iter().enumerate())
        .filter(move |(c, _)| read.is_empty() || read.contains(c))
        .map(|(_, camera)| camera)
}

/// The coverage of the cameras perception reads in `scene` over the grid of `settings`,
/// with the robot at its initial posture.
pub fn coverage(scene: &Scene, settings: &CoverageSettings) -> Result<Coverage, String> {
    settings.check()?;
    let cameras = measured_cameras(scene).count();
    if cameras == 0 {
        return Err("the scene has no [[camera]] to measure".into());
    }
    if cameras > 64 {
        return Err("at most 64 cameras are measured".into());
    }
    let model = &scene.robot.model;
    let base = model.base_pose.translation.vector;
    let centre = [base.x, base.y];
    let capsules = capsules_at(scene, &scene.robot.initial_q);
    let all = grid(settings, centre);
    let inside_robot = all.iter().filter(|p| inside(&capsules, p)).count();
    if all.is_empty() {
        return Err(format!(
            "a {} m grid has no point in a cylinder of radius {} m and height {} m: take a \
             smaller --spacing",
            settings.spacing, settings.radius, settings.height
        ));
    }
    let points: Vec<Point3<f64>> = all.into_iter().filter(|p| !inside(&capsules, p)).collect();
    if points.is_empty() {
        return Err("every grid point lies inside the robot: take a larger --radius".into());
    }
    // Half a grid cell: a point on a surface is seen.
    let tolerance = settings.spacing / 2.0;
    let seen_by = seen_at(scene, &scene.robot.initial_q, &points, tolerance);
    Ok(Coverage {
        settings: *settings,
        centre,
        cameras: measured_cameras(scene).map(|c| c.name.clone()).collect(),
        points,
        seen_by,
        inside_robot,
        over_run: None,
        envelope: None,
    })
}

/// [`coverage`], and over the robot's `postures` during a run (a point the robot fills at
/// a posture counts as not unseen there: no one can be in it).
pub fn coverage_over(
    scene: &Scene,
    settings: &CoverageSettings,
    postures: &[nalgebra::DVector<f64>],
) -> Result<Coverage, String> {
    let mut found = coverage(scene, settings)?;
    let tolerance = settings.spacing / 2.0;
    let n = found.points.len();
    let (mut sometimes, mut always) = (vec![false; n], vec![!postures.is_empty(); n]);
    for q in postures {
        let capsules = capsules_at(scene, q);
        let seen = seen_at(scene, q, &found.points, tolerance);
        for (k, p) in found.points.iter().enumerate() {
            let unseen = seen[k] == 0 && !inside(&capsules, p);
            sometimes[k] |= unseen;
            always[k] &= unseen;
        }
    }
    found.over_run = Some(OverRun {
        postures: postures.len(),
        unseen_sometimes: sometimes,
        unseen_always: always,
    });
    Ok(found)
}

/// The robot's posture every `every` ticks of a run (the first at the end of its first
/// tick).
struct Postures {
    every: u64,
    taken: Vec<nalgebra::DVector<f64>>,
}

impl Observer for Postures {
    fn after_tick(&mut self, progress: &Progress<'_>) {
        if (progress.ticks_done - 1).is_multiple_of(self.every) {
            self.taken.push(progress.q.clone());
        }
    }
}

/// [`coverage`] of `scene`, and with `over_run` also over a run of it, at the robot's
/// posture every [`OVER_RUN_INTERVAL`] seconds; with `envelope`, the envelope of that reach
/// (m) about the robot along the run (which it then makes).
pub fn measure(
    scene: &Scene,
    settings: &CoverageSettings,
    over_run: bool,
    envelope: Option<f64>,
) -> Result<Coverage, String> {
    if !over_run && envelope.is_none() {
        return coverage(scene, settings);
    }
    let mut postures = Postures {
        every: ((OVER_RUN_INTERVAL / scene.step).round() as u64).max(1),
        taken: Vec::new(),
    };
    run_observed(scene, &mut postures).map_err(|e| e.to_string())?;
    let mut found = coverage_over(scene, settings, &postures.taken)?;
    if let Some(distance) = envelope {
        if !(distance.is_finite() && distance > 0.0) {
            return Err(format!(
                "--envelope must be a positive number of metres, not {distance}"
            ));
        }
        found.envelope = Some(envelope_of(scene, &found.points, &postures.taken, distance));
    }
    Ok(found)
}
