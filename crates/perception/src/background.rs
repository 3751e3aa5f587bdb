//! The static background of one camera's image: per pixel, the depth of the nearest static
//! surface (docs/perception.md, "Background model").
//!
//! Two sources, used together: a *declared* background (the floor and the scene's static
//! obstacles, rendered through the pose perception believes) and a *learned* one, the nearest
//! reading each pixel gave over the first frames of the run. A learned pixel overrides the
//! declared one; a pixel the robot covered while learning, or that gave a reading in fewer
//! than half of the learning frames, keeps the declared value (or stays unknown).

use workcell_sensor::axial_sigma;

/// How the background is learned and how far in front of it a reading must lie to count as
/// something new.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackgroundSettings {
    /// Frames learned at the start of the run (0: no learning, the declared background only).
    pub learn_frames: usize,
    /// A reading nearer than the background by more than `tolerance + sigma_factor · σ_z(z)`
    /// is foreground (m, and a multiple of the sensor's axial σ at the background's depth).
    pub tolerance: f64,
    pub sigma_factor: f64,
    /// While learning, points within the robot's capsules inflated by this (m) are not
    /// learned: the robot is not background, even with a calibration error.
    pub learn_margin: f64,
    /// A pixel that reads behind its background this many frames in a row, each time at the
    /// same depth (within the tolerance), takes that depth as its background: what stood
    /// there while learning has gone (0: never). The background only ever moves away from
    /// the camera this way, so nothing new is ever hidden by it.
    pub uncover_frames: u16,
}

impl Default for BackgroundSettings {
    fn default() -> Self {
        BackgroundSettings {
            learn_frames: 0,
            tolerance: 0.02,
            sigma_factor: 4.0,
            learn_margin: 0.1,
            uncover_frames: 15,
        }
    }
}

/// The tolerance (m) of `settings` around a background at depth `z`.
fn tolerance_of(settings: &BackgroundSettings, z: f64) -> f64 {
    settings.tolerance + settings.sigma_factor * axial_sigma(z, 0.0)
}

/// The static cell as the camera should see it, declared rather than learned.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeclaredBackground {
    /// Depth (m, along the optical axis) per pixel of the static surface seen there; 0 where
    /// nothing is declared, negative where the static cell gives no reading. Empty: none.
    pub depth: Vec<f32>,
    /// Per pixel, whether the sensor's noise may leave the declared surface without a
    /// reading (near the range limit, where the edge filter may drop it); empty: nowhere.
    pub may_fall_silent: Vec<bool>,
}

impl From<Vec<f32>> for DeclaredBackground {
    fn from(depth: Vec<f32>) -> Self {
        DeclaredBackground {
            depth,
            may_fall_silent: Vec::new(),
        }
    }
}

/// What the background says about one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BackgroundPixel {
    /// Nothing known yet (no declared surface, not learned).
    Unknown,
    /// A static surface at this depth (m, along the optical axis).
    Surface(f32),
    /// A static surface at this depth that the sensor's noise may keep from reading (as
    /// the declared background foretells). A reading is compared with it as with a
    /// surface; its silence says nothing new.
    Marginal(f32),
    /// Learning saw no reading here (beyond the range, too dark, grazing): the pixel never
    /// reports anything, so its silence says nothing new.
    NeverValid,
}

/// How a reading compares with its pixel's background.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    /// At the background's depth, within the tolerance.
    Background,
    /// Clearly in front of it: something that is not part of the static cell.
    InFront,
    /// Clearly behind it: the static cell moved, or the camera did.
    Behind,
    /// No background known at this pixel.
    NoBackground,
}

/// One camera's background, at full image resolution.
#[derive(Debug, Clone)]
pub struct Background {
    settings: BackgroundSettings,
    /// The background in use: depth (m) per pixel, 0 where none, negative where the pixel
    /// never gave a reading while learning.
    depth: Vec<f32>,
    /// Per pixel with a background surface, the tolerance around its depth
    /// ([`Background::tolerance`]), kept with the depth.
    tolerances: Vec<f64>,
    /// The declared background (0 where nothing declared), kept for the pixels learning
    /// leaves out.
    declared: Vec<f32>,
    /// Per pixel: its surface does not always give a reading.
    marginal: Vec<bool>,
    /// Learning: nearest reading, readings seen, and whether the robot covered the pixel.
    nearest: Vec<f32>,
    readings: Vec<u16>,
    robot: Vec<bool>,
    frames_learned: usize,
    /// Per pixel: frames in a row it read behind its background, and the depth it read.
    behind_frames: Vec<u16>,
    behind_depth: Vec<f32>,
}

impl Background {
    /// A background for a `width × height` camera, from a declared background (a depth
    /// image, 0 where nothing is declared, empty for none; and where its surfaces may fall
    /// silent), learning `settings.learn_frames` frames.
    pub fn new(
        width: usize,
        height: usize,
        declared: impl Into<DeclaredBackground>,
        settings: BackgroundSettings,
    ) -> Self {
        let n = width * height;
        let DeclaredBackground {
            depth: declared,
            may_fall_silent: marginal,
        } = declared.into();
        let declared = if declared.len() == n {
            declared
        } else {
            vec![0.0; n]
        };
        let marginal = if marginal.len() == n {
            marginal
        } else {
            vec![false; n]
        };
        let learning = settings.learn_frames > 0;
        let mut background = Background {
            settings,
            depth: declared.clone(),
            tolerances: vec![0.0; n],
            declared,
            marginal,
            nearest: if learning {
                vec![f32::INFINITY; n]
            } else {
                Vec::new()
            },
            readings: if learning { vec![0; n] } else { Vec::new() },
            robot: if learning { vec![false; n] } else { Vec::new() },
            frames_learned: 0,
            behind_frames: vec![0; n],
            behind_depth: vec![0.0; n],
        };
        background.update_tolerances();
        background
    }

    /// Recomputes every pixel's tolerance from its depth.
    fn update_tolerances(&mut self) {
        for (t, &z) in self.tolerances.iter_mut().zip(&self.depth) {
            *t = tolerance_of(&self.settings, z as f64);
        }
    }

    pub fn settings(&self) -> &BackgroundSettings {
        &self.settings
    }

    /// True while frames are still being learned.
    pub fn learning(&self) -> bool {
        self.frames_learned < self.settings.learn_frames
    }

    /// Frames learned so far.
    pub fn frames_learned(&self) -> usize {
        self.frames_learned
    }

    /// Learns pixel `i`'s reading `z` (0: none) of the current frame; `robot` when the
    /// reading lies on or near the robot.
    pub fn learn(&mut self, i: usize, z: f32, robot: bool) {
        if !self.learning() {
            return;
        }
        if robot {
            self.robot[i] = true;
        } else if z > 0.0 {
            self.nearest[i] = self.nearest[i].min(z);
            self.readings[i] = self.readings[i].saturating_add(1);
        }
    }

    /// Ends a learning frame; after the last one the learned pixels replace the declared
    /// ones.
    pub fn end_frame(&mut self) {
        if !self.learning() {
            return;
        }
        self.frames_learned += 1;
        if self.learning() {
            return;
        }
        let frames = self.frames_learned;
        for i in 0..self.depth.len() {
            if self.robot[i] {
                continue;
            }
            if 2 * self.readings[i] as usize >= frames {
                self.depth[i] = self.nearest[i];
            } else if self.declared[i] <= 0.0 {
                self.depth[i] = -1.0;
            }
        }
        self.update_tolerances();
        // The learning buffers are no longer needed.
        self.nearest = Vec::new();
        self.readings = Vec::new();
        self.robot = Vec::new();
    }

    /// The background of pixel `i`.
    pub fn pixel(&self, i: usize) -> BackgroundPixel {
        let z = self.depth[i];
        if z > 0.0 && self.marginal[i] {
            BackgroundPixel::Marginal(z)
        } else if z > 0.0 {
            BackgroundPixel::Surface(z)
        } else if z < 0.0 {
            BackgroundPixel::NeverValid
        } else {
            BackgroundPixel::Unknown
        }
    }

    /// The tolerance (m) around a background at depth `z`.
    pub fn tolerance(&self, z: f64) -> f64 {
        tolerance_of(&self.settings, z)
    }

    /// Takes in pixel `i`'s reading `z` after comparing it (`comparison`): a pixel that keeps
    /// reading behind its background at one depth moves its background there.
    pub fn observe(&mut self, i: usize, z: f32, comparison: Comparison) {
        let needed = self.settings.uncover_frames;
        if needed == 0 {
            return;
        }
        if comparison != Comparison::Behind {
            self.behind_frames[i] = 0;
            return;
        }
        let same = self.behind_frames[i] > 0
            && ((z - self.behind_depth[i]).abs() as f64) <= self.tolerance(z as f64);
        if same {
            self.behind_frames[i] += 1;
        } else {
            self.behind_frames[i] = 1;
            self.behind_depth[i] = z;
        }
        if self.behind_frames[i] >= needed {
            self.depth[i] = self.depth[i].max(self.behind_depth[i]);
            self.tolerances[i] = self.tolerance(self.depth[i] as f64);
            self.behind_frames[i] = 0;
        }
    }

    /// Compares pixel `i`'s reading `z` (> 0) with its background.
    pub fn compare(&self, i: usize, z: f32) -> Comparison {
        let (BackgroundPixel::Surface(b) | BackgroundPixel::Marginal(b)) = self.pixel(i) else {
            return Comparison::NoBackground;
        };
        // The tolerance kept for this pixel's depth b.
        let tolerance = self.tolerances[i];
        let gap = b as f64 - z as f64;
        if gap > tolerance {
            Comparison::InFront
        } else if -gap > tolerance {
            Comparison::Behind
        } else {
            Comparison::Background
        }
    }
}
