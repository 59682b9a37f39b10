//! Local features per point (step 1) and global features per contact set (step 3),
//! as `docs/method.md` (Features) defines them.

use super::surface::ContourSurface;
use super::{Vec2, angle_between};
use serde::{Deserialize, Serialize};

/// Which smoothing scales the features use; stored with every model so that planning computes
/// exactly the features the trees were trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureSettings {
    /// Half-window of each scale as a fraction of the perimeter L (2D) or diameter (3D).
    pub scales: Vec<f64>,
    /// Add, beyond the paper, two local features: `d_rel`, the point's distance to the center
    /// of mass ranked within the object (`(d − d_min) / (R − d_min)`), and `align_s`, the angle
    /// (over π) between the inward normal at scale s and the direction to the center of mass.
    #[serde(default)]
    pub extended: bool,
    /// Beyond the paper, on clouds without a `viewpoint`: look for parallel sheets in each
    /// neighbourhood (both faces of a thin wall, two parts across a narrow gap), keep them
    /// apart when thinning (so a thinned cloud may hold a few more points than the cap: a
    /// voxel on two sheets gives a point on each), and, where the normals are estimated,
    /// orient them so that each sheet keeps its own side (see `CloudSurface`). Off in this
    /// default, which the library's 2D and 3D evals keep; the service turns it on for 3D
    /// hands (`POST …/train` unless `{"features": {"sheets": false}}`) and so does the
    /// real-mesh eval: there, with the 3D jaw's square pads, it gives thin-walled objects
    /// (bowl, mug, ramekin) grasps on full clouds, at the cost of slower normals.
    #[serde(default)]
    pub sheets: bool,
}

impl Default for FeatureSettings {
    fn default() -> Self {
        Self {
            scales: vec![1.0 / 64.0, 1.0 / 32.0, 1.0 / 16.0, 1.0 / 8.0],
            extended: true,
            sheets: false,
        }
    }
}

impl FeatureSettings {
    /// Checks 1 to 8 scales, each in (0, 0.5).
    ///
    /// # Errors
    /// A reason when the settings are unusable.
    pub fn check(&self) -> Result<(), String> {
        if self.scales.is_empty() || self.scales.len() > 8 {
            return Err(format!(
                "1 to 8 scales are needed, got {}",
                self.scales.len()
            ));
        }
        for (i, f) in self.scales.iter().enumerate() {
            if !(f.is_finite() && *f > 0.0 && *f < 0.5) {
                return Err(format!("scales[{i}] = {f} is not in (0, 0.5)"));
            }
        }
        Ok(())
    }

    /// Names of the local features: `d_com`, `conv_1` … `conv_S`.
    pub fn local_names(&self) -> Vec<String> {
        let mut v = vec!["d_com".to_string()];
        v.extend((1..=self.scales.len()).map(|s| format!("conv_{s}")));
        if self.extended {
            v.push("d_rel".to_string());
            v.extend((1..=self.scales.len()).map(|s| format!("align_{s}")));
        }
        v
    }

    /// Names of the global features for `n` contacts: `d_ref`, `alpha_{i}_{s}`.
    pub fn global_names(&self, n: usize) -> Vec<String> {
        let mut v = vec!["d_ref".to_string()];
        for i in 1..=n {
            v.extend((1..=self.scales.len()).map(|s| format!("alpha_{i}_{s}")));
        }
        v
    }

    /// The scale whose α orders the contacts canonically.
    pub fn middle_scale(&self) -> usize {
        self.scales.len() / 2
    }
}

/// Global features of one contact set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GlobalFeatures {
    /// `[d_ref, α_{1,1..S}, …, α_{n,1..S}]` with contacts in canonical order.
    pub values: Vec<f64>,
    /// `order[k]` is the position in the caller's contact list of canonical contact k.
    pub order: Vec<usize>,
}

/// `d_com` and `conv_s` for every sample, row-major.
pub(crate) fn local_features_2d(s: &ContourSurface) -> Vec<f64> {
    let z = s.points.len();
    let scales = s.settings.scales.len();
    let width = s.settings.local_names().len();
    let mut out = vec![0.0; z * width];
    let c = s.center_of_mass;
    let r = if s.radius > 0.0 { s.radius } else { 1.0 };
    for i in 0..z {
        out[i * width] = (s.points[i] - c).length() / r;
    }
    if s.settings.extended {
        fill_extended(&mut out, width, scales, |i, sc| {
            angle_between(-s.normals[1 + sc][i], c - s.points[i])
        });
    }
    let l = s.contour.perimeter();
    for (si, (&k, f)) in s.windows.iter().zip(&s.settings.scales).enumerate() {
        let h = f * l;
        let count = (2 * k + 1) as f64;
        // Sliding sum of the 2k+1 samples centred on i.
        let mut sum = Vec2::ZERO;
        for j in 0..=2 * k {
            sum += s.points[(j + z - k) % z];
        }
        for i in 0..z {
            let mean = sum / count;
            let n = s.normals[1 + si][i];
            out[i * width + 1 + si] = n.dot(s.points[i] - mean) / h;
            sum -= s.points[(i + z - k) % z];
            sum += s.points[(i + k + 1) % z];
        }
    }
    out
}

/// The extended local features of every row of `out` (whose column 0 holds `d_com`):
/// `d_rel` after the `scales` convexities, then `align_s = angle(i, s) / π`.
pub(crate) fn fill_extended(
    out: &mut [f64],
    width: usize,
    scales: usize,
    angle: impl Fn(usize, usize) -> f64,
) {
    let z = out.len() / width;
    let d_min = (0..z).map(|i| out[i * width]).fold(f64::INFINITY, f64::min);
    let span = (1.0 - d_min).max(1e-12);
    for i in 0..z {
        out[i * width + 1 + scales] = (out[i * width] - d_min) / span;
        for sc in 0..scales {
            out[i * width + 2 + scales + sc] = angle(i, sc) / std::f64::consts::PI;
        }
    }
}

/// Centroid of the convex hull of `pts` (midpoint for two, area centroid otherwise; the
/// midpoint of the farthest pair when they are collinear).
pub(crate) fn hull_centroid_2d(pts: &[Vec2]) -> Vec2 {
    match pts.len() {
        0 => Vec2::ZERO,
        1 => pts[0],
        2 => (pts[0] + pts[1]) * 0.5,
        _ => {
            let hull = convex_hull_2d(pts);
            let m = hull.len();
            let mut a2 = 0.0;
            let mut cx = Vec2::ZERO;
            for i in 0..m {
                let p = hull[i];
                let q = hull[(i + 1) % m];
                let cr = p.perp_dot(q);
                a2 += cr;
                cx += (p + q) * cr;
            }
            let scale = hull
                .iter()
                .map(|p| p.length())
                .fold(0.0, f64::max)
                .max(1e-300);
            if a2.abs() <= 1e-12 * scale * scale {
                // A degenerate hull is a segment: its centroid is the midpoint of the two
                // points farthest apart.
                let mut best = (0.0, pts[0], pts[0]);
                for (i, &p) in pts.iter().enumerate() {
                    for &q in &pts[i + 1..] {
                        let d = (p - q).length();
                        if d > best.0 {
                            best = (d, p, q);
                        }
                    }
                }
                (best.1 + best.2) * 0.5
            } else {
                cx / (3.0 * a2)
            }
        }
    }
}

/// Andrew's monotone chain; collinear points dropped; counter-clockwise.
pub(crate) fn convex_hull_2d(pts: &[Vec2]) -> Vec<Vec2> {
    let [mut lower, upper] = super::monotone_chains(pts, 0.0);
    if lower.len() < 2 {
        return lower.into_iter().map(|i| pts[i]).collect();
    }
    // Each chain ends where the other starts.
    lower.pop();
    lower.extend(&upper[..upper.len() - 1]);
    lower.into_iter().map(|i| pts[i]).collect()
}

/// `d_ref` and `α_{i,s}` for the contact set, contacts in ascending α at the middle scale.
pub(crate) fn global_features_2d(s: &ContourSurface, contacts: &[usize]) -> GlobalFeatures {
    let mut scratch = FeatureScratch::default();
    let mut values = Vec::new();
    global_begin_2d(s, contacts, &mut scratch);
    global_finish_2d(s, contacts, &mut scratch, &mut values);
    GlobalFeatures {
        values,
        order: scratch.order,
    }
}

/// Reusable buffers for computing global features of many sets without allocating.
#[derive(Debug, Clone, Default)]
pub struct FeatureScratch {
    pts: Vec<Vec2>,
    alphas: Vec<f64>,
    order: Vec<usize>,
    reference: Vec2,
    d_ref: f64,
    /// Unit direction from each contact to the reference point (zero when they coincide).
    dirs: Vec<Vec2>,
    /// cos α per (contact, scale), NaN until computed.
    cosines: Vec<f64>,
}

impl FeatureScratch {
    /// The canonical order of the last set computed (see [`GlobalFeatures::order`]).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Stores a set's features computed all at once (3D): `d_ref`, α and cos α per (contact
    /// in the caller's order, scale), and the canonical order.
    pub(crate) fn set_eager(
        &mut self,
        d_ref: f64,
        alphas: Vec<f64>,
        cosines: Vec<f64>,
        order: Vec<usize>,
    ) {
        self.d_ref = d_ref;
        self.alphas = alphas;
        self.cosines = cosines;
        self.order = order;
    }

    /// Feature `f` (or its cosine) of a set stored with [`FeatureScratch::set_eager`]; NaN
    /// out of range, and for the cosine of `d_ref`.
    pub(crate) fn eager_value(&self, scales: usize, f: usize, cosine: bool) -> f64 {
        if f == 0 {
            return if cosine { f64::NAN } else { self.d_ref };
        }
        let (slot, sc) = ((f - 1) / scales, (f - 1) % scales);
        let Some(&k) = self.order.get(slot) else {
            return f64::NAN;
        };
        let values = if cosine { &self.cosines } else { &self.alphas };
        values.get(k * scales + sc).copied().unwrap_or(f64::NAN)
    }
}

/// α of contact `k` (position in `contacts`) at scale `sc`: the angle between the inward
/// normal there and the direction to the reference point (π/2 for a contact at the reference
/// point, which has no direction to it).
fn alpha_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &FeatureScratch,
    k: usize,
    sc: usize,
) -> f64 {
    let dir = scratch.dirs[k];
    if dir == Vec2::ZERO {
        return std::f64::consts::FRAC_PI_2;
    }
    angle_between(-s.normals[1 + sc][contacts[k]], dir)
}

/// cos α of contact `k` at scale `sc` (0 for a contact at the reference point): a dot product,
/// monotone in α, for tests and orderings that need no angle.
fn cos_alpha_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &FeatureScratch,
    k: usize,
    sc: usize,
) -> f64 {
    -s.normals[1 + sc][contacts[k]].dot(scratch.dirs[k])
}

/// Starts an on-demand evaluation of a set's global features: the reference point, `d_ref`
/// and the middle-scale α that fix the canonical order; other α wait for
/// [`global_value_2d`].
pub(crate) fn global_begin_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &mut FeatureScratch,
) {
    let scales = s.settings.scales.len();
    let n = contacts.len();
    scratch.pts.clear();
    scratch.pts.extend(contacts.iter().map(|&i| s.points[i]));
    let radius = if s.radius > 0.0 { s.radius } else { 1.0 };
    scratch.dirs.clear();
    if n == 2 {
        // The common case: the reference is the midpoint, the directions to it ±u.
        let (a, b) = (scratch.pts[0], scratch.pts[1]);
        scratch.reference = (a + b) * 0.5;
        let l = (b - a).length() * 0.5;
        let u = if l <= 1e-9 * radius {
            Vec2::ZERO
        } else {
            (b - a) * (0.5 / l)
        };
        scratch.dirs.extend([u, -u]);
    } else {
        scratch.reference = hull_centroid_2d(&scratch.pts);
        for k in 0..n {
            let v = scratch.reference - scratch.pts[k];
            let l = v.length();
            scratch.dirs.push(if l <= 1e-9 * radius {
                Vec2::ZERO
            } else {
                v / l
            });
        }
    }
    scratch.d_ref = (s.center_of_mass - scratch.reference).length() / radius;
    scratch.alphas.clear();
    scratch.alphas.resize(n * scales, f64::NAN);
    scratch.cosines.clear();
    scratch.cosines.resize(n * scales, f64::NAN);
    let mid = s.settings.middle_scale();
    for k in 0..n {
        scratch.cosines[k * scales + mid] = cos_alpha_2d(s, contacts, scratch, k, mid);
    }
    // Ascending α is descending cos α. Where the cosines at the middle scale differ by more
    // than 1e-9 so do the angles, and the order is the one of the α rounded to 1e-9 below;
    // only closer contacts need their angles.
    scratch.order.clear();
    let cos = &scratch.cosines;
    if n == 2 {
        scratch.order.extend(if cos[scales + mid] > cos[mid] {
            [1, 0]
        } else {
            [0, 1]
        });
    } else {
        scratch.order.extend(0..n);
        scratch.order.sort_by(|&a, &b| {
            cos[b * scales + mid]
                .total_cmp(&cos[a * scales + mid])
                .then(a.cmp(&b))
        });
    }
    let close = scratch
        .order
        .windows(2)
        .any(|w| (cos[w[0] * scales + mid] - cos[w[1] * scales + mid]).abs() <= 1e-9);
    if !close {
        return;
    }
    for k in 0..n {
        scratch.alphas[k * scales + mid] = alpha_2d(s, contacts, scratch, k, mid);
    }
    let key = |a: &[f64], k: usize, sc: usize| (a[k * scales + sc] * 1e9).round() as i64;
    scratch.order.clear();
    let alphas = &scratch.alphas;
    let tied = if n == 2 {
        // The common case, without a sort.
        let (k0, k1) = (key(alphas, 0, mid), key(alphas, 1, mid));
        scratch.order.extend(if k1 < k0 { [1, 0] } else { [0, 1] });
        k0 == k1
    } else {
        scratch.order.extend(0..n);
        scratch.order.sort_by(|&a, &b| {
            key(alphas, a, mid)
                .cmp(&key(alphas, b, mid))
                .then(a.cmp(&b))
        });
        scratch
            .order
            .windows(2)
            .any(|w| key(alphas, w[0], mid) == key(alphas, w[1], mid))
    };
    if tied {
        // Rare: the other scales decide, as in the eager computation.
        for k in 0..n {
            for sc in 0..scales {
                if scratch.alphas[k * scales + sc].is_nan() {
                    scratch.alphas[k * scales + sc] = alpha_2d(s, contacts, scratch, k, sc);
                }
            }
        }
        canonical_order(&scratch.alphas, scales, mid, &mut scratch.order);
    }
}

/// The canonical order of a set's contacts, 2D and 3D: ascending α at the middle scale `mid`
/// rounded to 1e-9 rad, ties broken by the α of each scale in turn, then by position, so
/// that the feature vector does not depend on how the fingers were numbered. `alphas[k ·
/// scales + s]` is contact k's α at scale s (all known); `order` gets the positions.
pub(crate) fn canonical_order(alphas: &[f64], scales: usize, mid: usize, order: &mut Vec<usize>) {
    let key = |k: usize, s: usize| (alphas[k * scales + s] * 1e9).round() as i64;
    order.clear();
    order.extend(0..alphas.len() / scales.max(1));
    order.sort_by(|&a, &b| {
        key(a, mid).cmp(&key(b, mid)).then_with(|| {
            (0..scales)
                .map(|s| key(a, s).cmp(&key(b, s)))
                .fold(std::cmp::Ordering::Equal, |o, c| o.then(c))
                .then(a.cmp(&b))
        })
    });
}

/// Global feature `f` (an index into [`FeatureSettings::global_names`]) of the set started
/// with [`global_begin_2d`], computed on first use.
pub(crate) fn global_value_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &mut FeatureScratch,
    f: usize,
) -> f64 {
    if f == 0 {
        return scratch.d_ref;
    }
    let Some((k, sc, i)) = angle_slot(s, scratch, f) else {
        return f64::NAN;
    };
    if scratch.alphas[i].is_nan() {
        scratch.alphas[i] = alpha_2d(s, contacts, scratch, k, sc);
    }
    scratch.alphas[i]
}

/// For global feature `f` ≥ 1 (an angle): the contact (position in the caller's list), the
/// scale, and the slot in the scratch buffers; None for `d_ref` or out of range.
fn angle_slot(
    s: &ContourSurface,
    scratch: &FeatureScratch,
    f: usize,
) -> Option<(usize, usize, usize)> {
    let scales = s.settings.scales.len();
    let (slot, sc) = (f.checked_sub(1)? / scales, (f.checked_sub(1)?) % scales);
    let &k = scratch.order.get(slot)?;
    Some((k, sc, k * scales + sc))
}

/// cos of global feature `f` when it is an angle α (NaN for `d_ref`), without computing
/// the angle: `α ≤ θ` exactly when `cos α ≥ cos θ`.
pub(crate) fn global_cos_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &mut FeatureScratch,
    f: usize,
) -> f64 {
    let Some((k, sc, i)) = angle_slot(s, scratch, f) else {
        return f64::NAN;
    };
    if scratch.cosines[i].is_nan() {
        scratch.cosines[i] = cos_alpha_2d(s, contacts, scratch, k, sc);
    }
    scratch.cosines[i]
}

/// All global features of the set started with [`global_begin_2d`], into `values`.
pub(crate) fn global_finish_2d(
    s: &ContourSurface,
    contacts: &[usize],
    scratch: &mut FeatureScratch,
    values: &mut Vec<f64>,
) {
    let width = 1 + contacts.len() * s.settings.scales.len();
    values.clear();
    for f in 0..width {
        values.push(global_value_2d(s, contacts, scratch, f));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ObjectInput, Sampling, Surface};
    use proptest::prelude::*;

    fn star(n: usize, spikes: usize, r0: f64, r1: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                let r = r0 + r1 * (spikes as f64 * a).cos();
                [r * a.cos() + 0.01, r * a.sin() - 0.02]
            })
            .collect()
    }

    fn surface(pts: Vec<[f64; 2]>, z: usize) -> Surface {
        Surface::from_input(
            &ObjectInput {
                contour: pts,
                center_of_mass: None,
            },
            &Sampling::Count(z),
            &FeatureSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn circle_points_are_convex_and_at_unit_distance() {
        let pts: Vec<[f64; 2]> = (0..360)
            .map(|i| {
                let a = (i as f64).to_radians();
                [0.04 * a.cos(), 0.04 * a.sin()]
            })
            .collect();
        let s = surface(pts, 360);
        let f = s.local_features();
        for row in f.chunks(10) {
            let row = &row[..5];
            assert!((row[0] - 1.0).abs() < 1e-9);
            for c in &row[1..] {
                assert!(*c > 0.0, "convexity {c}");
            }
        }
    }

    #[test]
    fn star_has_concave_and_convex_points() {
        let s = surface(star(400, 5, 0.05, 0.015), 400);
        let f = s.local_features();
        let conv: Vec<f64> = f.chunks(10).map(|r| r[2]).collect();
        assert!(conv.iter().any(|c| *c < -0.01));
        assert!(conv.iter().any(|c| *c > 0.01));
    }

    #[test]
    fn opposite_circle_points_have_zero_alpha_and_d_ref() {
        let pts: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let a = i as f64 / 200.0 * std::f64::consts::TAU;
                [0.03 * a.cos(), 0.03 * a.sin()]
            })
            .collect();
        let s = surface(pts, 200);
        let g = s.global_features(&[10, 110]);
        assert_eq!(g.values.len(), 9);
        assert!(g.values[0] < 1e-9);
        for a in &g.values[1..] {
            assert!(*a < 1e-6, "alpha {a}");
        }
        // Canonical order: swapping the contacts gives the same vector.
        let g2 = s.global_features(&[110, 10]);
        for (a, b) in g.values.iter().zip(&g2.values) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    /// The global features as `docs/method.md` (Features) states them, computed naively: every α by
    /// `angle_between`, contacts sorted by α at the middle scale rounded to 1e-9, then by the
    /// other scales.
    fn naive_global(s: &ContourSurface, contacts: &[usize]) -> Vec<f64> {
        let pts: Vec<Vec2> = contacts.iter().map(|&i| s.points[i]).collect();
        let r = hull_centroid_2d(&pts);
        let scales = s.settings.scales.len();
        let alphas: Vec<Vec<f64>> = contacts
            .iter()
            .zip(&pts)
            .map(|(&i, &p)| {
                (0..scales)
                    .map(|sc| {
                        if (r - p).length() <= 1e-9 * s.radius {
                            std::f64::consts::FRAC_PI_2
                        } else {
                            angle_between(-s.normals[1 + sc][i], r - p)
                        }
                    })
                    .collect()
            })
            .collect();
        let mid = s.settings.middle_scale();
        let key = |a: &[f64], sc: usize| (a[sc] * 1e9).round() as i64;
        let mut order: Vec<usize> = (0..contacts.len()).collect();
        order.sort_by(|&a, &b| {
            key(&alphas[a], mid)
                .cmp(&key(&alphas[b], mid))
                .then_with(|| {
                    (0..scales)
                        .map(|sc| key(&alphas[a], sc).cmp(&key(&alphas[b], sc)))
                        .fold(std::cmp::Ordering::Equal, |o, c| o.then(c))
                })
        });
        let mut v = vec![(s.center_of_mass - r).length() / s.radius];
        for k in order {
            v.extend(&alphas[k]);
        }
        v
    }

    #[test]
    fn global_features_match_a_naive_computation() {
        let mut rng = crate::rng::SplitMix64::new(9);
        for (shape, z) in [
            (star(300, 5, 0.05, 0.012), 300),
            (star(400, 4, 0.05, 0.01), 400),
        ] {
            let s = surface(shape, z);
            let Surface::Contour(c) = &s else {
                unreachable!("a contour")
            };
            let mut sets: Vec<Vec<usize>> = (0..400)
                .map(|_| {
                    let n = 2 + rng.below(3);
                    let mut set: Vec<usize> = (0..n).map(|_| rng.below(z)).collect();
                    set.dedup();
                    set
                })
                .collect();
            // Symmetric contacts (equal α at every scale, so the tie-break decides) and two
            // coincident contacts (both at the reference point).
            sets.push(vec![0, z / 4, z / 2, 3 * z / 4]);
            sets.push(vec![z / 8, 3 * z / 8, 5 * z / 8, 7 * z / 8]);
            sets.push(vec![7, 7]);
            for set in &sets {
                let fast = s.global_features(set).values;
                let naive = naive_global(c, set);
                assert_eq!(fast.len(), naive.len());
                for (a, b) in fast.iter().zip(&naive) {
                    assert!((a - b).abs() < 1e-12, "{set:?}: {fast:?} vs {naive:?}");
                }
            }
        }
    }

    #[test]
    fn global_features_read_in_any_order_give_the_same_vector() {
        let s = surface(star(300, 5, 0.05, 0.012), 300);
        let Surface::Contour(c) = &s else {
            unreachable!("a contour")
        };
        let mut scratch = FeatureScratch::default();
        let mut values = Vec::new();
        let mut rng = crate::rng::SplitMix64::new(3);
        for _ in 0..500 {
            let n = 2 + rng.below(3);
            let mut set: Vec<usize> = (0..n).map(|_| rng.below(300)).collect();
            set.dedup();
            let eager = s.global_features(&set).values;
            global_begin_2d(c, &set, &mut scratch);
            // Read a few values first, in a scrambled order, then all.
            for f in [eager.len() - 1, 0, 2] {
                assert_eq!(global_value_2d(c, &set, &mut scratch, f), eager[f]);
            }
            global_finish_2d(c, &set, &mut scratch, &mut values);
            assert_eq!(values, eager, "{set:?}");
        }
        // Symmetric contacts tie at every scale but one.
        let sym = surface(star(400, 4, 0.05, 0.01), 400);
        let Surface::Contour(c) = &sym else {
            unreachable!("a contour")
        };
        for set in [[0usize, 100, 200, 300], [50, 150, 250, 350]] {
            global_begin_2d(c, &set, &mut scratch);
            global_finish_2d(c, &set, &mut scratch, &mut values);
            assert_eq!(values, sym.global_features(&set).values);
        }
    }

    #[test]
    fn hull_centroid_of_a_triangle_and_collinear_points() {
        let t = [
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(0.0, 3.0),
        ];
        assert!((hull_centroid_2d(&t) - Vec2::new(1.0, 1.0)).length() < 1e-12);
        let l = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(2.0, 0.0),
        ];
        assert!((hull_centroid_2d(&l) - Vec2::new(1.0, 0.0)).length() < 1e-12);
    }

    /// The outline of a plus sign with arms `arm` long and `thick` wide, one vertex per
    /// millimetre step, counter-clockwise.
    fn unit_step_cross(arm: usize, thick: usize) -> Vec<[f64; 2]> {
        let (a, t) = (arm as i64, thick as i64);
        // Corners of the cross, counter-clockwise, in steps.
        let corners = [
            (t, 0),
            (t + a, 0),
            (t + a, t),
            (t, t),
            (t, t + a),
            (0, t + a),
            (0, t),
            (-a, t),
            (-a, 0),
            (0, 0),
            (0, -a),
            (t, -a),
        ];
        let mut out = Vec::new();
        for k in 0..corners.len() {
            let (x0, y0) = corners[k];
            let (x1, y1) = corners[(k + 1) % corners.len()];
            let steps = (x1 - x0).abs().max((y1 - y0).abs());
            for s in 0..steps {
                let x = x0 + (x1 - x0).signum() * s;
                let y = y0 + (y1 - y0).signum() * s;
                out.push([x as f64 * 1e-3, y as f64 * 1e-3]);
            }
        }
        out
    }

    fn transform(pts: &[[f64; 2]], angle: f64, scale: f64, tx: f64, ty: f64) -> Vec<[f64; 2]> {
        let (s, c) = angle.sin_cos();
        pts.iter()
            .map(|p| {
                [
                    scale * (c * p[0] - s * p[1]) + tx,
                    scale * (s * p[0] + c * p[1]) + ty,
                ]
            })
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn features_are_invariant_to_rotation_translation_and_scale(
            angle in -3.1f64..3.1, scale in 0.2f64..20.0, tx in -1.0f64..1.0, ty in -1.0f64..1.0,
            spikes in 3usize..7, depth in 0.1f64..0.4, a in 0usize..300, b in 0usize..300,
        ) {
            let base = star(300, spikes, 0.05, 0.05 * depth);
            let s0 = surface(base.clone(), 300);
            let s1 = surface(transform(&base, angle, scale, tx, ty), 300);
            let f0 = s0.local_features();
            let f1 = s1.local_features();
            for (x, y) in f0.iter().zip(&f1) {
                prop_assert!((x - y).abs() < 1e-7, "local {x} vs {y}");
            }
            prop_assume!(a != b);
            let g0 = s0.global_features(&[a, b]);
            let g1 = s1.global_features(&[a, b]);
            for (x, y) in g0.values.iter().zip(&g1.values) {
                prop_assert!((x - y).abs() < 1e-7, "global {x} vs {y}");
            }
        }

        #[test]
        fn features_do_not_depend_on_the_starting_vertex(
            seed in 0u64..1000, vertices in 40usize..400, shift in 1usize..400,
            a in 0usize..300, b in 0usize..300, c in 0usize..300,
        ) {
            // An irregular polygon (one vertex is farthest from the centroid): resampling starts
            // there whatever the caller's first vertex, so the samples, and every feature of
            // sample i, are the same.
            let mut rng = crate::rng::SplitMix64::new(seed);
            let base: Vec<[f64; 2]> = (0..vertices)
                .map(|i| {
                    let t = i as f64 / vertices as f64 * std::f64::consts::TAU;
                    let r = 0.03 * (1.0 + 0.3 * (3.0 * t).cos()) + rng.range(0.0, 0.004);
                    [r * t.cos() + 0.2, r * t.sin() - 0.1]
                })
                .collect();
            let shift = shift % vertices;
            let mut rotated = base.clone();
            rotated.rotate_left(shift);
            let s0 = surface(base, 300);
            let s1 = surface(rotated, 300);
            let f0 = s0.local_features();
            let f1 = s1.local_features();
            for (x, y) in f0.iter().zip(&f1) {
                prop_assert!((x - y).abs() < 1e-9, "local {x} vs {y}");
            }
            prop_assume!(a != b && b != c && a != c);
            let g0 = s0.global_features(&[a, b, c]);
            let g1 = s1.global_features(&[c, a, b]);
            for (x, y) in g0.values.iter().zip(&g1.values) {
                prop_assert!((x - y).abs() < 1e-9, "global {x} vs {y}");
            }
        }

        #[test]
        fn a_symmetric_outline_gives_the_same_features_at_the_same_points(
            arm in 3usize..12, thick in 2usize..6, shift in 1usize..400,
        ) {
            // A plus sign has eight farthest corners: the start may move to another of them,
            // but the samples are the same set of points, with the same features.
            let base = unit_step_cross(arm, thick);
            let z = base.len();
            let mut rotated = base.clone();
            rotated.rotate_left(shift % z);
            let s0 = surface(base, z);
            let s1 = surface(rotated, z);
            let (f0, f1) = (s0.local_features(), s1.local_features());
            let w = f0.len() / z;
            let key = |p: Vec<f64>| ((p[0] * 1e7).round() as i64, (p[1] * 1e7).round() as i64);
            let index1: std::collections::HashMap<_, _> = (0..z).map(|i| (key(s1.point(i)), i)).collect();
            for i in 0..z {
                let j = index1[&key(s0.point(i))];
                for k in 0..w {
                    prop_assert!((f0[i * w + k] - f1[j * w + k]).abs() < 1e-9);
                }
            }
        }
    }
}
