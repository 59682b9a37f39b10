//! Force closure and the Ferrari–Canny ε in a wrench space of any dimension D (6 for 3D
//! grasps), without a hull library.
//!
//! - **Force closure** is decided exactly by a small linear program: the origin is strictly
//!   inside the convex hull of the primitive wrenches `w_1..w_m` exactly when they span R^D
//!   and some strictly positive combination of them is zero. The LP `max t` subject to
//!   `Σ λ_j w_j = 0`, `Σ λ_j = 1`, `λ_j ≥ t` has `t > 0` exactly then; it is solved by a
//!   dense two-phase simplex with Bland's rule (m ≤ a few dozen columns, D + 1 rows).
//! - **ε** is the distance from the origin to the hull's boundary, which is the minimum over
//!   unit directions u of the support function `h(u) = max_j w_j · u`. It is minimised by
//!   sampling 2,048 fixed directions and descending on the sphere from the best 16; near each
//!   local minimum the hyperplanes through D of the D + 3 most extreme wrenches are tried as
//!   facets, and a supporting one gives an exact facet distance. The result is never below
//!   the exact ε (every value tried is a facet's distance or a support value); the tests
//!   compare it in D = 3 with the facets of parry's exact hull.
//!
//! Why not a hull library: parry's hull is 3D only; qhull's Rust bindings need libclang at
//! build time and write their error stream to a temporary file per call.

use crate::rng::SplitMix64;
use std::sync::OnceLock;

/// Pivots allowed before the simplex gives up (and reports "not force closure").
const MAX_PIVOTS: usize = 10_000;
/// Tolerance of the simplex.
const EPS: f64 = 1e-10;

/// Whether the origin is strictly inside the convex hull of `wrenches` (force closure).
pub fn force_closure<const D: usize>(wrenches: &[[f64; D]]) -> bool {
    if wrenches.len() <= D || separated(wrenches) || rank(wrenches) < D {
        return false;
    }
    max_min_weight(wrenches).is_some_and(|t| t > 1e-9)
}

/// Whether a direction is found along which every wrench has a clearly positive component
/// (more than 1e-6 of its length): then no positive combination of them is zero and the
/// origin lies outside their hull. A cheap proof tried before the linear program: the mean
/// wrench's direction, then (in 6D) the mean force's. Most sets that are not force closure
/// — contacts on one side of an object — are refused here.
fn separated<const D: usize>(wrenches: &[[f64; D]]) -> bool {
    let mut mean = [0.0; D];
    for w in wrenches {
        for (m, v) in mean.iter_mut().zip(w) {
            *m += v;
        }
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let along = |d: &[f64; D]| {
        let dn = norm(d);
        dn > 0.0
            && wrenches.iter().all(|w| {
                let dot: f64 = w.iter().zip(d).map(|(a, b)| a * b).sum();
                dot > 1e-6 * norm(w) * dn
            })
    };
    if along(&mean) {
        return true;
    }
    if D == 6 {
        mean[3..].fill(0.0);
        return along(&mean);
    }
    false
}

/// Rank of the wrenches as a D × m matrix, by Gaussian elimination with a relative tolerance.
fn rank<const D: usize>(wrenches: &[[f64; D]]) -> usize {
    let mut rows: Vec<[f64; D]> = wrenches.to_vec();
    let scale = rows
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |a, &b| a.max(b.abs()))
        .max(f64::MIN_POSITIVE);
    let mut rank = 0;
    for col in 0..D {
        let Some((p, _)) = rows
            .iter()
            .enumerate()
            .skip(rank)
            .map(|(i, r)| (i, r[col].abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, v)| v > 1e-9 * scale)
        else {
            continue;
        };
        rows.swap(rank, p);
        let pivot = rows[rank];
        for r in rows.iter_mut().skip(rank + 1) {
            let f = r[col] / pivot[col];
            for k in col..D {
                r[k] -= f * pivot[k];
            }
        }
        rank += 1;
    }
    rank
}

/// The LP `max t` s.t. `Σ λ_j w_j = 0`, `Σ λ_j = 1`, `λ_j ≥ t`, with `λ_j = t + μ_j`,
/// `μ_j ≥ 0`, `t ≥ 0`; None when infeasible (no convex combination is zero).
fn max_min_weight<const D: usize>(wrenches: &[[f64; D]]) -> Option<f64> {
    let m = wrenches.len();
    // Columns: t, μ_1..μ_m. Rows: D wrench components, then the sum.
    let cols = 1 + m;
    let rows = D + 1;
    let mut a = vec![vec![0.0; cols]; rows];
    let mut b = vec![0.0; rows];
    for d in 0..D {
        a[d][0] = wrenches.iter().map(|w| w[d]).sum();
        for (j, w) in wrenches.iter().enumerate() {
            a[d][1 + j] = w[d];
        }
    }
    a[D][0] = m as f64;
    for j in 0..m {
        a[D][1 + j] = 1.0;
    }
    b[D] = 1.0;
    let mut c = vec![0.0; cols];
    c[0] = 1.0;
    simplex_max(&a, &b, &c).map(|x| x[0])
}

/// Maximises `c · x` subject to `A x = b`, `x ≥ 0` (two phases, Bland's rule). Returns the
/// optimal x, or None when infeasible, unbounded or out of pivots.
fn simplex_max(a: &[Vec<f64>], b: &[f64], c: &[f64]) -> Option<Vec<f64>> {
    let rows = a.len();
    let n = c.len();
    // Tableau columns: the n variables, `rows` artificials, then the right-hand side.
    let width = n + rows + 1;
    let mut t = vec![vec![0.0; width]; rows];
    for i in 0..rows {
        let sign = if b[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            t[i][j] = sign * a[i][j];
        }
        t[i][n + i] = 1.0;
        t[i][width - 1] = sign * b[i];
    }
    let mut basis: Vec<usize> = (n..n + rows).collect();
    // Phase 1: minimise the sum of the artificials (maximise its negative).
    let mut phase1 = vec![0.0; n + rows];
    for v in phase1.iter_mut().skip(n) {
        *v = -1.0;
    }
    run(&mut t, &mut basis, &phase1, n + rows)?;
    let infeasibility: f64 = basis
        .iter()
        .enumerate()
        .filter(|&(_, &v)| v >= n)
        .map(|(i, _)| t[i][width - 1])
        .sum();
    if infeasibility > 1e-9 {
        return None;
    }
    // Drive any artificial left in the basis (at zero) out, where a real column can replace it.
    for i in 0..rows {
        if basis[i] >= n
            && let Some(j) = (0..n).find(|&j| t[i][j].abs() > EPS)
        {
            pivot(&mut t, &mut basis, i, j);
        }
    }
    // Phase 2 over the real columns only.
    let mut cost = vec![0.0; n + rows];
    cost[..n].copy_from_slice(c);
    run(&mut t, &mut basis, &cost, n)?;
    let mut x = vec![0.0; n];
    for (i, &v) in basis.iter().enumerate() {
        if v < n {
            x[v] = t[i][width - 1];
        }
    }
    Some(x)
}

/// Simplex iterations maximising `cost` over the first `allowed` columns. None when
/// unbounded or out of pivots.
fn run(t: &mut [Vec<f64>], basis: &mut [usize], cost: &[f64], allowed: usize) -> Option<()> {
    let width = t[0].len();
    for _ in 0..MAX_PIVOTS {
        // Reduced costs: c_j − c_B · column j.
        let entering = (0..allowed).find(|&j| {
            if basis.contains(&j) {
                return false;
            }
            let z: f64 = basis
                .iter()
                .enumerate()
                .map(|(i, &v)| cost[v] * t[i][j])
                .sum();
            cost[j] - z > EPS
        });
        let Some(j) = entering else {
            return Some(());
        };
        // Ratio test, ties by the smallest basic index (Bland).
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..t.len() {
            if t[i][j] > EPS {
                let ratio = t[i][width - 1] / t[i][j];
                let better = match leave {
                    None => true,
                    Some((l, r)) => ratio < r - EPS || (ratio <= r + EPS && basis[i] < basis[l]),
                };
                if better {
                    leave = Some((i, ratio));
                }
            }
        }
        let (i, _) = leave?;
        pivot(t, basis, i, j);
    }
    None
}

fn pivot(t: &mut [Vec<f64>], basis: &mut [usize], row: usize, col: usize) {
    let p = t[row][col];
    for v in t[row].iter_mut() {
        *v /= p;
    }
    let pivot_row = t[row].clone();
    for (i, r) in t.iter_mut().enumerate() {
        if i != row {
            let f = r[col];
            if f != 0.0 {
                for (v, pv) in r.iter_mut().zip(&pivot_row) {
                    *v -= f * pv;
                }
            }
        }
    }
    basis[row] = col;
}

/// Directions sampled on the unit sphere of R^D.
const DIRECTIONS: usize = 2048;

fn directions<const D: usize>() -> &'static [[f64; D]] {
    // One table per dimension actually used (3 in tests, 6 in planning).
    static D3: OnceLock<Vec<[f64; 3]>> = OnceLock::new();
    static D6: OnceLock<Vec<[f64; 6]>> = OnceLock::new();
    fn make<const K: usize>() -> Vec<[f64; K]> {
        let mut rng = SplitMix64::new(0x005e_ed0f_d1ec);
        (0..DIRECTIONS)
            .map(|_| {
                let mut u = [0.0; K];
                for v in &mut u {
                    *v = rng.normal();
                }
                normalize(u)
            })
            .collect()
    }
    let any: &'static dyn std::any::Any = match D {
        3 => D3.get_or_init(make::<3>),
        6 => D6.get_or_init(make::<6>),
        _ => return &[],
    };
    any.downcast_ref::<Vec<[f64; D]>>()
        .map_or(&[], |v| v.as_slice())
}

fn normalize<const D: usize>(mut u: [f64; D]) -> [f64; D] {
    let l = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    if l > 0.0 {
        for v in &mut u {
            *v /= l;
        }
    }
    u
}

fn support<const D: usize>(wrenches: &[[f64; D]], u: &[f64; D]) -> f64 {
    wrenches
        .iter()
        .map(|w| w.iter().zip(u).map(|(a, b)| a * b).sum::<f64>())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Local searches started from the best sampled directions.
const STARTS: usize = 16;

/// Most rounds of one descent.
const DESCENT_ROUNDS: usize = 400;

/// Minimises the support function from `u` (with value `h`): first along the tangent of the
/// active wrench (a subgradient step on the sphere), then by a pattern search over the axes,
/// halving the step when neither helps.
fn descend<const D: usize>(wrenches: &[[f64; D]], mut u: [f64; D], mut h: f64) -> ([f64; D], f64) {
    let dot = |a: &[f64; D], b: &[f64; D]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut step = 0.1;
    // Every round either lowers h or halves the step; the cap bounds a long zig-zag of tiny
    // improvements (the facet refinement after the descent finds the exact facet when it is
    // among the most extreme wrenches, as in the hull test).
    let mut rounds = 0;
    while step > 1e-9 && rounds < DESCENT_ROUNDS {
        rounds += 1;
        let mut improved = false;
        // The wrenches active at u (within a hair of the maximum): moving u away from their
        // mean, along the sphere, lowers all of them at once.
        let mut g = [0.0; D];
        for w in wrenches {
            if dot(w, &u) >= h - 1e-12 {
                for k in 0..D {
                    g[k] += w[k];
                }
            }
        }
        let along = dot(&g, &u);
        for k in 0..D {
            g[k] -= along * u[k];
        }
        let gl = dot(&g, &g).sqrt();
        if gl > 0.0 {
            let mut v = u;
            for k in 0..D {
                v[k] -= step * g[k] / gl;
            }
            improved = take(wrenches, &mut u, &mut h, v);
        }
        if !improved {
            for axis in 0..D {
                for sign in [1.0, -1.0] {
                    let mut v = u;
                    v[axis] += sign * step;
                    improved |= take(wrenches, &mut u, &mut h, v);
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    (u, h)
}

/// Moves `(u, h)` to the normalised `v` when that lowers the support function.
fn take<const D: usize>(wrenches: &[[f64; D]], u: &mut [f64; D], h: &mut f64, v: [f64; D]) -> bool {
    let v = normalize(v);
    let hv = support(wrenches, &v);
    if hv < *h {
        (*u, *h) = (v, hv);
        true
    } else {
        false
    }
}

/// Wrenches beyond D whose hyperplanes are tried around a direction.
const FACET_EXTRA: usize = 3;

/// The exact distance to the nearest facet of the hull among those spanned by D of the
/// D + [`FACET_EXTRA`] wrenches with the largest projection on `u` (near the minimum of the
/// support function these are the vertices of the nearest facet); infinity when none of
/// their hyperplanes supports the hull.
fn nearby_facets<const D: usize>(wrenches: &[[f64; D]], u: &[f64; D]) -> f64 {
    let dot = |a: &[f64; D], b: &[f64; D]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut top: Vec<usize> = (0..wrenches.len()).collect();
    top.sort_by(|&a, &b| dot(&wrenches[b], u).total_cmp(&dot(&wrenches[a], u)));
    top.truncate(D + FACET_EXTRA);
    if top.len() < D {
        return f64::INFINITY;
    }
    let mut best = f64::INFINITY;
    let mut pick: Vec<usize> = (0..D).collect();
    loop {
        // The hyperplane a · x = 1 through the picked wrenches (the origin is inside, so it
        // does not pass through it); it is a facet's when no wrench is beyond it.
        let rows: Vec<[f64; D]> = pick.iter().map(|&p| wrenches[top[p]]).collect();
        if let Some(a) = solve_ones(&rows) {
            let supports = wrenches.iter().all(|w| dot(&a, w) <= 1.0 + 1e-9);
            let norm = dot(&a, &a).sqrt();
            if supports && norm > 0.0 {
                best = best.min(1.0 / norm);
            }
        }
        // Next combination of D out of top.len().
        let n = top.len();
        let Some(i) = (0..D).rev().find(|&i| pick[i] < n - D + i) else {
            break;
        };
        pick[i] += 1;
        for k in i + 1..D {
            pick[k] = pick[k - 1] + 1;
        }
    }
    best
}

/// Solves `rows · a = 1` (D equations) by Gaussian elimination with partial pivoting; None
/// when the rows are (nearly) dependent.
fn solve_ones<const D: usize>(rows: &[[f64; D]]) -> Option<[f64; D]> {
    let mut m: Vec<[f64; D]> = rows.to_vec();
    let mut rhs = vec![1.0; D];
    let scale = m
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |a, &b| a.max(b.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..D {
        let p = (col..D).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[p][col].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(col, p);
        rhs.swap(col, p);
        let pivot = m[col];
        for r in col + 1..D {
            let f = m[r][col] / pivot[col];
            for (v, pv) in m[r][col..].iter_mut().zip(&pivot[col..]) {
                *v -= f * pv;
            }
            rhs[r] -= f * rhs[col];
        }
    }
    let mut a = [0.0; D];
    for r in (0..D).rev() {
        let s: f64 = (r + 1..D).map(|k| m[r][k] * a[k]).sum();
        a[r] = (rhs[r] - s) / m[r][r];
    }
    Some(a)
}

/// Ferrari–Canny ε of `wrenches` (L1: the hull of the primitive wrenches): the distance from
/// the origin to the hull's boundary, 0 when the origin is not strictly inside. Only D = 3
/// and D = 6 are supported (other dimensions give 0).
pub fn epsilon<const D: usize>(wrenches: &[[f64; D]]) -> f64 {
    if !force_closure(wrenches) {
        return 0.0;
    }
    let dirs = directions::<D>();
    if dirs.is_empty() {
        return 0.0;
    }
    let mut scored: Vec<(f64, usize)> = dirs
        .iter()
        .enumerate()
        .map(|(k, u)| (support(wrenches, u), k))
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    for &(h0, k) in scored.iter().take(STARTS) {
        let (u, h) = descend(wrenches, dirs[k], h0);
        best = best.min(h).min(nearby_facets(wrenches, &u));
    }
    best.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ferrari_canny_l1;

    fn random_cloud(rng: &mut SplitMix64, m: usize, shift: [f64; 3]) -> Vec<[f64; 3]> {
        (0..m)
            .map(|_| {
                [
                    rng.normal() + shift[0],
                    0.5 * rng.normal() + shift[1],
                    2.0 * rng.normal() + shift[2],
                ]
            })
            .collect()
    }

    #[test]
    fn force_closure_and_epsilon_agree_with_an_exact_3d_hull() {
        let mut rng = SplitMix64::new(7);
        let (mut inside, mut outside) = (0, 0);
        let mut excesses = Vec::new();
        for trial in 0..200 {
            let m = 5 + trial % 20;
            let shift = [0.6 * rng.normal(), 0.3 * rng.normal(), 0.6 * rng.normal()];
            let w = random_cloud(&mut rng, m, shift);
            let exact = ferrari_canny_l1(&w);
            let fc = force_closure(&w);
            // ε = 0 exactly when the origin is not strictly inside (allowing for a hull whose
            // facet passes within rounding of the origin).
            assert_eq!(fc, exact > 1e-9, "trial {trial}: exact ε {exact}");
            let eps = epsilon(&w);
            if fc {
                inside += 1;
                let excess = eps / exact - 1.0;
                assert!(
                    excess >= -1e-9,
                    "trial {trial}: ε {eps} below exact {exact}"
                );
                excesses.push(excess);
            } else {
                outside += 1;
                assert_eq!(eps, 0.0);
            }
        }
        assert!(
            inside > 30 && outside > 30,
            "{inside} inside, {outside} outside"
        );
        // ε is an upper bound: exact (to 1e-6) on most sets, a few per cent above on some.
        excesses.sort_by(f64::total_cmp);
        let exact_share =
            excesses.iter().filter(|&&e| e < 1e-6).count() as f64 / excesses.len() as f64;
        let worst = excesses.last().copied().unwrap_or(0.0);
        eprintln!(
            "ε exact on {:.0} % of {} sets, worst excess {worst:.3}",
            100.0 * exact_share,
            excesses.len()
        );
        assert!(
            exact_share >= 0.9,
            "ε exact on only {exact_share:.2} of the sets"
        );
        assert!(worst < 0.15, "worst excess {worst}");
    }

    #[test]
    fn wrenches_that_do_not_span_the_space_are_not_force_closure() {
        // A planar set around the origin in R^3: the origin is on the hull's boundary.
        let w = [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
        ];
        assert!(!force_closure(&w));
        let mut w6 = vec![[0.0; 6]; 12];
        for (k, row) in w6.iter_mut().enumerate() {
            row[k % 6] = if k < 6 { 1.0 } else { -1.0 };
        }
        assert!(force_closure(&w6));
        assert!((epsilon(&w6) - 1.0 / 6f64.sqrt()).abs() < 1e-6);
        w6.pop();
        assert!(!force_closure(&w6));
    }

    #[test]
    fn a_set_the_quick_test_separates_is_never_force_closure_by_the_linear_program() {
        // Random 6D wrench sets shifted away from the origin by various amounts, as the
        // wrenches of contacts on one side of an object are: wherever `separated` refuses a
        // set, the linear program alone also finds no strictly positive zero combination.
        let mut rng = SplitMix64::new(3);
        let (mut separated_sets, mut closed) = (0, 0);
        for trial in 0..600 {
            let m = 8 + trial % 24;
            let shift: Vec<f64> = (0..6).map(|_| rng.normal() * (trial % 4) as f64).collect();
            let w: Vec<[f64; 6]> = (0..m)
                .map(|_| std::array::from_fn(|d| rng.normal() + shift[d]))
                .collect();
            let by_lp = rank(&w) == 6 && max_min_weight(&w).is_some_and(|t| t > 1e-9);
            if separated(&w) {
                separated_sets += 1;
                assert!(!by_lp, "trial {trial}: separated, yet force closure");
            }
            assert_eq!(force_closure(&w), by_lp, "trial {trial}");
            closed += usize::from(by_lp);
        }
        assert!(
            separated_sets > 100 && closed > 50,
            "{separated_sets} separated, {closed} force closure"
        );
    }
}
