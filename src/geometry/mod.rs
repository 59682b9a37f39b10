//! Shapes in, features out: contours, sampled surfaces, local and global features, and the
//! analytic quality of a contact set. No learning and no I/O here.

pub mod cloud;
pub mod contour;
pub mod features;
pub mod quality;
pub mod surface;
pub mod wrench;

pub use cloud::{CloudInput, CloudSurface, Obstacles, Plane, PointsWithin, Support};
pub use contour::{Contour, ContourError};
pub use features::{FeatureScratch, FeatureSettings, GlobalFeatures};
pub use quality::{
    Quality, ferrari_canny_l1, force_closure_antipodal, quality_3d, wrenches_2d, wrenches_3d,
};
pub use surface::{ContourSurface, Object, ObjectInput, ObjectRef, Sampling, Surface};

/// The 2D vector type used throughout (parry's, glam based, f64).
pub type Vec2 = parry2d_f64::math::Vector;

/// The 3D vector type (parry3d's, glam based, f64).
pub type Vec3 = parry3d_f64::math::Vector;

/// Why an object cannot be turned into a surface to plan on. `field` is a JSON-pointer-like
/// path relative to the object (`contour[17][0]`, `center_of_mass[1]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// The contour itself is invalid.
    #[error("{field}: {source}")]
    Contour {
        /// Where in the object.
        field: String,
        /// What is wrong.
        #[source]
        source: ContourError,
    },
    /// Another field of the object is invalid.
    #[error("{field}: {reason}")]
    Invalid {
        /// Where in the object.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

impl GeometryError {
    /// The field the error is about, relative to the object.
    pub fn field(&self) -> &str {
        match self {
            Self::Contour { field, .. } | Self::Invalid { field, .. } => field,
        }
    }
}

/// Angle in [0, π] between two non-zero vectors.
pub(crate) fn angle_between(a: Vec2, b: Vec2) -> f64 {
    if a == Vec2::ZERO || b == Vec2::ZERO {
        return 0.0;
    }
    // atan2 stays accurate near 0 and π, where acos of a rounded cosine does not.
    a.perp_dot(b).abs().atan2(a.dot(b))
}

/// Andrew's monotone chain over `points`: the indices of the lower chain, then of the upper,
/// each from its first point to its last (so the hull's end points appear in both). A point
/// is dropped from a chain when the turn it makes is at most `turn` (pass 0 to drop collinear
/// points, a small negative number to keep them).
pub(crate) fn monotone_chains(points: &[Vec2], turn: f64) -> [Vec<usize>; 2] {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a]
            .x
            .total_cmp(&points[b].x)
            .then(points[a].y.total_cmp(&points[b].y))
    });
    order.dedup_by(|a, b| points[*a] == points[*b]);
    let chain = |iter: &mut dyn Iterator<Item = usize>| {
        let mut c: Vec<usize> = Vec::with_capacity(points.len());
        for q in iter {
            while c.len() >= 2 {
                let a = points[c[c.len() - 2]];
                let b = points[c[c.len() - 1]];
                if (b - a).perp_dot(points[q] - a) <= turn {
                    c.pop();
                } else {
                    break;
                }
            }
            c.push(q);
        }
        c
    };
    [
        chain(&mut order.iter().copied()),
        chain(&mut order.iter().rev().copied()),
    ]
}
