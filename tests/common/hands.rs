//! The real hand descriptions in `tests/data/hands/` (with their README and licences),
//! with the palm link and, per finger, the contact point and pad normal in its tip link's
//! frame that the tests and the benchmark register them with.

use grasp_synth::hands::urdf::FingerSpec;
use grasp_synth::hands::{Dims, UrdfParams};
use std::collections::BTreeMap;

/// A hand file and how it is registered.
pub struct RealHand {
    /// File name under `tests/data/hands/`.
    pub file: &'static str,
    /// Palm link.
    pub palm: &'static str,
    /// `(tip link, contact, pad normal)` per finger.
    pub fingers: Vec<(&'static str, [f64; 3], [f64; 3])>,
}

/// The six hands of the issue.
pub fn real_hands() -> Vec<RealHand> {
    // Barrett: the inner face of the distal link's box; LEAP: the pad face of the fingertip
    // box; Allegro: the fingertip sphere (r = 12 mm) on its palm side.
    let barrett = ([-0.0191, 0.0403, 0.0006], [0.0, 1.0, 0.0]);
    let allegro_n = [0.72, 0.47, 0.5];
    let allegro_thumb_n = [0.69, 0.65, 0.33];
    let on_sphere = |n: [f64; 3]| {
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        n.map(|v| 0.012 * v / l)
    };
    let leap = ([-0.0111, -0.0208, 0.0145], [-1.0, 0.0, 0.0]);
    vec![
        RealHand {
            file: "franka_hand.urdf",
            palm: "panda_hand",
            fingers: vec![
                ("panda_leftfinger", [0.0, 0.0, 0.05], [0.0, -1.0, 0.0]),
                ("panda_rightfinger", [0.0, 0.0, 0.05], [0.0, 1.0, 0.0]),
            ],
        },
        RealHand {
            file: "robotiq_2f85.urdf",
            palm: "robotiq_arg2f_base_link",
            fingers: vec![
                (
                    "left_inner_finger_pad",
                    [0.0, -0.003175, 0.0],
                    [0.0, -1.0, 0.0],
                ),
                (
                    "right_inner_finger_pad",
                    [0.0, -0.003175, 0.0],
                    [0.0, -1.0, 0.0],
                ),
            ],
        },
        RealHand {
            file: "schunk_wsg50.urdf",
            palm: "base_link",
            fingers: vec![
                ("gripper_left", [0.0; 3], [1.0, 0.0, 0.0]),
                ("gripper_right", [0.0; 3], [1.0, 0.0, 0.0]),
            ],
        },
        RealHand {
            file: "barrett_bh282.urdf",
            palm: "bh_base_link",
            fingers: vec![
                ("bh_finger_13_link", barrett.0, barrett.1),
                ("bh_finger_23_link", barrett.0, barrett.1),
                ("bh_finger_33_link", barrett.0, barrett.1),
            ],
        },
        RealHand {
            file: "allegro_hand_right.urdf",
            palm: "base_link",
            fingers: vec![
                ("link_3.0_tip", on_sphere(allegro_n), allegro_n),
                ("link_7.0_tip", on_sphere(allegro_n), allegro_n),
                ("link_11.0_tip", on_sphere(allegro_n), allegro_n),
                ("link_15.0_tip", on_sphere(allegro_thumb_n), allegro_thumb_n),
            ],
        },
        RealHand {
            file: "leap_hand_right.urdf",
            palm: "palm_lower",
            fingers: vec![
                ("fingertip", leap.0, leap.1),
                ("fingertip_2", leap.0, leap.1),
                ("fingertip_3", leap.0, leap.1),
                (
                    "thumb_fingertip",
                    [-0.0111, -0.0263, -0.0143],
                    [-1.0, 0.0, 0.0],
                ),
            ],
        },
    ]
}

/// The object a hand of `fingers` fingers is tested and benchmarked on: two fingers grasp
/// a box; hands grasp a ball their fingers can close round.
pub fn object_for(fingers: usize) -> grasp_synth::sim::Solid {
    use grasp_synth::sim::Solid;
    match fingers {
        2 => Solid::Cuboid {
            size: [0.04, 0.05, 0.06],
        },
        3 => Solid::Sphere { r: 0.07 },
        _ => Solid::Sphere { r: 0.05 },
    }
}

/// The text of a hand file.
pub fn hand_file(file: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/hands")
        .join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

impl RealHand {
    /// Its parameters with `urdf` as the description.
    pub fn params_with(&self, urdf: String) -> UrdfParams {
        UrdfParams {
            urdf,
            palm_link: self.palm.into(),
            fingers: self
                .fingers
                .iter()
                .map(|(tip, contact, normal)| FingerSpec {
                    tip_link: (*tip).into(),
                    contact: *contact,
                    normal: *normal,
                })
                .collect(),
            joint_weights: BTreeMap::new(),
            ik_tolerance: 0.002,
            dims: Dims::Three,
        }
    }

    /// Its parameters with its own file.
    pub fn params(&self) -> UrdfParams {
        self.params_with(hand_file(self.file))
    }
}
