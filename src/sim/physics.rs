//! An independent physics judge of 3D jaw grasps: rapier3d closes a Franka hand on the
//! object and lifts it.
//!
//! Nothing here is the planner's: the object is a convex decomposition (parry's V-HACD) of
//! its true mesh, resting on a table (the plane z = 0) under gravity; the hand is the
//! collision geometry of `franka_hand.urdf` (its palm and finger boxes, the bounding boxes of
//! the hand's meshes); contacts, friction and the fingers' force come from the engine.
//!
//! A grasp is judged in three phases, after a check that the open hand fits where the plan
//! puts it:
//! 1. **fit**: with the fingers fully open, no box of the hand may overlap the object or
//!    reach below the table;
//! 2. **close**: each finger is driven towards the other at up to 0.1 m/s with at most
//!    [`JudgeSettings::grip_force`] (70 N, the Franka hand's continuous force) for 0.6 s;
//! 3. **lift**: the palm rises [`JudgeSettings::lift`] (10 cm) in 1 s, then **holds** for
//!    [`JudgeSettings::hold`] (1 s).
//!
//! The grasp lifts the object when, at the end, the object's center has risen by at least
//! 80 % of the lift. Contacts are stiff ([`JudgeSettings::contact_hz`]): with the engine's
//! soft defaults the fingers sank 15–20 mm into the object under 70 N.

use super::mesh::MeshObject;
use crate::geometry::{Plane, Vec3};
use rapier3d_f64::na::Unit;
use rapier3d_f64::prelude::*;

/// The Franka hand's collision boxes in the grasp frame (metres): x closes the fingers, z is
/// the approach (from the palm towards the object), the origin is midway between the finger
/// pads at the grasp target (`panda_grasptarget`, 0.105 m in front of the hand's base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrankaHand {
    /// Center of the palm box.
    pub palm_center: [f64; 3],
    /// Half extents of the palm box.
    pub palm_half: [f64; 3],
    /// Half extents of a finger box.
    pub finger_half: [f64; 3],
    /// z of a finger box's center.
    pub finger_z: f64,
    /// Widest opening between the pads.
    pub max_opening: f64,
}

impl FrankaHand {
    /// The boxes of `franka_hand.urdf` (`panda_hand`: 0.0633 × 0.2044 × 0.0919 m, center
    /// 0.020 m above the base; a finger 0.0210 × 0.0265 × 0.0537 m from its joint at
    /// 0.0584 m; the grasp target at 0.105 m), turned so that x closes (the URDF's y).
    pub const URDF: Self = Self {
        palm_center: [-0.001782, -0.00001, 0.020019 - 0.105],
        palm_half: [0.204416 / 2.0, 0.063252 / 2.0, 0.091887 / 2.0],
        finger_half: [0.026536 / 2.0, 0.020974 / 2.0, 0.053717 / 2.0],
        finger_z: 0.0584 + 0.02699 - 0.105,
        max_opening: 0.08,
    };

    /// Center of finger `side` (−1 or +1 along x) at opening `opening`: its inner face is
    /// half the opening from the origin.
    fn finger_center(&self, side: f64, opening: f64) -> Vec3 {
        Vec3::new(
            side * (opening / 2.0 + self.finger_half[0]),
            0.0,
            self.finger_z,
        )
    }
}

/// How the judge simulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeSettings {
    /// Most force of each finger, N.
    pub grip_force: f64,
    /// How far the palm rises, m.
    pub lift: f64,
    /// How long it holds at the top, s.
    pub hold: f64,
    /// Coulomb friction of every contact (object, fingers, table).
    pub friction: f64,
    /// The object's mass, kg.
    pub object_mass: f64,
    /// Time step, s.
    pub dt: f64,
    /// Natural frequency of the contacts' softness, Hz (damping ratio 1). A soft contact
    /// sinks F / (m ω²) under a steady force F between bodies of effective mass m.
    pub contact_hz: f64,
}

impl Default for JudgeSettings {
    fn default() -> Self {
        Self {
            grip_force: 70.0,
            lift: 0.10,
            hold: 1.0,
            friction: 0.5,
            object_mass: 0.3,
            dt: 1.0 / 240.0,
            contact_hz: 240.0,
        }
    }
}

/// What became of a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The object rose with the hand and stayed in it.
    Lifted,
    /// The hand rose; the object stayed behind or fell out.
    Dropped,
    /// The open hand overlaps the object where the plan puts it.
    HitsObject,
    /// A part of the open hand is below the table.
    HitsTable,
}

impl Outcome {
    /// Whether the object was lifted.
    pub fn lifted(self) -> bool {
        self == Self::Lifted
    }
}

/// One step of a simulated grasp ([`JudgedObject::trace`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceStep {
    /// Seconds from the start of the closing.
    pub t: f64,
    /// The object's center of mass.
    pub center: [f64; 3],
    /// How far the object has turned since the start, radians.
    pub turned: f64,
    /// The opening between the pads (the distance between the fingers' inner faces along
    /// their centers' line).
    pub opening: f64,
}

/// A grasp as the judge takes it: where the grasp frame is, and how it is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawGrasp {
    /// Midway between the pads.
    pub position: Vec3,
    /// The grasp frame's orientation (x closes, z approaches).
    pub rotation: Rotation,
}

impl JawGrasp {
    /// From a planned configuration: `position` [x, y, z] and `rotation` [w, x, y, z].
    /// `None` when they are not a 3D pose.
    pub fn from_pose(position: &[f64], rotation: &[f64]) -> Option<Self> {
        let (Ok([x, y, z]), Ok([w, i, j, k])) = (
            <[f64; 3]>::try_from(position),
            <[f64; 4]>::try_from(rotation),
        ) else {
            return None;
        };
        let q = Rotation::from_xyzw(i, j, k, w);
        let n = q.length();
        if !(n.is_finite() && n > 1e-9) {
            return None;
        }
        Some(Self {
            position: Vec3::new(x, y, z),
            rotation: q / n,
        })
    }

    fn pose(&self, local: Vec3) -> Pose {
        Pose::from_parts(self.position + self.rotation * local, self.rotation)
    }
}

/// V-HACD's largest concavity of a part, relative to the object's size: 0.002 where parry's
/// default is 0.01, whose parts fill some of a concave object's inside, so that an open hand
/// around a bowl's wall or a bottle's neck would overlap the decomposition where it clears
/// the mesh, and be judged a collision. The finer decomposition takes about twice as long.
pub const JUDGE_CONCAVITY: f64 = 0.002;

/// The open hand's boxes where `grasp` puts it: the palm, then the fingers at −x and +x
/// fully open, each as its pose and half extents.
pub fn open_boxes(hand: &FrankaHand, grasp: &JawGrasp) -> [(Pose, Vec3); 3] {
    let open = hand.max_opening;
    [
        (Vec3::from(hand.palm_center), Vec3::from(hand.palm_half)),
        (hand.finger_center(-1.0, open), Vec3::from(hand.finger_half)),
        (hand.finger_center(1.0, open), Vec3::from(hand.finger_half)),
    ]
    .map(|(center, half)| (grasp.pose(center), half))
}

/// An object ready for the judge: the convex decomposition of its mesh, computed once.
pub struct JudgedObject {
    shape: SharedShape,
}

impl std::fmt::Debug for JudgedObject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JudgedObject").finish_non_exhaustive()
    }
}

impl JudgedObject {
    /// Decomposes `object`'s mesh into convex parts (V-HACD, parry's parameters but for
    /// [`JUDGE_CONCAVITY`]).
    pub fn new(object: &MeshObject) -> Self {
        let params = parry3d_f64::transformation::vhacd::VHACDParameters {
            concavity: JUDGE_CONCAVITY,
            ..Default::default()
        };
        let shape = SharedShape::convex_decomposition_with_params(
            object.vertices(),
            object.triangles(),
            &params,
        );
        Self { shape }
    }

    /// The convex parts' bounding boxes (lowest and highest corner), for a look at how the
    /// decomposition covers the mesh.
    pub fn parts(&self) -> Vec<([f64; 3], [f64; 3])> {
        self.shape
            .as_compound()
            .map(|c| {
                c.shapes()
                    .iter()
                    .map(|(pose, part)| {
                        let b = part.compute_aabb(pose);
                        (b.mins.to_array(), b.maxs.to_array())
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Distance from `p` to the decomposition (0 inside a part).
    pub fn distance(&self, p: Vec3) -> f64 {
        self.shape.distance_to_local_point(p, true)
    }

    /// Judges a grasp of the Franka hand.
    pub fn judge(&self, hand: &FrankaHand, grasp: &JawGrasp, settings: &JudgeSettings) -> Outcome {
        match self.fit(hand, grasp) {
            Err(refused) => refused,
            Ok(()) => self.lift(hand, grasp, settings),
        }
    }

    /// [`JudgedObject::judge`]'s simulation alone, for a grasp already known to fit
    /// ([`JudgedObject::fit`]): [`Outcome::Lifted`] or [`Outcome::Dropped`].
    pub fn lift(&self, hand: &FrankaHand, grasp: &JawGrasp, settings: &JudgeSettings) -> Outcome {
        self.simulate(hand, grasp, settings, &mut |_| {})
    }

    /// [`JudgedObject::lift`] step by step (no fit check: call [`JudgedObject::fit`]
    /// first): what became of the grasp, and at every step the time, the object's center of
    /// mass, how far it has turned since the start (radians) and the opening between the
    /// pads.
    pub fn trace(
        &self,
        hand: &FrankaHand,
        grasp: &JawGrasp,
        settings: &JudgeSettings,
    ) -> (Outcome, Vec<TraceStep>) {
        let mut steps = Vec::new();
        let outcome = self.simulate(hand, grasp, settings, &mut |step| steps.push(step));
        (outcome, steps)
    }

    /// Whether the open hand fits where `grasp` puts it: no box below the table
    /// ([`Outcome::HitsTable`]) nor overlapping the object ([`Outcome::HitsObject`]).
    ///
    /// # Errors
    /// The outcome of a hand that does not fit.
    pub fn fit(&self, hand: &FrankaHand, grasp: &JawGrasp) -> Result<(), Outcome> {
        let table = Plane {
            normal: Vec3::Z,
            offset: 0.0,
        };
        let axes = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| grasp.rotation * a);
        for (at, half) in open_boxes(hand, grasp) {
            if table.box_distance(at.translation, axes, half.to_array()) < 0.0 {
                return Err(Outcome::HitsTable);
            }
            if self.box_hits(&at, half) {
                return Err(Outcome::HitsObject);
            }
        }
        Ok(())
    }

    /// Whether a box (its pose, its half extents) overlaps the decomposition.
    pub fn box_hits(&self, at: &Pose, half: Vec3) -> bool {
        parry3d_f64::query::intersection_test(at, &Cuboid::new(half), &Pose::IDENTITY, &*self.shape)
            .is_ok_and(|hit| hit.intersecting)
    }

    fn simulate(
        &self,
        hand: &FrankaHand,
        grasp: &JawGrasp,
        s: &JudgeSettings,
        record: &mut dyn FnMut(TraceStep),
    ) -> Outcome {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = s.dt;
        // Stiff contacts: the engine's default (30 Hz, ζ 10, made for piles) lets a 0.1 kg
        // finger pushed with 70 N sink F / (m ω²) ≈ 20 mm into the object; at 240 Hz, ζ 1 it
        // stops within 0.3 mm of the surface (the pads of a test end 0.6 mm inside a box's
        // 5 cm, whose test asks within 1 mm).
        let contact = SpringCoefficients::new(s.contact_hz, 1.0);
        world.integration_parameters.contact_softness = contact;
        world.integration_parameters.static_contact_softness = contact;
        let table = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::Z)).friction(s.friction),
            Some(table),
        );
        let (object, _) = world.insert(
            RigidBodyBuilder::dynamic().ccd_enabled(true),
            ColliderBuilder::new(self.shape.clone())
                .mass(s.object_mass)
                .friction(s.friction)
                .restitution(0.0),
        );
        let start = grasp.pose(Vec3::ZERO);
        let palm = world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(start));
        world.insert_collider(
            ColliderBuilder::cuboid(hand.palm_half[0], hand.palm_half[1], hand.palm_half[2])
                .translation(Vec3::from(hand.palm_center))
                .friction(s.friction),
            Some(palm),
        );
        let [hx, hy, hz] = hand.finger_half;
        let fingers = [-1.0, 1.0].map(|side| {
            let center = hand.finger_center(side, hand.max_opening);
            let finger = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(grasp.pose(center))
                    .ccd_enabled(true),
            );
            world.insert_collider(
                ColliderBuilder::cuboid(hx, hy, hz)
                    .mass(0.1)
                    .friction(s.friction),
                Some(finger),
            );
            // The joint's coordinate is the finger center's x in the grasp frame: from fully
            // open to pads touching, driven towards the other finger.
            let (near, far) = (side * hx, center.x);
            let joint = PrismaticJointBuilder::new(Vector::X)
                .local_anchor1(Vector::new(0.0, 0.0, hand.finger_z))
                .local_anchor2(Vector::ZERO)
                .limits([near.min(far), near.max(far)])
                .motor_velocity(-side * 0.1, 1.0e4)
                .motor_max_force(s.grip_force)
                .contacts_enabled(false);
            world.insert_impulse_joint(palm, finger, joint);
            finger
        });
        let steps = |t: f64| (t / s.dt).round() as usize;
        let start_rotation = *world.bodies[object].rotation();
        let mut step = 0usize;
        let mut advance = |world: &mut PhysicsWorld| {
            world.step();
            step += 1;
            let body = &world.bodies[object];
            let [a, b] = fingers.map(|f| world.bodies[f].translation());
            let gap = (b - a).length() - 2.0 * hx;
            record(TraceStep {
                t: step as f64 * s.dt,
                center: body.center_of_mass().to_array(),
                turned: start_rotation.angle_between(*body.rotation()),
                opening: gap,
            });
        };
        for _ in 0..steps(0.6) {
            advance(&mut world);
        }
        let before = world.bodies[object].center_of_mass().z;
        let lift_steps = steps(1.0).max(1);
        for k in 1..=lift_steps {
            let up = Vector::Z * (s.lift * k as f64 / lift_steps as f64);
            if let Some(body) = world.bodies.get_mut(palm) {
                body.set_next_kinematic_translation(start.translation + up);
            }
            advance(&mut world);
        }
        for _ in 0..steps(s.hold) {
            advance(&mut world);
        }
        let risen = world.bodies[object].center_of_mass().z - before;
        if risen >= 0.8 * s.lift {
            Outcome::Lifted
        } else {
            Outcome::Dropped
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5 × 5 × 10 cm box standing on the table.
    fn brick() -> MeshObject {
        MeshObject::cuboid("brick", [0.05, 0.05, 0.10])
    }

    /// What the judge makes of a grasp of the brick.
    fn judge_brick(grasp: &JawGrasp, settings: &JudgeSettings) -> Outcome {
        JudgedObject::new(&brick()).judge(&FrankaHand::URDF, grasp, settings)
    }

    /// Fingers closing along x, coming in from above (z down), at height `z`.
    fn top_down(x: f64, z: f64) -> JawGrasp {
        // Grasp frame: x closes along world x, z approaches downwards, y = z × x.
        let m = rapier3d_f64::glamx::DMat3::from_cols(
            Vec3::X,
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
        );
        JawGrasp {
            position: Vec3::new(x, 0.0, z),
            rotation: Rotation::from_mat3(&m),
        }
    }

    #[test]
    fn an_antipodal_grasp_on_a_box_lifts_it() {
        let got = judge_brick(&top_down(0.0, 0.08), &JudgeSettings::default());
        assert_eq!(got, Outcome::Lifted);
    }

    #[test]
    fn the_pads_stop_on_the_box_and_hold_it_at_its_width() {
        let judged = JudgedObject::new(&brick());
        let (outcome, steps) = judged.trace(
            &FrankaHand::URDF,
            &top_down(0.0, 0.08),
            &JudgeSettings::default(),
        );
        assert_eq!(outcome, Outcome::Lifted);
        let last = steps.last().expect("steps");
        eprintln!(
            "opening {:.2} mm, turned {:.1}°",
            last.opening * 1e3,
            last.turned.to_degrees()
        );
        assert!((last.opening - 0.05).abs() < 0.001, "{last:?}");
    }

    #[test]
    fn the_same_grasp_ten_centimetres_off_lifts_nothing() {
        let got = judge_brick(&top_down(0.10, 0.08), &JudgeSettings::default());
        assert_eq!(got, Outcome::Dropped);
    }

    #[test]
    fn without_friction_the_box_slips_out() {
        let slippery = JudgeSettings {
            friction: 0.005,
            ..JudgeSettings::default()
        };
        let got = judge_brick(&top_down(0.0, 0.08), &slippery);
        assert_eq!(got, Outcome::Dropped);
    }

    #[test]
    fn a_grasp_that_puts_the_palm_into_the_box_is_a_collision() {
        // The pads 3 cm above the table: the palm's face, 3.9 cm behind them, is inside
        // the box.
        let got = judge_brick(&top_down(0.0, 0.03), &JudgeSettings::default());
        assert_eq!(got, Outcome::HitsObject);
    }

    #[test]
    fn a_grasp_whose_fingertips_reach_below_the_table_is_refused() {
        // From above, 20 cm beside the brick, the pads' centres 5 mm over the table: the
        // palm is in the air, the fingertips 7.3 mm beyond the pads' centres are not.
        let got = judge_brick(&top_down(0.2, 0.005), &JudgeSettings::default());
        assert_eq!(got, Outcome::HitsTable);
    }

    #[test]
    fn the_open_hand_around_a_bowls_wall_fits_the_decomposition() {
        // A grasp of the real-mesh eval, the jaw pinching the bowl's wall: with parry's
        // default concavity (0.01) the decomposition's parts filled the bowl's inside and
        // the open finger there was judged a collision, though it overlaps no triangle of
        // the mesh.
        let bowl =
            &MeshObject::load(&crate::sim::mesh::objects_dir().join("gso_white_bowl.obj")).unwrap();
        let grasp = JawGrasp::from_pose(
            &[
                -0.039237877800133075,
                -0.010155892804845777,
                0.026626263509488084,
            ],
            &[
                -0.1550976431164807,
                0.9818951156958192,
                0.09093723258513359,
                -0.059641618037775394,
            ],
        )
        .unwrap();
        let boxes = open_boxes(&FrankaHand::URDF, &grasp);
        assert!(
            boxes.iter().all(|(at, half)| !bowl.box_hits(at, *half)),
            "the open hand overlaps the mesh"
        );
        let coarse = JudgedObject {
            shape: SharedShape::convex_decomposition(bowl.vertices(), bowl.triangles()),
        };
        assert!(
            boxes.iter().any(|(at, half)| coarse.box_hits(at, *half)),
            "parry's default decomposition no longer fills the bowl"
        );
        assert_eq!(
            JudgedObject::new(bowl).fit(&FrankaHand::URDF, &grasp),
            Ok(())
        );
    }
}
