//! The stick detector of Wang et al. (seed 000) as the reader of its camera's colour
//! image: the detected stick's distance to the robot's skeleton, scored against the true
//! stick's, and the stick held through a missed frame.

use nalgebra::DVector;
use workcell_control::{ControlPointEstimate, ObstacleEstimate};
use workcell_model::{Data, Model};
use workcell_perception::{Bone, Stick, StickDetector, skeleton_into, stick_to_bones};
use workcell_scene::{MotionScript, Scene, Shape, ShapeKind, ShapePart};
use workcell_sensor::{CameraModel, Frame};

use super::{FrameReader, Reading};
use crate::observer::Seen;

/// The stick detector reading a camera's frames.
pub(crate) struct StickReader {
    detector: StickDetector,
    /// The camera model the detector believes.
    believed: CameraModel,
    /// How long a missed stick keeps its last detection (s).
    hold: f64,
    model: Model,
    data: Data,
    bones: Vec<Bone>,
    /// The scene's first stick (its script and its capsule), for the accuracy figures.
    truth: Option<(MotionScript, ShapePart)>,
    last_seen: Option<(f64, Stick)>,
}

impl StickReader {
    pub fn new(scene: &Scene, detector: StickDetector, believed: CameraModel, hold: f64) -> Self {
        let model = scene.robot.model.clone();
        let truth = scene
            .obstacles
            .iter()
            .find(|o| o.kind == ShapeKind::Stick)
            .and_then(|o| Some((o.motion.clone(), *o.parts.first()?)));
        StickReader {
            detector,
            believed,
            hold,
            data: Data::new(&model),
            model,
            bones: Vec::new(),
            truth,
            last_seen: None,
        }
    }

    /// The true stick's axis at time `t`.
    fn true_stick(&self, t: f64) -> Option<Stick> {
        let (motion, part) = self.truth.as_ref()?;
        let Shape::Capsule { a, b, .. } = part.shape else {
            return None;
        };
        let pose = motion.pose_at(t) * part.offset;
        Some(Stick {
            a: pose * a,
            b: pose * b,
            points: 0,
        })
    }
}

impl FrameReader for StickReader {
    fn read(
        &mut self,
        frame: &Frame,
        q: &DVector<f64>,
        time: f64,
        _truth: Option<f64>,
    ) -> Box<dyn Reading> {
        let detected = self.detector.detect(frame, &self.believed);
        // Accuracy: the skeleton distance of the detected stick against the true stick's,
        // both at the joints measured at exposure.
        self.model.forward_kinematics(&mut self.data, q);
        skeleton_into(&self.model, &self.data, &mut self.bones);
        let distance = |stick: &Stick| stick_to_bones(&self.bones, stick).map(|d| d.3);
        let error = match (&detected, self.true_stick(time)) {
            (Some(seen), Some(truth)) => distance(seen)
                .zip(distance(&truth))
                .map(|(a, b)| (a - b).abs()),
            _ => None,
        };
        // A missed frame reuses the last detection for `hold` seconds.
        let stick = match detected {
            Some(s) => {
                self.last_seen = Some((time, s));
                Some(s)
            }
            None => self
                .last_seen
                .filter(|(seen, _)| time - seen <= self.hold)
                .map(|(_, s)| s),
        };
        Box::new(SeenStick {
            frame_time: time,
            stick,
            data: Data::new(&self.model),
            bones: Vec::new(),
            error,
        })
    }
}

/// The stick of one frame (after the hold), or none.
struct SeenStick {
    frame_time: f64,
    stick: Option<Stick>,
    /// Kinematics and skeleton at the measured joints of the tick being estimated.
    data: Data,
    bones: Vec<Bone>,
    error: Option<f64>,
}

impl Reading for SeenStick {
    fn error(&self) -> Option<f64> {
        self.error
    }

    fn seen(&self) -> Seen<'_> {
        Seen::Stick(self.stick.as_ref())
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    /// The stick's nearest point to the skeleton at the measured joints `q`, or no point
    /// when no stick was seen.
    fn estimate(&mut self, model: &Model, q: &DVector<f64>, out: &mut ObstacleEstimate) {
        model.forward_kinematics(&mut self.data, q);
        skeleton_into(model, &self.data, &mut self.bones);
        out.frame_time = self.frame_time;
        out.points.clear();
        if let Some((body, on_robot, on_stick, distance)) = self
            .stick
            .as_ref()
            .and_then(|s| stick_to_bones(&self.bones, s))
        {
            out.points.push(ControlPointEstimate {
                body,
                offset: self.data.body_pose(body).inverse() * on_robot,
                obstacle: on_stick,
                distance,
                obstacle_velocity: nalgebra::Vector3::zeros(),
                kind: workcell_control::ObstacleKind::Object,
            });
        }
    }
}
