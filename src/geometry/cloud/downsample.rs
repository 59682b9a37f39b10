//! Voxel downsampling: the voxel size for a point budget, layered voxels that keep both
//! sheets of a thin wall, grouping points per voxel.

use super::normals::{
    PlaneFit, SHIFT_RMS_FLOOR, SHIFT_VARIATION, plane_fit, two_means, two_sheets,
};
use crate::geometry::Vec3;
use crate::geometry::surface::Sampling;

/// Under [`Sampling::Auto`], a cloud keeps at most this many times `max` points.
pub(super) const AUTO_CLOUD_FACTOR: usize = 4;

/// How far apart along the normal, as a share of the voxel, a voxel's points must lie for
/// thinning to look for sheets among them (and at least [`LAYER_RATIO`] times the noise).
pub(super) const VOXEL_PART: f64 = 0.3;

/// How many times wider than the spread on either side a gap between two sheets must be
/// (see [`levels`]).
pub(super) const LAYER_RATIO: f64 = 5.0;

/// Voxel keys for thinning, a voxel's points on two sheets (both faces of a wall thinner than
/// the voxel, two parts across a narrow gap) told apart by their sheet: the points of the
/// voxel and its six face neighbours lie on two sheets or more (see [`two_sheets`]). Averaged
/// together they would make one point in the wall's middle, with no side of its own.
pub(super) fn layered_voxel_keys(points: &[Vec3], lo: Vec3, v: f64) -> Vec<([i64; 3], u8)> {
    use rayon::prelude::*;
    use std::collections::HashMap;
    let voxels: Vec<[i64; 3]> = points.iter().map(|&p| voxel_key(p - lo, v)).collect();
    let mut members: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, key) in voxels.iter().enumerate() {
        members.entry(*key).or_default().push(i as u32);
    }
    let floor = SHIFT_RMS_FLOOR * v;
    // Each voxel of two points or more with the plane through it and its six face
    // neighbours.
    let blocks: Vec<(&Vec<u32>, Vec<Vec3>, PlaneFit)> = members
        .par_iter()
        .filter(|(_, own)| own.len() >= 2)
        .map(|(key, own)| {
            let mut block: Vec<Vec3> = Vec::new();
            for (axis, step) in [(0, 0), (0, -1), (0, 1), (1, -1), (1, 1), (2, -1), (2, 1)] {
                let mut k = *key;
                k[axis] = k[axis].wrapping_add(step);
                if let Some(m) = members.get(&k) {
                    block.extend(m.iter().map(|&i| points[i as usize]));
                }
            }
            let fit = plane_fit(block.iter().copied());
            (own, block, fit)
        })
        .collect();
    // The sensor's noise: the median residual of the blocks that lie flat on one sheet.
    let mut flat: Vec<f64> = blocks
        .iter()
        .filter(|(_, _, f)| f.variation <= SHIFT_VARIATION)
        .map(|(_, _, f)| f.rms)
        .collect();
    flat.sort_by(f64::total_cmp);
    let noise = flat.get(flat.len() / 2).copied().unwrap_or(0.0);
    let apart = (VOXEL_PART * v).max(LAYER_RATIO * noise);
    let layers: Vec<(u32, u8)> = blocks
        .par_iter()
        .flat_map_iter(|(own, block, fit)| {
            let offset = |i: u32, n: Vec3| (points[i as usize] - fit.mean).dot(n);
            let d: Vec<f64> = own.iter().map(|&i| offset(i, fit.normal)).collect();
            let (lo, hi) = d
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
            // The voxel's points close along the block's normal, or the block flat: one
            // sheet, averaged.
            if hi - lo <= apart || fit.variation <= SHIFT_VARIATION {
                return Vec::new();
            }
            match two_sheets(fit.mean, block, fit.normal, floor) {
                // Between sheets: a rim's point, kept apart from both.
                Some(sh) => own
                    .iter()
                    .map(|&i| {
                        (
                            i,
                            sh.level(offset(i, sh.normal)).map_or(u8::MAX, |l| l as u8),
                        )
                    })
                    .collect(),
                // Beside an edge the block holds more than the sheets (a 1 mm wall's side):
                // the voxel's own points still part when they lie farther apart along the
                // block's normal than noise would put them.
                None => {
                    let mut sorted = d.clone();
                    sorted.sort_by(f64::total_cmp);
                    let Some(k) = two_means(&sorted) else {
                        return Vec::new();
                    };
                    let cut = 0.5 * (sorted[k - 1] + sorted[k]);
                    if sorted[k] - sorted[k - 1] <= apart {
                        return Vec::new();
                    }
                    own.iter()
                        .zip(&d)
                        .map(|(&i, &x)| (i, u8::from(x > cut)))
                        .collect()
                }
            }
        })
        .collect();
    let mut keys: Vec<([i64; 3], u8)> = voxels.into_iter().map(|k| (k, 0)).collect();
    for (i, layer) in layers {
        keys[i as usize].1 = layer;
    }
    keys
}

/// The finest voxel size (to within 1 %) whose grid leaves at most `cap` occupied voxels:
/// bracketed by 1.5× steps from an estimate, then bisected on a log scale.
pub(super) fn voxel_for(points: &[Vec3], cap: usize) -> f64 {
    let (lo, hi) = bounds(points);
    let extent = (hi - lo).max_element().max(1e-9);
    // A closed surface of extent e at voxel v occupies about 6 (e / v)² voxels.
    let v = extent * (6.0 / cap.max(1) as f64).sqrt();
    let fits = |v: f64| occupied(points, lo, extent, v) <= cap;
    let (mut fine, mut coarse) = if fits(v) { (v / 1.5, v) } else { (v, v * 1.5) };
    while fits(fine) && fine > extent * 1e-6 {
        coarse = fine;
        fine /= 1.5;
    }
    while !fits(coarse) {
        fine = coarse;
        coarse *= 1.5;
    }
    for _ in 0..6 {
        let mid = (fine * coarse).sqrt();
        if fits(mid) {
            coarse = mid;
        } else {
            fine = mid;
        }
    }
    coarse
}

/// The low and high corners of the points' bounding box. Voxels are counted from the low
/// corner, so that thinning does not depend on where the cloud is.
pub(super) fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// A point's exact coordinates as a sortable key (−0 and +0 alike).
/// How many of the points differ (bit for bit, −0 and 0 alike).
pub(super) fn distinct_count(points: impl Iterator<Item = [f64; 3]>) -> usize {
    let mut keys: Vec<[u64; 3]> = points.map(exact_key).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

pub(super) fn exact_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|v| (v + 0.0).to_bits())
}

pub(super) fn voxel_key(p: Vec3, v: f64) -> [i64; 3] {
    [
        (p.x / v).floor() as i64,
        (p.y / v).floor() as i64,
        (p.z / v).floor() as i64,
    ]
}

/// Occupied voxels of size `v`. Called a dozen times per thinning: the three cell indices,
/// counted from the cloud's low corner, are packed in one `u64` (21 bits each) when they fit,
/// which sorts several times faster than the triples.
pub(super) fn occupied(points: &[Vec3], lo: Vec3, extent: f64, v: f64) -> usize {
    const BITS: u32 = 21;
    if extent / v < f64::from(1u32 << BITS) - 2.0 {
        let cell = |x: f64, l: f64| ((x - l) / v).floor().max(0.0) as u64;
        let mut keys: Vec<u64> = points
            .iter()
            .map(|p| (cell(p.x, lo.x) << (2 * BITS)) | (cell(p.y, lo.y) << BITS) | cell(p.z, lo.z))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        return keys.len();
    }
    let mut keys: Vec<[i64; 3]> = points.iter().map(|p| voxel_key(*p - lo, v)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

pub(super) type Downsampled = (Vec<Vec3>, Option<Vec<Vec3>>, Vec<usize>, Vec<usize>);

/// One point per group of points with the same key (a voxel, a voxel's sheet, or the exact
/// coordinates): the mean of its points (and of their normals), with maps to and from the
/// caller's points.
pub(super) fn group<K: Ord + Copy>(
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    keys: &[K],
) -> Downsampled {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by_key(|&i| keys[i]);
    let mut out = Vec::new();
    let mut out_normals = normals.map(|_| Vec::new());
    let mut source = Vec::new();
    let mut of_source = vec![0; points.len()];
    for group in order.chunk_by(|&a, &b| keys[a] == keys[b]) {
        let mean = group.iter().map(|&i| points[i]).sum::<Vec3>() / group.len() as f64;
        let nearest = group
            .iter()
            .copied()
            .min_by(|&a, &b| {
                (points[a] - mean)
                    .length_squared()
                    .total_cmp(&(points[b] - mean).length_squared())
            })
            .unwrap_or(group[0]);
        for &i in group {
            of_source[i] = out.len();
        }
        if let (Some(on), Some(ns)) = (out_normals.as_mut(), normals) {
            let n = group
                .iter()
                .map(|&i| ns[i])
                .sum::<Vec3>()
                .normalize_or_zero();
            on.push(if n == Vec3::ZERO { ns[nearest] } else { n });
        }
        out.push(mean);
        source.push(nearest);
    }
    (out, out_normals, source, of_source)
}

/// The points a cloud keeps of `input` (and its `given_normals`) under `sampling`: the voxel
/// size used (`None`: not thinned) and the [`Downsampled`] cloud. `layered`: voxels keep both
/// sheets of a thin wall ([`layered_voxel_keys`]); `distinct`: the distinct points of `input`.
pub(super) fn downsample(
    input: &[Vec3],
    given_normals: Option<Vec<Vec3>>,
    sampling: &Sampling,
    layered: bool,
    distinct: usize,
) -> (Option<f64>, Downsampled) {
    let voxel = match *sampling {
        Sampling::Spacing(s) => Some(s),
        Sampling::Count(n) => (input.len() > n).then(|| voxel_for(input, n)),
        Sampling::Auto { max, .. } => {
            let cap = max.saturating_mul(AUTO_CLOUD_FACTOR);
            (input.len() > cap).then(|| voxel_for(input, cap))
        }
    };
    let out = match voxel {
        Some(v) => {
            let lo = bounds(input).0;
            if layered {
                let keys = layered_voxel_keys(input, lo, v);
                group(input, given_normals.as_deref(), &keys)
            } else {
                let keys: Vec<[i64; 3]> = input.iter().map(|&p| voxel_key(p - lo, v)).collect();
                group(input, given_normals.as_deref(), &keys)
            }
        }
        // Exact duplicates become one point (PCA cannot tell a direction from copies).
        None if distinct < input.len() => {
            let keys: Vec<[u64; 3]> = input.iter().map(|p| exact_key(p.to_array())).collect();
            group(input, given_normals.as_deref(), &keys)
        }
        None => (
            input.to_vec(),
            given_normals,
            (0..input.len()).collect(),
            (0..input.len()).collect(),
        ),
    };
    (voxel, out)
}
