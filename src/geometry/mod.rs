//! Shapes in, features out: contours, sampled surfaces, local and global features, and the
//! analytic quality of a contact set. No learning and no I/O here.

pub mod contour;
pub mod features;
pub mod quality;
pub mod surface;

pub use contour::{Contour, ContourError};
pub use features::{FeatureScratch, FeatureSettings, GlobalFeatures};
pub use quality::{Quality, ferrari_canny_l1, force_closure_antipodal, wrenches_2d};
pub use surface::{ContourSurface, ObjectInput, Sampling, Surface};

/// The 2D vector type used throughout (parry's, glam based, f64).
pub type Vec2 = parry2d_f64::math::Vector;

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
