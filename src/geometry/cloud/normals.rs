//! Normals by PCA of the k nearest neighbours, oriented consistently along the surface;
//! thin walls and facing sheets keep their own sides.

use super::CloudSurface;
use super::downsample::LAYER_RATIO;
use crate::geometry::Vec3;

/// Neighbours of the PCA normal estimate (the point itself included).
pub(super) const NORMAL_NEIGHBOURS: usize = 16;

impl CloudSurface {
    /// Normals by PCA of the nearest neighbours (the eigenvector of the smallest eigenvalue of
    /// their covariance), oriented consistently along the surface (see [`orient_along_tree`]).
    ///
    /// Near an edge a point's own neighbourhood spans two faces and its PCA normal averages
    /// them (45° off on a box's edge). A point whose surface variation is above
    /// [`SHIFT_VARIATION`] takes instead the normal of a shifted neighbourhood, as
    /// sharp-feature normal estimators do: among its neighbours and theirs, the one whose own
    /// neighbourhood is flattest, if at most half as curved as its own and its plane passes
    /// through the point (within 3 × that plane's RMS residual). Beside an edge that is the
    /// normal of the face the point lies on. On a 5,000-point box ×1.8 (seed 3 of
    /// `examples/normals.rs`) it leaves 57 of 2,037 normals more than 20° off.
    ///
    /// With `look_for_sheets`, a point whose neighbours lie on two parallel sheets or more
    /// (both faces of a thin wall, two parts across a narrow gap: see [`two_sheets`]) takes
    /// the sheets' normal, refit, and [`orient`] keeps each sheet on its own side.
    pub(super) fn pca_normals(&self, look_for_sheets: bool) -> Vec<Vec3> {
        use rayon::prelude::*;
        let (fits, near): (Vec<PlaneFit>, Vec<Vec<u32>>) = self
            .points
            .par_iter()
            .map(|&p| {
                let near = self.nearest(p, NORMAL_NEIGHBOURS);
                let fit = plane_fit(near.iter().map(|&j| self.points[j]));
                (fit, near.into_iter().map(|j| j as u32).collect())
            })
            .unzip();
        // Oriented on the smooth PCA field: across a sharp edge the shifted normals turn by
        // 90°, and a sign carried over 90° is a coin flip (a pan's 1.2 cm handle lost a
        // tenth of its normals so).
        let mut normals: Vec<Vec3> = fits
            .iter()
            .zip(&self.points)
            .map(|(f, &p)| {
                if f.normal.dot(p - self.center_of_mass) < 0.0 {
                    -f.normal
                } else {
                    f.normal
                }
            })
            .collect();
        if !look_for_sheets {
            orient_along_tree(&self.points, &mut normals, &near, self.center_of_mass);
            return self.shifted_normals(normals, &fits, &near, &[]);
        }
        let floor = SHIFT_RMS_FLOOR * self.radius;
        let sheets: Vec<Option<Sheets>> = (0..self.points.len())
            .into_par_iter()
            .map(|i| {
                // One sheet, flat or gently curved, fits a plane closely.
                if fits[i].variation < SHEET_VARIATION {
                    return None;
                }
                let at: Vec<Vec3> = near[i].iter().map(|&j| self.points[j as usize]).collect();
                two_sheets(self.points[i], &at, normals[i], floor)
            })
            .collect();
        // Again from the sheets' normal of the first neighbours that saw sheets, where the
        // point's own fit was tilted too far to start from.
        let sheets: Vec<Option<Sheets>> = (0..self.points.len())
            .into_par_iter()
            .map(|i| {
                if sheets[i].is_some() || fits[i].variation < SHEET_VARIATION {
                    return sheets[i];
                }
                let at: Vec<Vec3> = near[i].iter().map(|&j| self.points[j as usize]).collect();
                near[i]
                    .iter()
                    .filter_map(|&j| sheets[j as usize])
                    .take(3)
                    .find_map(|sh| two_sheets(self.points[i], &at, sh.normal, floor))
            })
            .collect();
        // On two sheets the refit normal is the sheets': the fit through both tilts. Its
        // sign is `orient`'s to set.
        for (n, sh) in normals.iter_mut().zip(&sheets) {
            if let Some(sh) = sh {
                *n = sh.normal;
            }
        }
        // Flat around, or on sheets once refit: where a patch of `orient` may grow.
        let clean: Vec<bool> = fits
            .iter()
            .zip(&sheets)
            .map(|(f, sh)| f.variation <= SHIFT_VARIATION || sh.is_some())
            .collect();
        orient(
            &self.points,
            &mut normals,
            &near,
            &sheets,
            &clean,
            self.center_of_mass,
        );
        self.shifted_normals(normals, &fits, &near, &sheets)
    }

    /// The oriented normals, with a point beside an edge (surface variation above
    /// [`SHIFT_VARIATION`]) given the normal of a shifted neighbourhood (see
    /// [`CloudSurface::pca_normals`]), its sign kept. `sheets`: each point's, or empty when
    /// none were looked for.
    pub(super) fn shifted_normals(
        &self,
        normals: Vec<Vec3>,
        fits: &[PlaneFit],
        near: &[Vec<u32>],
        sheets: &[Option<Sheets>],
    ) -> Vec<Vec3> {
        use rayon::prelude::*;
        normals
            .par_iter()
            .enumerate()
            .map(|(i, &smooth)| {
                let p = self.points[i];
                let own = &fits[i];
                let on_sheets = |k: usize| sheets.get(k).is_some_and(Option::is_some);
                if own.variation <= SHIFT_VARIATION || on_sheets(i) {
                    // Smooth here, or on two sheets (their normal, refit): the point's own
                    // neighbourhood is the best.
                    return smooth;
                }
                let mut best = own;
                for &j in &near[i] {
                    for &k in &near[j as usize] {
                        let f = &fits[k as usize];
                        // A neighbourhood on two sheets is flat only once refit.
                        if !on_sheets(k as usize)
                            && f.variation < best.variation
                            && f.variation <= 0.5 * own.variation
                            && f.normal.dot(p - f.mean).abs()
                                <= 3.0 * f.rms.max(SHIFT_RMS_FLOOR * self.radius)
                        {
                            best = f;
                        }
                    }
                }
                if best.normal.dot(smooth) < 0.0 {
                    -best.normal
                } else {
                    best.normal
                }
            })
            .collect()
    }

    /// Per radius `h` of `radii`, per point, the mean of the ball of radius `h` and its mean
    /// normal (renormalised; the point's own normal when they cancel). One query per point,
    /// of the largest ball: a smaller ball's points are those of it within its radius (the
    /// distance squared as the tree measures it, so the same points).
    pub(super) fn ball_means(&self, radii: &[f64]) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
        use rayon::prelude::*;
        let largest = radii.iter().copied().fold(0.0, f64::max);
        let squared: Vec<f64> = radii.iter().map(|h| h * h).collect();
        let per_point: Vec<Vec<(Vec3, Vec3)>> = self
            .points
            .par_iter()
            .enumerate()
            .map(|(i, &p)| {
                let ball = self.within(p, largest);
                let mut sums = vec![(Vec3::ZERO, Vec3::ZERO, 0usize); radii.len()];
                for &j in &ball {
                    let q = self.points[j];
                    let d2 = (p.x - q.x) * (p.x - q.x)
                        + (p.y - q.y) * (p.y - q.y)
                        + (p.z - q.z) * (p.z - q.z);
                    for (sum, &h2) in sums.iter_mut().zip(&squared) {
                        if d2 <= h2 {
                            sum.0 += q;
                            sum.1 += self.normals[0][j];
                            sum.2 += 1;
                        }
                    }
                }
                sums.into_iter()
                    .map(|(sp, sn, count)| {
                        let mean = if count == 0 { p } else { sp / count as f64 };
                        let n = sn.normalize_or_zero();
                        (
                            mean,
                            if n == Vec3::ZERO {
                                self.normals[0][i]
                            } else {
                                n
                            },
                        )
                    })
                    .collect()
            })
            .collect();
        (0..radii.len())
            .map(|s| per_point.iter().map(|row| row[s]).unzip())
            .collect()
    }
}

/// Orients unoriented normals consistently along the surface (the default; with
/// [`FeatureSettings::sheets`], [`orient`] does), as Hoppe et al. do ("Surface
/// reconstruction from unorganized points", SIGGRAPH 1992): from the point farthest
/// from the center of mass (whose outward normal points away from it on any shape), the
/// orientation spreads to neighbours along a maximum spanning tree of |nᵢ · nⱼ|, so through
/// smooth regions first. "Away from the center of mass" alone fails where the surface faces
/// the center: a torus's inner ring, a mug's inside. Two neighbours are joined only on the
/// same sheet, where the step between them lies within 30° of the tangent plane: across a
/// thin wall (a pan's two faces a few millimetres apart) the step runs along the normal and
/// would flip one side. A part the tree does not reach starts again from its own farthest
/// point; every point keeps "away from the center" until reached.
pub(super) fn orient_along_tree(
    points: &[Vec3],
    normals: &mut [Vec3],
    near: &[Vec<u32>],
    com: Vec3,
) {
    use std::collections::BinaryHeap;
    #[derive(PartialEq)]
    struct Edge(f64, u32, u32);
    impl Eq for Edge {}
    impl PartialOrd for Edge {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Edge {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&other.0).then(other.2.cmp(&self.2))
        }
    }
    let z = points.len();
    let mut order: Vec<usize> = (0..z).collect();
    order.sort_by(|&a, &b| {
        (points[b] - com)
            .length_squared()
            .total_cmp(&(points[a] - com).length_squared())
    });
    let mut reached = vec![false; z];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Edge>, reached: &[bool], normals: &[Vec3], i: usize| {
        for &j in &near[i] {
            let j = j as usize;
            if reached[j] || j == i {
                continue;
            }
            let step = points[j] - points[i];
            let len = step.length();
            // Off the tangent plane by more than 30°: across a wall, not along the surface.
            if len == 0.0 || step.dot(normals[i]).abs() > 0.5 * len {
                continue;
            }
            heap.push(Edge(normals[i].dot(normals[j]).abs(), i as u32, j as u32));
        }
    };
    for &seed in &order {
        if reached[seed] {
            continue;
        }
        reached[seed] = true;
        push(&mut heap, &reached, normals, seed);
        while let Some(Edge(_, from, to)) = heap.pop() {
            let (from, to) = (from as usize, to as usize);
            if reached[to] {
                continue;
            }
            reached[to] = true;
            if normals[to].dot(normals[from]) < 0.0 {
                normals[to] = -normals[to];
            }
            push(&mut heap, &reached, normals, to);
        }
    }
}

/// Orients unoriented normals consistently along the surface, with a union-find that keeps
/// each member's sign relative to its root (so that a later, weaker edge that disagrees with
/// the forest is dropped), as Hoppe et al. orient along a spanning tree ("Surface
/// reconstruction from unorganized points", SIGGRAPH 1992):
/// 1. **patches**, a maximum spanning forest (Kruskal) of the neighbours joined where the
///    surface is smooth between them, weighted |nᵢ · nⱼ|: both points flat around or on
///    sheets (see [`two_sheets`]), normals within 18°, the step within 8.6° of both tangent
///    planes (across a wall a few millimetres thick the step runs along the normal), and
///    neither point seeing the other off its own sheet (on a 1 mm wall both faces, and a rim
///    between them, lie within one neighbourhood);
/// 2. **between patches**, every other pair of neighbours votes, and the votes are summed
///    per pair of groups; in rounds as in Borůvka's method each group joins the one its
///    summed votes tie it to most, so that a strip of points beside an edge joins a face by
///    all its votes and a few wrong ones (at a corner where no sheets are seen) are outvoted:
///    - across two sheets (both faces of a thin wall, two parts across a narrow gap), weight
///      1, for opposed normals: along any line a closed surface is entered and left in turn,
///      so the next sheet faces the other way, across a wall (both face out) as across a
///      gap (both face in);
///    - along a sheet (normals within 37°, the step within 30° of the tangent plane),
///      weight |nᵢ · nⱼ|, for normals on the same side;
///    - across a fold (normals turned further), weight half its sharpness: each point lies
///      below the other's tangent plane where the fold is convex, above where it is concave,
///      so the two heights agree in sign once both normals face out.
///
/// Each tree then takes the sign that makes Σ n · (p − c) positive: on a closed surface
/// sampled evenly that is 3 × its volume over the area per point (the divergence theorem),
/// whatever the shape; on one point, "away from the center".
pub(super) fn orient(
    points: &[Vec3],
    normals: &mut [Vec3],
    near: &[Vec<u32>],
    sheets: &[Option<Sheets>],
    clean: &[bool],
    com: Vec3,
) {
    use std::collections::HashMap;
    let z = points.len();
    // Seen from a point on two sheets (i's view first): j on the same sheet, the other, or
    // between them.
    let across = |i: usize, j: usize| {
        let step = points[j] - points[i];
        match (sheets[i], sheets[j]) {
            (Some(sh), _) => sh.side(step.dot(sh.normal)),
            (None, Some(sh)) => sh.side(-step.dot(sh.normal)),
            (None, None) => Some(false),
        }
    };
    let pairs = || {
        (0..z).flat_map(move |i| {
            near[i]
                .iter()
                .map(move |&j| (i, j as usize))
                .filter(|&(i, j)| i != j)
        })
    };
    // 1. Patches.
    let mut edges: Vec<(f64, usize, usize, bool)> = Vec::new();
    for (i, j) in pairs() {
        let step = points[j] - points[i];
        let (len, dot) = (step.length(), normals[i].dot(normals[j]));
        if len > 0.0
            && clean[i]
            && clean[j]
            && dot.abs() >= PATCH_TURN
            && step.dot(normals[i]).abs() <= PATCH_STEP * len
            && step.dot(normals[j]).abs() <= PATCH_STEP * len
            && across(i, j) == Some(false)
            && across(j, i) == Some(false)
        {
            edges.push((dot.abs(), i, j, dot < 0.0));
        }
    }
    let mut patches = SignedForest::new(z);
    patches.join_all(&mut edges);
    let mut patch_of = vec![0usize; z];
    for i in 0..z {
        let (root, flip) = patches.find(i);
        if flip {
            normals[i] = -normals[i];
        }
        patch_of[i] = root;
    }
    // 2. Votes between patches: positive for the same sign as the normals now are.
    let vote = |normals: &[Vec3], i: usize, j: usize| -> Option<f64> {
        let step = points[j] - points[i];
        let (len, dot) = (step.length(), normals[i].dot(normals[j]));
        if len == 0.0 {
            return None;
        }
        let sheet = (across(i, j), across(j, i));
        if dot.abs() < SHEET_TURN {
            let (h_i, h_j) = (step.dot(normals[i]), -step.dot(normals[j]));
            let sharp = h_i.abs().min(h_j.abs()) / len;
            (sharp >= FOLD_SHARPNESS).then(|| 0.5 * sharp * (h_i * h_j).signum())
        } else if dot.abs() >= SHEET_COS && matches!(sheet, (Some(true), _) | (_, Some(true))) {
            Some(-dot.signum())
        } else if sheet == (Some(false), Some(false)) && step.dot(normals[i]).abs() <= 0.5 * len {
            Some(dot)
        } else {
            None
        }
    };
    // Rounds as in Borůvka's method: each group joins the one its votes tie it to most, then
    // the votes are summed again between the larger groups, so that a strip of points beside
    // an edge joins a face by all its votes, not by its strongest single point's.
    // Each pair's vote on the normals as they are now; a flip of either end turns it.
    let ballots: Vec<(u32, u32, f64)> = pairs()
        .filter(|&(i, j)| patch_of[i] != patch_of[j])
        .filter_map(|(i, j)| vote(normals, i, j).map(|v| (i as u32, j as u32, v)))
        .collect();
    let mut flipped = vec![false; z];
    let mut group = patch_of;
    loop {
        let mut votes: HashMap<(usize, usize), f64> = HashMap::new();
        for &(i, j, v) in &ballots {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (group[i], group[j]);
            if a == b {
                continue;
            }
            let v = if flipped[i] != flipped[j] { -v } else { v };
            *votes.entry((a.min(b), a.max(b))).or_insert(0.0) += v;
        }
        let mut best: HashMap<usize, (f64, usize, usize, bool)> = HashMap::new();
        // Votes that cancel say nothing: no join on them.
        for (&(a, b), &v) in votes.iter().filter(|(_, v)| v.abs() > 1e-9) {
            let edge = (v.abs(), a, b, v < 0.0);
            for g in [a, b] {
                let e = best.entry(g).or_insert(edge);
                if edge.0 > e.0 || (edge.0 == e.0 && (a, b) < (e.1, e.2)) {
                    *e = edge;
                }
            }
        }
        let mut edges: Vec<(f64, usize, usize, bool)> = best.into_values().collect();
        edges.sort_by(|x, y| x.1.cmp(&y.1).then(x.2.cmp(&y.2)));
        edges.dedup_by(|x, y| (x.1, x.2) == (y.1, y.2));
        if edges.is_empty() {
            break;
        }
        let mut joined = SignedForest::new(z);
        joined.join_all(&mut edges);
        for i in 0..z {
            let (root, flip) = joined.find(group[i]);
            if flip {
                normals[i] = -normals[i];
                flipped[i] = !flipped[i];
            }
            group[i] = root;
        }
    }
    let mut outward = vec![0.0; z];
    for i in 0..z {
        outward[group[i]] += normals[i].dot(points[i] - com);
    }
    for i in 0..z {
        if outward[group[i]] < 0.0 {
            normals[i] = -normals[i];
        }
    }
}

/// A union-find whose members each know whether their sign differs from their root's.
pub(super) struct SignedForest {
    pub(super) parent: Vec<usize>,
    /// Whether a member's sign differs from its parent's.
    pub(super) differs: Vec<bool>,
}

impl SignedForest {
    pub(super) fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            differs: vec![false; n],
        }
    }

    /// The root of `i`'s tree and whether `i`'s sign differs from it (paths compressed).
    pub(super) fn find(&mut self, i: usize) -> (usize, bool) {
        let mut path = Vec::new();
        let mut at = i;
        while self.parent[at] != at {
            path.push(at);
            at = self.parent[at];
        }
        let root = at;
        let mut flip = false;
        for &k in path.iter().rev() {
            flip ^= self.differs[k];
            self.differs[k] = flip;
            self.parent[k] = root;
        }
        (root, i != root && self.differs[i])
    }

    /// Joins along `edges` (weight, a, b, whether a's and b's signs differ), the heaviest
    /// first; an edge within one tree is dropped.
    pub(super) fn join_all(&mut self, edges: &mut [(f64, usize, usize, bool)]) {
        edges.sort_by(|x, y| y.0.total_cmp(&x.0));
        for &(_, a, b, differ) in edges.iter() {
            let (ra, fa) = self.find(a);
            let (rb, fb) = self.find(b);
            if ra != rb {
                self.parent[rb] = ra;
                self.differs[rb] = fa ^ fb ^ differ;
            }
        }
    }
}

/// Whether `points` near `center` lie on parallel sheets, two or more (both faces of a thin
/// wall, two parts across a narrow gap, a plate's far face beyond), and if so their common
/// normal and the sheets' offsets along it from `center`. From `normal`, three rounds of:
/// split the offsets into sheets ([`levels`]) or else in two, refit the normal to the points
/// each taken from its sheet's mean, as if the sheets were one (a plane fit through two
/// sheets tilts by up to 25° where their points lie apart along them). The sheets must hold
/// [`SHEET_SHARE`] of the points (a rim between them may hold the rest).
pub(super) fn two_sheets(
    center: Vec3,
    points: &[Vec3],
    normal: Vec3,
    floor: f64,
) -> Option<Sheets> {
    if points.len() < 2 * SHEET_POINTS {
        return None;
    }
    let reach = points
        .iter()
        .map(|&q| (q - center).length())
        .fold(0.0, f64::max);
    let offsets = |n: Vec3| -> (Vec<usize>, Vec<f64>) {
        let d: Vec<f64> = points.iter().map(|&q| (q - center).dot(n)).collect();
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| d[a].total_cmp(&d[b]));
        let sorted = order.iter().map(|&k| d[k]).collect();
        (order, sorted)
    };
    let mut n = normal;
    for round in 0..3 {
        let (order, d) = offsets(n);
        let mut parts = levels(&d, floor, reach);
        if parts.len() < 2 {
            let k = two_means_least(&d, SHEET_POINTS)?;
            // No hint of two sheets along the first normal (parts less than twice their
            // spread apart): one sheet, without the refits (most points of most clouds).
            let (lo, hi) = d.split_at(k);
            let spread = robust_spread(lo).max(robust_spread(hi)).max(floor);
            if round == 0 && hi[hi.len() / 2] - lo[lo.len() / 2] < 2.0 * spread {
                return None;
            }
            parts = vec![0..k, k..d.len()];
        }
        let mut cov = nalgebra::Matrix3::<f64>::zeros();
        for part in parts {
            let ids = &order[part];
            let m = ids.iter().map(|&j| points[j]).sum::<Vec3>() / ids.len() as f64;
            for &j in ids {
                let e = points[j] - m;
                let v = nalgebra::Vector3::new(e.x, e.y, e.z);
                cov += v * v.transpose();
            }
        }
        let eig = nalgebra::SymmetricEigen::new(cov);
        let c = eig.eigenvectors.column(eig.eigenvalues.imin());
        let refit = Vec3::new(c[0], c[1], c[2]).normalize_or_zero();
        if refit == Vec3::ZERO {
            return None;
        }
        n = if refit.dot(n) < 0.0 { -refit } else { refit };
    }
    let (_, d) = offsets(n);
    let parts = levels(&d, floor, reach);
    if parts.len() < 2 {
        return None;
    }
    let all: Vec<f64> = parts.iter().map(|r| d[(r.start + r.end) / 2]).collect();
    // The point's own sheet and up to two on either side.
    let own = (0..all.len())
        .min_by(|&a, &b| all[a].abs().total_cmp(&all[b].abs()))
        .unwrap_or(0);
    // The own sheet must be one: two smeared together (a normal still tilted) spread wider.
    if robust_spread(&d[parts[own].clone()]) > SHEET_SMEAR * reach {
        return None;
    }
    let lo = own.saturating_sub(2);
    let hi = (own + 3).min(all.len());
    let mut sheets = Sheets {
        normal: n,
        offsets: [f64::NAN; 5],
        count: hi - lo,
        own: own - lo,
    };
    sheets.offsets[..hi - lo].copy_from_slice(&all[lo..hi]);
    let beside = d.iter().filter(|&&x| sheets.level(x).is_some()).count();
    (beside as f64 >= SHEET_SHARE * d.len() as f64).then_some(sheets)
}

/// Sorted offsets split into sheets: split in two (least squares) while the two parts lie
/// more than [`LAYER_RATIO`] times their larger spread apart (σ, robustly: 1.4826 × the
/// median absolute deviation, so that a rim's few points between them do not widen it; at
/// least `floor`, as a noise-free plane has none) and their medians more than
/// [`SHEET_LEAST`] of `reach`, each with [`SHEET_POINTS`] or more. The index ranges of the
/// sheets, in order.
pub(super) fn levels(d: &[f64], floor: f64, reach: f64) -> Vec<std::ops::Range<usize>> {
    fn split(d: &[f64], at: usize, floor: f64, reach: f64, out: &mut Vec<std::ops::Range<usize>>) {
        let whole = at..at + d.len();
        let Some(k) = two_means_least(d, SHEET_POINTS) else {
            out.push(whole);
            return;
        };
        let (lo, hi) = d.split_at(k);
        let gap = hi[hi.len() / 2] - lo[lo.len() / 2];
        let spread = robust_spread(lo).max(robust_spread(hi));
        if gap > LAYER_RATIO * spread.max(floor) && gap > SHEET_LEAST * reach {
            split(lo, at, floor, reach, out);
            split(hi, at + k, floor, reach, out);
        } else {
            out.push(whole);
        }
    }
    let mut out = Vec::new();
    split(d, 0, floor, reach, &mut out);
    out
}

/// The spread of sorted values, robustly: 1.4826 × their median absolute deviation (σ of a
/// normal law).
pub(super) fn robust_spread(sorted: &[f64]) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let median = sorted[sorted.len() / 2];
    let mut dev: Vec<f64> = sorted.iter().map(|x| (x - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    1.4826 * dev[dev.len() / 2]
}

/// Parallel sheets found by [`two_sheets`]: the center's own and up to two on either side,
/// as offsets along `normal` from the center given (a point, or a voxel block's mean).
#[derive(Debug, Clone, Copy)]
pub(super) struct Sheets {
    pub(super) normal: Vec3,
    /// The sheets' median offsets, in order; the first `count` are set.
    pub(super) offsets: [f64; 5],
    pub(super) count: usize,
    /// Which of them is the point's own.
    pub(super) own: usize,
}

impl Sheets {
    /// The sheet an offset lies on: within a quarter of the distance to the next sheet of
    /// its nearest sheet's median; `None` between sheets.
    pub(super) fn level(&self, d: f64) -> Option<usize> {
        let o = &self.offsets[..self.count];
        let l = (0..o.len()).min_by(|&a, &b| (d - o[a]).abs().total_cmp(&(d - o[b]).abs()))?;
        let next = [l.checked_sub(1), (l + 1 < o.len()).then_some(l + 1)]
            .into_iter()
            .flatten()
            .map(|m| (o[m] - o[l]).abs())
            .fold(f64::INFINITY, f64::min);
        ((d - o[l]).abs() <= 0.25 * next).then_some(l)
    }

    /// Where a neighbour at offset `d` lies, seen from the point: on its sheet
    /// (`Some(false)`), on the next sheet on either side (`Some(true)`), or elsewhere,
    /// between sheets or farther (`None`).
    pub(super) fn side(&self, d: f64) -> Option<bool> {
        match self.level(d)? {
            l if l == self.own => Some(false),
            l if l.abs_diff(self.own) == 1 => Some(true),
            _ => None,
        }
    }
}

/// Where sorted values split in two with the least sum of squares about the two means: the
/// index of the first value of the upper part (`None` for fewer than two values).
pub(super) fn two_means(sorted: &[f64]) -> Option<usize> {
    two_means_least(sorted, 1)
}

/// [`two_means`] with at least `least` values in each part (`None` when there are fewer
/// than twice as many).
pub(super) fn two_means_least(sorted: &[f64], least: usize) -> Option<usize> {
    let n = sorted.len();
    let least = least.max(1);
    if n < 2 * least {
        return None;
    }
    let (mut s1, mut s2) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for k in 0..n {
        s1[k + 1] = s1[k] + sorted[k];
        s2[k + 1] = s2[k] + sorted[k] * sorted[k];
    }
    let ss = |a: usize, b: usize| {
        let m = (b - a) as f64;
        (s2[b] - s2[a]) - (s1[b] - s1[a]).powi(2) / m
    };
    (least..=n - least).min_by(|&a, &b| (ss(0, a) + ss(a, n)).total_cmp(&(ss(0, b) + ss(b, n))))
}

/// Surface variation (see [`PlaneFit`]) below which a point's neighbourhood is taken for one
/// sheet without looking for more: 0.2 mm of noise on a plane sampled 1.5 mm apart stays
/// near 0.01; two sheets 1 mm apart in a neighbourhood 3 mm across are above 0.04.
pub(super) const SHEET_VARIATION: f64 = 0.02;

/// The least share of a neighbourhood's offsets on its sheets (within a quarter of the
/// distance to the next of a sheet's median) for [`two_sheets`] to see sheets: a rim between
/// them may hold the rest.
pub(super) const SHEET_SHARE: f64 = 0.75;

/// The fewest points on each sheet for [`levels`] to part them.
pub(super) const SHEET_POINTS: usize = 3;

/// The least distance between two sheets, as a share of the neighbourhood's reach, for
/// [`levels`] to part them (0.45 mm in a neighbourhood reaching 3 mm). At a tenth, a sphere of
/// 5 cm sampled 3 mm apart with 0.2 mm of noise showed two sheets here and there.
pub(super) const SHEET_LEAST: f64 = 0.15;

/// The largest spread of a point's own sheet, as a share of the neighbourhood's reach, for
/// [`two_sheets`] to see sheets: two sheets smeared into one by a normal still tilted
/// spread wider.
pub(super) const SHEET_SMEAR: f64 = 0.05;

/// |cos| of the largest turn between neighbours' normals within one patch of [`orient`]
/// (18°).
pub(super) const PATCH_TURN: f64 = 0.95;

/// Largest |sin| of the angle between a step within one patch of [`orient`] and either
/// tangent plane (8.6°).
pub(super) const PATCH_STEP: f64 = 0.15;

/// |cos| of the largest turn between two neighbours' normals that [`orient`] counts as along
/// a sheet (37°); beyond, as a fold.
pub(super) const SHEET_TURN: f64 = 0.8;

/// The least height of each of two neighbours over the other's tangent plane, per unit of
/// their distance, for [`orient`] to read a fold between them.
pub(super) const FOLD_SHARPNESS: f64 = 0.25;

/// |cos| of the largest angle between the normals of two points that [`orient`] counts as on
/// facing sheets (25°).
pub(super) const SHEET_COS: f64 = 0.906;

/// Surface variation above which a point's normal is taken from a shifted neighbourhood
/// (see `pca_normals`): at 0.5 mm noise and 16 neighbours a sphere of radius 3 cm stays
/// below it, points within a neighbourhood of a box's edge are above.
pub(super) const SHIFT_VARIATION: f64 = 0.04;
/// The least plane residual the shifted-neighbourhood test allows, as a share of R: a
/// noise-free face fits with an RMS of 0, and a point on it would fail by rounding.
pub(super) const SHIFT_RMS_FLOOR: f64 = 1e-4;

/// A least-squares plane through points.
pub(super) struct PlaneFit {
    /// Unit normal (unoriented): the eigenvector of the covariance's smallest eigenvalue.
    pub(super) normal: Vec3,
    /// The points' mean, on the plane.
    pub(super) mean: Vec3,
    /// Surface variation λ_min / (λ₁ + λ₂ + λ₃): 0 on a plane, up to 1/3.
    pub(super) variation: f64,
    /// RMS distance of the points from the plane, √(λ_min / count).
    pub(super) rms: f64,
}

pub(super) fn plane_fit(points: impl Iterator<Item = Vec3>) -> PlaneFit {
    let pts: Vec<Vec3> = points.collect();
    let mean = pts.iter().copied().sum::<Vec3>() / pts.len().max(1) as f64;
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in &pts {
        let d = *p - mean;
        let v = nalgebra::Vector3::new(d.x, d.y, d.z);
        cov += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    let smallest = eig.eigenvalues[k].max(0.0);
    let total = eig.eigenvalues.iter().map(|l| l.max(0.0)).sum::<f64>();
    PlaneFit {
        normal: Vec3::new(v[0], v[1], v[2]).normalize_or_zero(),
        mean,
        variation: if total > 0.0 { smallest / total } else { 0.0 },
        rms: (smallest / pts.len().max(1) as f64).sqrt(),
    }
}
