//! Simulation: parametric shapes, the paper's 24-object library, a scripted operator (the
//! best grasp) and a simulated one (a human-like grasp), for tests, benchmarks, demos and
//! `eval`.

pub mod compound;
pub mod library;
pub mod mesh;
pub mod operator;
pub mod oracle;
pub mod physics;
pub mod shapes;
pub mod solids;

pub use compound::Compound;
pub use library::{Category, LibraryObject, LibraryShape};
pub use operator::{ScriptedOperator, SimulatedOperator};
pub use shapes::{Shape, ShapeKind};
pub use solids::{
    COMPOUNDS, SOLIDS, SampledCloud, Solid, THREE_FINGER_SCALE, TRUTH_TOLERANCE, TrueSurface,
    sample_cloud, scripted_examples_3d, scripted_grasp_3d, scripted_grasp_on,
};

use crate::geometry::ObjectInput;
use crate::hands::{ParallelJaw, ParallelJawParams};
use crate::training::TrainingExample;

/// Training settings of the benchmarks and experiments at z = 1,000: the default ones, but
/// resampling keeps up to 2,048 points (the default caps z at 512).
pub fn full_resolution_training() -> crate::training::TrainingSettings {
    crate::training::TrainingSettings {
        sampling: crate::geometry::Sampling::Auto {
            min: 256,
            max: 2048,
        },
        ..crate::training::TrainingSettings::default()
    }
}

/// The scene the planning figures of `docs/measured.md` are measured on (`benches/planning.rs`,
/// `examples/loop_plan.rs`): the example gripper, 40 scripted examples on the ten training
/// kinds, and a 1,000-point rounded rectangle none of them is.
pub fn benchmark_scene() -> (ParallelJaw, Vec<TrainingExample>, ObjectInput) {
    let hand =
        ParallelJaw::new(ParallelJawParams::EXAMPLE).expect("the example parameters are valid");
    let examples = ScriptedOperator::default().examples(&hand, &ShapeKind::TRAINING, 40, 11, 240);
    let shape = Shape::new(
        ShapeKind::RoundedRectangle,
        0.06,
        0.6,
        0.4,
        [0.0, 0.0],
        1000,
    );
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    (hand, examples, object)
}
