//! Simulated 3D objects sampled as point clouds with sensor-like noise, full or as one view
//! (the points a depth camera on one side would see), and a scripted 3D operator.

use super::compound::{self, Compound, Part};
use crate::geometry::{CloudInput, FeatureSettings, Object, Sampling, Surface, Vec3};
use crate::hands::Hand;
use crate::rng::SplitMix64;
use crate::training::{Label, TrainingExample};

/// A parametric solid, metres, centred on the origin before it is placed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A sphere of radius r.
    Sphere {
        /// Radius.
        r: f64,
    },
    /// A box with these full side lengths.
    Cuboid {
        /// Sides along x, y, z.
        size: [f64; 3],
    },
    /// An upright cylinder (axis z) with caps.
    Cylinder {
        /// Radius.
        r: f64,
        /// Height.
        h: f64,
    },
    /// An ellipsoid with these semi-axes.
    Ellipsoid {
        /// Semi-axes along x, y, z.
        axes: [f64; 3],
    },
    /// An everyday object built from parts (a mug with its handle, …), `scale` times its
    /// real size.
    Compound {
        /// Which.
        kind: Compound,
        /// Size factor.
        scale: f64,
    },
}

impl Solid {
    /// A name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Cuboid { .. } => "box",
            Self::Cylinder { .. } => "cylinder",
            Self::Ellipsoid { .. } => "ellipsoid",
            Self::Compound { kind, .. } => kind.name(),
        }
    }

    /// The center of mass in the solid's own frame (the origin but for compounds).
    pub fn center_of_mass(&self) -> Vec3 {
        match *self {
            Self::Compound { kind, scale } => compound::center_of_mass(&kind.parts(scale)),
            _ => Vec3::ZERO,
        }
    }

    /// A random surface point with its outward normal, area-uniform, in the solid's own frame
    /// (centered at the origin).
    pub fn sample(&self, rng: &mut SplitMix64) -> (Vec3, Vec3) {
        match *self {
            Self::Sphere { r } => {
                let n = random_unit(rng);
                (n * r, n)
            }
            Self::Ellipsoid { axes } => {
                // A sphere point u maps to a ∘ u; its area element grows with g(u) below, so
                // accepting with probability g / max g is area-uniform.
                let a = Vec3::from_array(axes);
                let g_max = (a.y * a.z).max(a.x * a.z).max(a.x * a.y);
                loop {
                    let u = random_unit(rng);
                    let g = ((u.x * a.y * a.z).powi(2)
                        + (u.y * a.x * a.z).powi(2)
                        + (u.z * a.x * a.y).powi(2))
                    .sqrt();
                    if rng.next_f64() * g_max <= g {
                        return (u * a, (u / a).normalize());
                    }
                }
            }
            Self::Cuboid { size } => Part::Cuboid {
                c: Vec3::ZERO,
                size: Vec3::from_array(size),
            }
            .sample(rng),
            Self::Compound { kind, scale } => compound::sample(&kind.parts(scale), rng),
            Self::Cylinder { r, h } => Part::Cylinder {
                c: Vec3::ZERO,
                axis: 2,
                r,
                h,
            }
            .sample(rng),
        }
    }

    /// The same solid `f` times as large.
    pub fn scaled(&self, f: f64) -> Self {
        match *self {
            Self::Sphere { r } => Self::Sphere { r: r * f },
            Self::Cuboid { size } => Self::Cuboid {
                size: size.map(|v| v * f),
            },
            Self::Cylinder { r, h } => Self::Cylinder { r: r * f, h: h * f },
            Self::Ellipsoid { axes } => Self::Ellipsoid {
                axes: axes.map(|v| v * f),
            },
            Self::Compound { kind, scale } => Self::Compound {
                kind,
                scale: scale * f,
            },
        }
    }

    /// A random solid of this kind: sizes ±20 % around this one's.
    pub fn random_like(&self, rng: &mut SplitMix64) -> Self {
        let mut f = || rng.range(0.8, 1.2);
        match *self {
            Self::Sphere { r } => Self::Sphere { r: r * f() },
            Self::Cuboid { size } => Self::Cuboid {
                size: [size[0] * f(), size[1] * f(), size[2] * f()],
            },
            Self::Cylinder { r, h } => Self::Cylinder {
                r: r * f(),
                h: h * f(),
            },
            Self::Ellipsoid { axes } => Self::Ellipsoid {
                axes: [axes[0] * f(), axes[1] * f(), axes[2] * f()],
            },
            Self::Compound { kind, scale } => Self::Compound {
                kind,
                scale: scale * f(),
            },
        }
    }
}

/// How much larger than [`SOLIDS`] the objects of the three-finger hand are: its fingers are
/// 12.6 cm long, the solids 5–8 cm across.
pub const THREE_FINGER_SCALE: f64 = 1.8;

/// Everyday objects at their real sizes: a torus, a mug, a pan, a bottle, a hammer.
pub const COMPOUNDS: [Solid; 5] = [
    Solid::Compound {
        kind: Compound::Torus,
        scale: 1.0,
    },
    Solid::Compound {
        kind: Compound::Mug,
        scale: 1.0,
    },
    Solid::Compound {
        kind: Compound::Pan,
        scale: 1.0,
    },
    Solid::Compound {
        kind: Compound::Bottle,
        scale: 1.0,
    },
    Solid::Compound {
        kind: Compound::Hammer,
        scale: 1.0,
    },
];

/// The solids of the 3D tests and benchmarks, at their nominal sizes.
pub const SOLIDS: [Solid; 4] = [
    Solid::Sphere { r: 0.03 },
    Solid::Cuboid {
        size: [0.05, 0.04, 0.06],
    },
    Solid::Cylinder { r: 0.025, h: 0.08 },
    Solid::Ellipsoid {
        axes: [0.035, 0.025, 0.03],
    },
];

fn random_unit(rng: &mut SplitMix64) -> Vec3 {
    loop {
        let v = Vec3::new(rng.normal(), rng.normal(), rng.normal());
        if v.length() > 1e-9 {
            return v.normalize();
        }
    }
}

/// A sampled cloud: what a sensor gives (points only) and the truth (exact normals).
#[derive(Debug, Clone)]
pub struct SampledCloud {
    /// The solid.
    pub solid: Solid,
    /// Points as the service receives them (no normals).
    pub input: CloudInput,
    /// The exact outward normal at each point, before noise.
    pub normals: Vec<[f64; 3]>,
    /// The pose the solid was placed at: rotation, then this offset.
    pub rotation: nalgebra::UnitQuaternion<f64>,
    /// The offset of the pose.
    pub offset: Vec3,
}

/// A contact counts as on the true surface within this distance of it (metres): the sensor
/// noise is 0.5 mm, and a finger closing on a point a few millimetres off the surface still
/// meets it with the normal there.
pub const TRUTH_TOLERANCE: f64 = 0.003;
/// Points of the noise-free whole surface a grasp is judged on.
pub const TRUTH_POINTS: usize = 40_000;

/// The whole, noise-free surface of a sampled cloud's object, placed as the cloud is:
/// [`TRUTH_POINTS`] points with their outward normals, the center of mass and R.
#[derive(Debug, Clone)]
pub struct TrueSurface {
    points: Vec<(Vec3, Vec3)>,
    com: Vec3,
    radius: f64,
}

impl TrueSurface {
    /// Whether contacts (points in the cloud's frame) make a force-closure grasp of the true
    /// object at friction `mu`: each must be within [`TRUTH_TOLERANCE`] of the surface (so a
    /// contact mirrored onto a hidden side that is not there fails), and the grasp is judged
    /// with the true normals there and the true center of mass.
    pub fn force_closure(&self, contacts: &[[f64; 3]], mu: f64) -> bool {
        let mut on_surface = Vec::with_capacity(contacts.len());
        for c in contacts {
            let c = Vec3::from_array(*c);
            let Some((p, n)) = self.nearest(c) else {
                return false;
            };
            if (p - c).length() > TRUTH_TOLERANCE {
                return false;
            }
            // Inward, as the wrench code takes it.
            on_surface.push((c, -n));
        }
        let w = crate::geometry::quality::wrenches_3d(&on_surface, self.com, self.radius, mu);
        crate::geometry::wrench::force_closure(&w)
    }

    /// The sample of the true surface nearest to `c`, with its outward normal.
    pub fn nearest(&self, c: Vec3) -> Option<(Vec3, Vec3)> {
        self.points
            .iter()
            .min_by(|a, b| {
                (a.0 - c)
                    .length_squared()
                    .total_cmp(&(b.0 - c).length_squared())
            })
            .copied()
    }
}

impl SampledCloud {
    /// The object's true surface, to judge several grasps of this cloud by (the same
    /// seeded samples every call).
    pub fn truth(&self) -> TrueSurface {
        let mut rng = SplitMix64::new(0x0074_7275_7468);
        let parts = match self.solid {
            Solid::Compound { kind, scale } => Some(kind.parts(scale)),
            _ => None,
        };
        let place = |v: Vec3| {
            let r = self.rotation * nalgebra::Vector3::new(v.x, v.y, v.z);
            Vec3::new(r.x, r.y, r.z)
        };
        let points: Vec<(Vec3, Vec3)> = (0..TRUTH_POINTS)
            .map(|_| {
                let (p, n) = match &parts {
                    Some(parts) => compound::sample(parts, &mut rng),
                    None => self.solid.sample(&mut rng),
                };
                (place(p) + self.offset, place(n))
            })
            .collect();
        let com = place(self.solid.center_of_mass()) + self.offset;
        let radius = points
            .iter()
            .map(|(p, _)| (*p - com).length())
            .fold(0.0, f64::max);
        TrueSurface {
            points,
            com,
            radius,
        }
    }

    /// [`TrueSurface::force_closure`] of this cloud's truth, for a single grasp.
    pub fn truth_force_closure(&self, contacts: &[[f64; 3]], mu: f64) -> bool {
        self.truth().force_closure(contacts, mu)
    }
}

/// `n` points of `solid`, turned by a random rotation and moved by a random offset, with
/// Gaussian noise of `noise` metres along each axis. With `view`, only the points whose
/// normal faces the camera direction (a single view) are kept.
pub fn sample_cloud(
    solid: Solid,
    n: usize,
    noise: f64,
    view: Option<[f64; 3]>,
    rng: &mut SplitMix64,
) -> SampledCloud {
    let axis = random_unit(rng);
    let angle = rng.range(0.0, std::f64::consts::TAU);
    let rot = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Unit::new_normalize(nalgebra::Vector3::new(axis.x, axis.y, axis.z)),
        angle,
    );
    let turn = |v: Vec3| {
        let r = rot * nalgebra::Vector3::new(v.x, v.y, v.z);
        Vec3::new(r.x, r.y, r.z)
    };
    let offset = Vec3::new(
        rng.range(-0.2, 0.2),
        rng.range(-0.2, 0.2),
        rng.range(0.0, 0.3),
    );
    let camera = view.map(|v| Vec3::from_array(v).normalize_or_zero());
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    // A compound's parts once, not per point.
    let parts = match solid {
        Solid::Compound { kind, scale } => Some(kind.parts(scale)),
        _ => None,
    };
    while points.len() < n {
        let (p, nrm) = match &parts {
            Some(parts) => compound::sample(parts, rng),
            None => solid.sample(rng),
        };
        let (p, nrm) = (turn(p), turn(nrm));
        if let Some(c) = camera
            && nrm.dot(-c) <= 0.0
        {
            continue;
        }
        let jitter = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * noise;
        let q = p + offset + jitter;
        points.push([q.x, q.y, q.z]);
        normals.push([nrm.x, nrm.y, nrm.z]);
    }
    SampledCloud {
        solid,
        input: CloudInput {
            points,
            normals: None,
            center_of_mass: Some({
                let c = offset + turn(solid.center_of_mass());
                [c.x, c.y, c.z]
            }),
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        normals,
        rotation: rot,
        offset,
    }
}

/// The best of `tries` random reachable force-closure contact sets (as many contacts as the
/// hand has fingers) on a cloud, by ε at friction `mu`: contacts as indices into the cloud's
/// points. The operator knows the object: reach, force closure and ε are judged with the
/// cloud's true normals, not estimated ones (which average two faces at an edge and make
/// an edge grasp look better than it is).
pub fn scripted_grasp_3d(
    hand: &dyn Hand,
    cloud: &SampledCloud,
    mu: f64,
    tries: usize,
    rng: &mut SplitMix64,
) -> Option<Vec<usize>> {
    scripted_grasp_on(hand, &cloud.input, &cloud.normals, mu, tries, rng)
}

/// [`scripted_grasp_3d`] on any cloud whose true normals are known (a real mesh's).
pub fn scripted_grasp_on(
    hand: &dyn Hand,
    input: &CloudInput,
    normals: &[[f64; 3]],
    mu: f64,
    tries: usize,
    rng: &mut SplitMix64,
) -> Option<Vec<usize>> {
    let known = CloudInput {
        normals: Some(normals.to_vec()),
        ..input.clone()
    };
    let surface =
        Surface::from_input(&known, &Sampling::default(), &FeatureSettings::default()).ok()?;
    let (z, n) = (surface.len(), hand.fingers());
    let mut best: Option<(f64, Vec<usize>)> = None;
    for _ in 0..tries {
        let mut set: Vec<usize> = (0..n).map(|_| rng.below(z)).collect();
        set.sort_unstable();
        set.dedup();
        if set.len() != n || !hand.reachable(&surface, &set) {
            continue;
        }
        if !surface.force_closure(&set, mu) {
            continue;
        }
        let q = surface.quality(&set, mu);
        if best.as_ref().is_none_or(|(e, _)| q.epsilon > *e) {
            best = Some((q.epsilon, set));
        }
    }
    best.map(|(_, s)| s.iter().map(|&k| surface.source_index(k)).collect())
}

/// Scripted examples on random variants of `solids` (`per_solid` each, `points` per cloud,
/// 0.5 mm noise), ids from 1.
pub fn scripted_examples_3d(
    hand: &dyn Hand,
    solids: &[Solid],
    per_solid: usize,
    points: usize,
    seed: u64,
) -> Vec<TrainingExample> {
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::new();
    for solid in solids {
        for _ in 0..per_solid {
            let variant = solid.random_like(&mut rng);
            let cloud = sample_cloud(variant, points, 0.0005, None, &mut rng);
            if let Some(contacts) = scripted_grasp_3d(hand, &cloud, 0.5, 1000, &mut rng) {
                out.push(TrainingExample {
                    id: out.len() as i64 + 1,
                    object: Object::Cloud(cloud.input),
                    contacts,
                    joints: None,
                    label: Label::Good,
                    task: "default".into(),
                });
            }
        }
    }
    out
}
