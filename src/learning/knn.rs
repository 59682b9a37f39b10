//! A k-nearest-neighbour store over standardised feature vectors.
//!
//! Brute force: for the few hundred to few thousand 10–20-D vectors a model stores, a linear
//! scan beats a k-d tree.

use super::dataset::LearningError;
use serde::{Deserialize, Serialize};

/// Feature vectors standardised with their own mean and deviation, each with the caller's id.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "KnnStoreData", into = "KnnStoreData")]
pub struct KnnStore {
    dim: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    /// Standardised vectors, row-major.
    data: Vec<f64>,
    ids: Vec<i64>,
    /// The same values column-major (built on first use), so that a query read one component
    /// at a time sweeps contiguous memory.
    columns: std::sync::OnceLock<Vec<f64>>,
}

/// The serialised form of a [`KnnStore`], checked when read back.
#[derive(Serialize, Deserialize)]
struct KnnStoreData {
    dim: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    data: Vec<f64>,
    ids: Vec<i64>,
}

impl From<KnnStore> for KnnStoreData {
    fn from(k: KnnStore) -> Self {
        Self {
            dim: k.dim,
            mean: k.mean,
            std: k.std,
            data: k.data,
            ids: k.ids,
        }
    }
}

impl TryFrom<KnnStoreData> for KnnStore {
    type Error = LearningError;

    fn try_from(d: KnnStoreData) -> Result<Self, LearningError> {
        let invalid = |reason: String| LearningError::InvalidModel { reason };
        if d.mean.len() != d.dim || d.std.len() != d.dim {
            return Err(invalid(format!(
                "k-NN store of dimension {} has {} means and {} deviations",
                d.dim,
                d.mean.len(),
                d.std.len()
            )));
        }
        if d.data.len() != d.ids.len() * d.dim {
            return Err(invalid(format!(
                "k-NN store holds {} values for {} vectors of {}",
                d.data.len(),
                d.ids.len(),
                d.dim
            )));
        }
        if d.std.iter().any(|s| !(s.is_finite() && *s > 0.0))
            || d.mean.iter().chain(&d.data).any(|x| !x.is_finite())
        {
            return Err(invalid(
                "k-NN store has a non-finite value or a deviation ≤ 0".into(),
            ));
        }
        Ok(Self {
            dim: d.dim,
            mean: d.mean,
            std: d.std,
            data: d.data,
            ids: d.ids,
            columns: std::sync::OnceLock::new(),
        })
    }
}

impl PartialEq for KnnStore {
    fn eq(&self, other: &Self) -> bool {
        // The column cache is derived from `data`.
        self.dim == other.dim
            && self.mean == other.mean
            && self.std == other.std
            && self.data == other.data
            && self.ids == other.ids
    }
}

/// Checks that every row has `dim` finite values.
fn check_rows(rows: &[Vec<f64>], dim: usize) -> Result<(), LearningError> {
    for (row, v) in rows.iter().enumerate() {
        if v.len() != dim {
            return Err(LearningError::DimensionMismatch {
                expected: dim,
                found: v.len(),
            });
        }
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return Err(LearningError::BadValue {
                row,
                attribute: format!("feature {j}"),
                reason: "not a finite number".into(),
            });
        }
    }
    Ok(())
}

/// One stored vector near a query.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Neighbour {
    /// Position in the store.
    pub index: usize,
    /// The caller's id of that vector (an example id).
    pub id: i64,
    /// Euclidean distance in standardised units.
    pub distance: f64,
}

impl KnnStore {
    /// Stores `vectors` (all of one length, finite) with their `ids`.
    ///
    /// # Errors
    /// [`LearningError::EmptyDataset`] for no vectors; [`LearningError::DimensionMismatch`] for a
    /// ragged list or `ids` of another length; [`LearningError::BadValue`] for a non-finite value.
    pub fn fit(vectors: &[Vec<f64>], ids: &[i64]) -> Result<Self, LearningError> {
        Self::fit_with_scaling(vectors, ids, vectors)
    }

    /// Stores `vectors` with their `ids`, standardised with the mean and deviation of
    /// `reference` (e.g. every training row, of which the stored vectors are a part).
    ///
    /// # Errors
    /// As [`KnnStore::fit`], for `vectors` and `reference` alike.
    pub fn fit_with_scaling(
        vectors: &[Vec<f64>],
        ids: &[i64],
        reference: &[Vec<f64>],
    ) -> Result<Self, LearningError> {
        let Some(first) = vectors.first() else {
            return Err(LearningError::EmptyDataset);
        };
        if ids.len() != vectors.len() {
            return Err(LearningError::DimensionMismatch {
                expected: vectors.len(),
                found: ids.len(),
            });
        }
        let dim = first.len();
        check_rows(vectors, dim)?;
        check_rows(reference, dim)?;
        if reference.is_empty() {
            return Err(LearningError::EmptyDataset);
        }
        let n = reference.len() as f64;
        let mut mean = vec![0.0; dim];
        for v in reference {
            for (m, x) in mean.iter_mut().zip(v) {
                *m += x / n;
            }
        }
        let mut std = vec![0.0; dim];
        for v in reference {
            for ((s, x), m) in std.iter_mut().zip(v).zip(&mean) {
                *s += (x - m) * (x - m) / n;
            }
        }
        for s in std.iter_mut() {
            *s = s.sqrt();
            // A constant feature carries no distance information; keep it unscaled.
            if *s < 1e-12 {
                *s = 1.0;
            }
        }
        let mut data = Vec::with_capacity(vectors.len() * dim);
        for v in vectors {
            data.extend(v.iter().zip(&mean).zip(&std).map(|((x, m), s)| (x - m) / s));
        }
        Ok(Self {
            dim,
            mean,
            std,
            data,
            ids: ids.to_vec(),
            columns: std::sync::OnceLock::new(),
        })
    }

    /// Length of the vectors.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of stored vectors.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The ids, in storage order.
    pub fn ids(&self) -> &[i64] {
        &self.ids
    }

    /// Mean and deviation used to standardise.
    pub fn scaling(&self) -> (&[f64], &[f64]) {
        (&self.mean, &self.std)
    }

    /// `x` in standardised units.
    pub fn standardize(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.mean)
            .zip(&self.std)
            .map(|((x, m), s)| (x - m) / s)
            .collect()
    }

    /// The nearest stored vector, if nearer than `bound`, with the query's components read on
    /// demand from `value` (raw units): it stops reading as soon as no stored vector can come
    /// within `bound`, so a far query costs a few components. `partial` is scratch space.
    #[cfg(test)]
    pub fn nearest_within(
        &self,
        value: impl FnMut(usize) -> f64,
        bound: f64,
        partial: &mut Vec<f64>,
    ) -> Option<Neighbour> {
        let order: Vec<usize> = (0..self.dim).collect();
        self.nearest_within_ordered(value, bound, partial, &order)
    }

    /// [`KnnStore::nearest_within`], reading the components in `order` (a permutation of
    /// `0..dim`): components that are cheap or already known first make an early stop cheaper.
    pub fn nearest_within_ordered(
        &self,
        mut value: impl FnMut(usize) -> f64,
        bound: f64,
        partial: &mut Vec<f64>,
        order: &[usize],
    ) -> Option<Neighbour> {
        if order.len() != self.dim {
            return None;
        }
        let rows = self.ids.len();
        if rows == 0 {
            return None;
        }
        let columns = self.columns.get_or_init(|| {
            let mut c = vec![0.0; self.data.len()];
            for r in 0..rows {
                for d in 0..self.dim {
                    c[d * rows + r] = self.data[r * self.dim + d];
                }
            }
            c
        });
        partial.clear();
        partial.resize(rows, 0.0);
        // Stop early only when clearly past the bound (squaring rounds); the final test is on
        // the distance itself, as the caller compares distances.
        let stop = if bound.is_finite() {
            bound * bound * (1.0 + 1e-9)
        } else {
            f64::INFINITY
        };
        for &d in order {
            let q = (value(d) - self.mean[d]) / self.std[d];
            for (acc, x) in partial.iter_mut().zip(&columns[d * rows..(d + 1) * rows]) {
                let diff = q - x;
                *acc += diff * diff;
            }
            if partial.iter().copied().fold(f64::INFINITY, f64::min) > stop {
                return None;
            }
        }
        let (index, d2) =
            partial
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, v)| if v < b.1 { (i, v) } else { b },
                );
        let distance = d2.sqrt();
        (distance < bound).then(|| Neighbour {
            index,
            id: self.ids[index],
            distance,
        })
    }

    /// The `k` nearest stored vectors to `x` (raw units), nearest first.
    ///
    /// # Errors
    /// [`LearningError::DimensionMismatch`] when `x` has the wrong length.
    pub fn nearest(&self, x: &[f64], k: usize) -> Result<Vec<Neighbour>, LearningError> {
        if x.len() != self.dim {
            return Err(LearningError::DimensionMismatch {
                expected: self.dim,
                found: x.len(),
            });
        }
        let q = self.standardize(x);
        let mut best: Vec<Neighbour> = Vec::with_capacity(k.min(self.len()) + 1);
        if k == 0 {
            return Ok(best);
        }
        for (index, row) in self.data.chunks_exact(self.dim.max(1)).enumerate() {
            let d2: f64 = row.iter().zip(&q).map(|(a, b)| (a - b) * (a - b)).sum();
            if best.len() == k && d2 >= best[k - 1].distance {
                continue;
            }
            let pos = best.partition_point(|n| n.distance <= d2);
            best.insert(
                pos,
                Neighbour {
                    index,
                    id: self.ids[index],
                    distance: d2,
                },
            );
            best.truncate(k);
        }
        for n in best.iter_mut() {
            n.distance = n.distance.sqrt();
        }
        Ok(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_uses_standardised_distance() {
        // Feature 0 spans 0..1000, feature 1 spans 0..1: unscaled, feature 0 would dominate.
        let v = vec![
            vec![0.0, 0.0],
            vec![1000.0, 0.0],
            vec![0.0, 1.0],
            vec![1000.0, 1.0],
        ];
        let s = KnnStore::fit(&v, &[10, 11, 12, 13]).unwrap();
        let n = s.nearest(&[100.0, 0.9], 2).unwrap();
        assert_eq!(n[0].id, 12);
        assert_eq!(n[1].id, 10);
        assert!(n[0].distance < n[1].distance);
        let mut partial = Vec::new();
        let q = [100.0, 0.9];
        let lazy = s
            .nearest_within(|d| q[d], f64::INFINITY, &mut partial)
            .unwrap();
        assert_eq!(lazy.id, n[0].id);
        assert!((lazy.distance - n[0].distance).abs() < 1e-12);
        assert!(
            s.nearest_within(|d| q[d], n[0].distance, &mut partial)
                .is_none()
        );
        assert!(
            s.nearest_within(|d| q[d], n[0].distance * 1.0001, &mut partial)
                .is_some()
        );
        let exact = s.nearest(&[1000.0, 1.0], 1).unwrap();
        assert_eq!(exact[0].id, 13);
        assert!(exact[0].distance.abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(KnnStore::fit(&[], &[]).is_err());
        assert!(KnnStore::fit(&[vec![1.0], vec![1.0, 2.0]], &[1, 2]).is_err());
        assert!(KnnStore::fit(&[vec![f64::NAN]], &[1]).is_err());
        let s = KnnStore::fit(&[vec![1.0, 2.0]], &[1]).unwrap();
        assert!(s.nearest(&[1.0], 1).is_err());
        assert_eq!(s.nearest(&[1.0, 2.0], 5).unwrap().len(), 1);
        assert_eq!(s.nearest(&[1.0, 2.0], usize::MAX).unwrap().len(), 1);
    }

    #[test]
    fn a_corrupt_stored_store_is_refused() {
        let s = KnnStore::fit(&[vec![1.0, 5.0], vec![3.0, 9.0]], &[1, 2]).unwrap();
        let mut v = serde_json::to_value(&s).unwrap();
        v["ids"] = serde_json::json!([1, 2, 3]);
        assert!(serde_json::from_value::<KnnStore>(v).is_err());
        let mut v = serde_json::to_value(&s).unwrap();
        v["std"] = serde_json::json!([1.0, 0.0]);
        assert!(serde_json::from_value::<KnnStore>(v).is_err());
    }

    #[test]
    fn serde_round_trip_keeps_the_scaling() {
        let s = KnnStore::fit(&[vec![1.0, 5.0], vec![3.0, 9.0]], &[1, 2]).unwrap();
        let back: KnnStore = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(s, back);
    }
}
