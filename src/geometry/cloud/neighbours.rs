//! Neighbour queries on a cloud: radius searches, the cell grids of the hand's body tests,
//! the neighbourhood table.

use super::CloudSurface;
use crate::geometry::Vec3;
use kiddo::SquaredEuclidean;
use std::num::NonZeroUsize;

/// The points of a cloud grouped by the cells of a grid [`CELLS_PER_RADIUS`] cells to its
/// radius, each cell with a ball holding its points: a test over a region (the hand's body
/// for one grasp) first asks which balls may meet it, then tests only their points.
#[derive(Debug, Clone)]
pub struct Cells {
    /// Each cell's ball: its center and radius.
    pub balls: Vec<(Vec3, f64)>,
    /// Cell c's points are `items[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<usize>,
    items: Vec<u32>,
    /// The points.
    points: Vec<Vec3>,
    /// For each point, the surface point whose normal it takes (`None`: the points are the
    /// surface's own, in order).
    surface: Option<Vec<u32>>,
}

/// Cells of [`Cells`] per cloud radius.
pub const CELLS_PER_RADIUS: f64 = 5.0;

impl Cells {
    pub(super) fn new(points: Vec<Vec3>, surface: Option<Vec<u32>>, radius: f64) -> Self {
        let edge = (radius / CELLS_PER_RADIUS).max(1e-6);
        let key = |p: Vec3| (p / edge).floor().as_i64vec3().to_array();
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        order.sort_by_cached_key(|&k| key(points[k as usize]));
        let (mut balls, mut offsets) = (Vec::new(), vec![0]);
        let mut start = 0;
        while start < order.len() {
            let cell = key(points[order[start] as usize]);
            let end = start
                + order[start..]
                    .iter()
                    .take_while(|&&k| key(points[k as usize]) == cell)
                    .count();
            let center = (Vec3::new(cell[0] as f64, cell[1] as f64, cell[2] as f64)
                + Vec3::splat(0.5))
                * edge;
            let reach = order[start..end]
                .iter()
                .map(|&k| (points[k as usize] - center).length())
                .fold(0.0, f64::max);
            // A hair wider than its points, so that a test of the ball errs only outwards.
            balls.push((center, reach * (1.0 + 1e-9) + 1e-12));
            offsets.push(end);
            start = end;
        }
        Self {
            balls,
            offsets,
            items: order,
            points,
            surface,
        }
    }

    /// The points of cell `c`: each with the surface point whose normal it takes.
    pub fn points(&self, c: usize) -> impl Iterator<Item = (Vec3, usize)> + '_ {
        self.items[self.offsets[c]..self.offsets[c + 1]]
            .iter()
            .map(|&k| {
                let k = k as usize;
                (
                    self.points[k],
                    self.surface.as_ref().map_or(k, |s| s[k] as usize),
                )
            })
    }
}

/// Most points a surface tables the neighbours of (see [`CloudSurface::near_point`]).
pub const NEAR_TABLE_POINTS: usize = 20_000;

/// The points within `radius` of each point, in one flat table.
#[derive(Debug, Clone)]
pub(super) struct Neighbourhoods {
    pub(super) radius: f64,
    /// Point i's neighbours are `items[offsets[i]..offsets[i + 1]]`.
    pub(super) offsets: Vec<usize>,
    pub(super) items: Vec<u32>,
}

impl CloudSurface {
    /// Indices of the points within `radius` of `p` (unsorted).
    pub fn within(&self, p: Vec3, radius: f64) -> Vec<usize> {
        self.tree
            .query(&[p.x, p.y, p.z])
            .within::<SquaredEuclidean<f64>>(radius * radius)
            .unsorted()
            .execute()
            .into_iter()
            .map(|r| r.item as usize)
            .collect()
    }

    /// Every point within `radius` of `p`, and perhaps others (the caller tests what it
    /// needs). A ball holding the whole cloud is a plain scan of the points, with no query and
    /// no allocation. An iterator, so that the caller's loop body is inlined (a closure called
    /// from two loops was not: it reloaded its captures on every point).
    pub fn points_within(&self, p: Vec3, radius: f64) -> PointsWithin {
        if (p - self.center_of_mass).length() + self.radius <= radius {
            PointsWithin::All(0..self.points.len())
        } else {
            PointsWithin::Some(self.within(p, radius).into_iter())
        }
    }

    /// The surface's points by cell of a coarse grid, built on the first call.
    pub fn cells(&self) -> &Cells {
        self.cells
            .get_or_init(|| Cells::new(self.points.clone(), None, self.radius))
    }

    /// [`CloudSurface::cells`] of the points a hand's body is finally tested against: the
    /// caller's before thinning (each moved onto the tangent plane of the surface point it
    /// went into) and the mirrored hidden side's, each with the surface point whose normal it
    /// takes. The same as `cells` when the cloud was not thinned on a voxel grid.
    pub fn body_cells(&self) -> &Cells {
        let Some((unthinned, surface)) = &self.unthinned else {
            return self.cells();
        };
        self.body_cells.get_or_init(|| {
            // Each on its surface point's tangent plane: where a voxel's points reach along
            // the surface, without their noise across it (which the means had averaged out,
            // and which would otherwise stand behind a pad's contact).
            let mut points: Vec<Vec3> = unthinned
                .iter()
                .zip(surface)
                .map(|(&p, &k)| {
                    let (m, n) = (self.points[k as usize], self.normals[0][k as usize]);
                    p - n * (p - m).dot(n)
                })
                .collect();
            let mut surface = surface.clone();
            points.extend_from_slice(&self.points[self.observed..]);
            surface.extend(self.observed as u32..self.points.len() as u32);
            Cells::new(points, Some(surface), self.radius)
        })
    }

    /// Indices of the points within `radius` of surface point `i` (itself included), unsorted.
    /// A hand asks the same radius around every contact of every candidate set, so the first
    /// radius asked of a surface is answered from a table of all points built on that call
    /// (sequentially: the call may come from inside step 2's parallel loop, and a nested
    /// parallel build there could re-enter the lock), when the table stays small: a radius
    /// of at most a quarter of R on at most [`NEAR_TABLE_POINTS`] points. Any other radius
    /// is a fresh query.
    pub fn near_point(&self, i: usize, radius: f64) -> std::borrow::Cow<'_, [u32]> {
        let table = self.near.get_or_init(|| {
            if self.points.len() > NEAR_TABLE_POINTS || radius > 0.25 * self.radius {
                return None;
            }
            let mut offsets = Vec::with_capacity(self.points.len() + 1);
            let mut items = Vec::new();
            offsets.push(0);
            for &p in &self.points {
                items.extend(self.within(p, radius).into_iter().map(|k| k as u32));
                offsets.push(items.len());
            }
            Some(Neighbourhoods {
                radius,
                offsets,
                items,
            })
        });
        match table {
            Some(t) if t.radius == radius => {
                std::borrow::Cow::Borrowed(&t.items[t.offsets[i]..t.offsets[i + 1]])
            }
            _ => std::borrow::Cow::Owned(
                self.within(self.points[i], radius)
                    .into_iter()
                    .map(|k| k as u32)
                    .collect(),
            ),
        }
    }

    /// Indices of the `k` points nearest to `p`.
    /// Distance from `q` to the nearest point (+∞ without points).
    pub(super) fn nearest_distance(&self, q: Vec3) -> f64 {
        self.nearest(q, 1)
            .first()
            .map_or(f64::INFINITY, |&j| (self.points[j] - q).length())
    }

    pub(super) fn nearest(&self, p: Vec3, k: usize) -> Vec<usize> {
        let k = NonZeroUsize::new(k.min(self.points.len()).max(1)).unwrap_or(NonZeroUsize::MIN);
        self.tree
            .query(&[p.x, p.y, p.z])
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|r| r.item as usize)
            .collect()
    }
}

/// The indices [`CloudSurface::points_within`] gives.
#[derive(Debug)]
pub enum PointsWithin {
    /// Every point.
    All(std::ops::Range<usize>),
    /// Those a radius query found.
    Some(std::vec::IntoIter<usize>),
}

impl Iterator for PointsWithin {
    type Item = usize;

    #[inline]
    fn next(&mut self) -> Option<usize> {
        match self {
            Self::All(r) => r.next(),
            Self::Some(v) => v.next(),
        }
    }
}
