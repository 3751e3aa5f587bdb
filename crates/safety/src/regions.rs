//! Body regions and their contact limits (docs/safety.md, "Body regions").

/// A body region of ISO/TS 15066's body model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BodyRegion {
    SkullAndForehead,
    Face,
    Neck,
    BackAndShoulders,
    Chest,
    Abdomen,
    Pelvis,
    UpperArmAndElbow,
    LowerArmAndWrist,
    HandAndFingers,
    ThighAndKnee,
    LowerLeg,
}

/// What a region tolerates and how it responds to a contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionLimits {
    /// The largest quasi-static (clamping) force (N).
    pub quasi_static_force: f64,
    /// The largest transient (free) contact force (N): twice the quasi-static one, or 0 where
    /// no transient contact is acceptable (skull, forehead, face).
    pub transient_force: f64,
    /// The region's effective mass m_H (kg) and spring constant k (N/m).
    pub effective_mass: f64,
    pub spring_constant: f64,
}

impl BodyRegion {
    /// Every region, in the order of the standard's table.
    pub const ALL: [BodyRegion; 12] = [
        BodyRegion::SkullAndForehead,
        BodyRegion::Face,
        BodyRegion::Neck,
        BodyRegion::BackAndShoulders,
        BodyRegion::Chest,
        BodyRegion::Abdomen,
        BodyRegion::Pelvis,
        BodyRegion::UpperArmAndElbow,
        BodyRegion::LowerArmAndWrist,
        BodyRegion::HandAndFingers,
        BodyRegion::ThighAndKnee,
        BodyRegion::LowerLeg,
    ];

    /// snake_case, as metrics and scenes name it.
    pub fn as_str(self) -> &'static str {
        match self {
            BodyRegion::SkullAndForehead => "skull_and_forehead",
            BodyRegion::Face => "face",
            BodyRegion::Neck => "neck",
            BodyRegion::BackAndShoulders => "back_and_shoulders",
            BodyRegion::Chest => "chest",
            BodyRegion::Abdomen => "abdomen",
            BodyRegion::Pelvis => "pelvis",
            BodyRegion::UpperArmAndElbow => "upper_arm_and_elbow",
            BodyRegion::LowerArmAndWrist => "lower_arm_and_wrist",
            BodyRegion::HandAndFingers => "hand_and_fingers",
            BodyRegion::ThighAndKnee => "thigh_and_knee",
            BodyRegion::LowerLeg => "lower_leg",
        }
    }

    /// The limits quoted from ISO/TS 15066 (Annex A) in the open literature: quasi-static
    /// force (N), effective mass (kg) and spring constant (N/mm, here N/m).
    pub fn limits(self) -> RegionLimits {
        let (force, mass, k_per_mm) = match self {
            BodyRegion::SkullAndForehead => (130.0, 4.4, 150.0),
            BodyRegion::Face => (65.0, 4.4, 75.0),
            BodyRegion::Neck => (150.0, 1.2, 50.0),
            BodyRegion::BackAndShoulders => (210.0, 40.0, 35.0),
            BodyRegion::Chest => (140.0, 40.0, 25.0),
            BodyRegion::Abdomen => (110.0, 40.0, 10.0),
            BodyRegion::Pelvis => (180.0, 40.0, 25.0),
            BodyRegion::UpperArmAndElbow => (150.0, 3.0, 30.0),
            BodyRegion::LowerArmAndWrist => (160.0, 2.0, 40.0),
            BodyRegion::HandAndFingers => (140.0, 0.6, 75.0),
            BodyRegion::ThighAndKnee => (220.0, 75.0, 50.0),
            BodyRegion::LowerLeg => (130.0, 75.0, 60.0),
        };
        let no_transient = matches!(self, BodyRegion::SkullAndForehead | BodyRegion::Face);
        RegionLimits {
            quasi_static_force: force,
            transient_force: if no_transient { 0.0 } else { 2.0 * force },
            effective_mass: mass,
            spring_constant: k_per_mm * 1e3,
        }
    }
}

/// The region a part of the capsule figure stands for (docs/safety.md, "Body regions"):
/// `part` is one of the figure's part names, `front` whether the contact is on the side the
/// person faces, `upper` whether it is on the upper half of the torso. `None` for a name that
/// is no part of the figure.
pub fn region_of_part(part: &str, front: bool, upper: bool) -> Option<BodyRegion> {
    let side = part
        .strip_prefix("left_")
        .or_else(|| part.strip_prefix("right_"))
        .unwrap_or(part);
    Some(match side {
        "head" if front => BodyRegion::Face,
        "head" => BodyRegion::SkullAndForehead,
        "neck" => BodyRegion::Neck,
        "torso" => match (upper, front) {
            (true, true) => BodyRegion::Chest,
            (true, false) => BodyRegion::BackAndShoulders,
            (false, true) => BodyRegion::Abdomen,
            (false, false) => BodyRegion::Pelvis,
        },
        "upper_arm" => BodyRegion::UpperArmAndElbow,
        "forearm" => BodyRegion::LowerArmAndWrist,
        "hand" => BodyRegion::HandAndFingers,
        "thigh" => BodyRegion::ThighAndKnee,
        "shank" => BodyRegion::LowerLeg,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_transient_contact_on_the_head_and_twice_the_clamping_force_elsewhere() {
        for region in BodyRegion::ALL {
            let l = region.limits();
            match region {
                BodyRegion::SkullAndForehead | BodyRegion::Face => {
                    assert_eq!(l.transient_force, 0.0)
                }
                _ => assert_eq!(l.transient_force, 2.0 * l.quasi_static_force),
            }
        }
        let hand = BodyRegion::HandAndFingers.limits();
        assert_eq!(
            (
                hand.quasi_static_force,
                hand.effective_mass,
                hand.spring_constant
            ),
            (140.0, 0.6, 75_000.0)
        );
    }
}
