//! Training data for the learners: named attributes, named classes and
//! weighted rows of `f64` values (NaN = unknown, a discrete value is its index).

use serde::{Deserialize, Serialize};

/// What values an attribute takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AttributeKind {
    /// A real number; NaN stands for an unknown value.
    Continuous,
    /// One of the named values, stored in a row as its index (as `f64`).
    Discrete(Vec<String>),
}

/// A named column of a [`Dataset`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attribute {
    /// Name used in printed trees and rules.
    pub name: String,
    /// Continuous or discrete (with its value names).
    pub kind: AttributeKind,
}

impl Attribute {
    /// A continuous attribute called `name`.
    pub fn continuous(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kind: AttributeKind::Continuous,
        }
    }

    /// A discrete attribute called `name` with the given value names (index order).
    pub fn discrete(name: impl Into<String>, values: &[&str]) -> Self {
        Self {
            name: name.into(),
            kind: AttributeKind::Discrete(values.iter().map(|v| (*v).to_string()).collect()),
        }
    }

    /// The value names of a discrete attribute (empty for a continuous one).
    pub fn values(&self) -> &[String] {
        match &self.kind {
            AttributeKind::Continuous => &[],
            AttributeKind::Discrete(values) => values,
        }
    }
}

/// What went wrong while building a data set, checking parameters, or fitting a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LearningError {
    /// A row does not have one value per attribute.
    #[error("row {row} has {found} values, expected {expected}")]
    RowLength {
        /// Index the row has (or would have had) in the data set.
        row: usize,
        /// Number of attributes.
        expected: usize,
        /// Number of values given.
        found: usize,
    },
    /// A row's class index is not one of the data set's classes.
    #[error("row {row}: class {class} is out of range 0..{classes}")]
    ClassOutOfRange {
        /// Index of the row.
        row: usize,
        /// The class index given.
        class: usize,
        /// Number of classes.
        classes: usize,
    },
    /// A value does not fit its attribute.
    #[error("row {row}: attribute `{attribute}` {reason}")]
    BadValue {
        /// Index of the row.
        row: usize,
        /// Name of the attribute.
        attribute: String,
        /// Why the value was refused, e.g. "= 3 is out of range 0..3".
        reason: String,
    },
    /// A case weight is not a finite positive number.
    #[error("row {row}: weight {weight} is not finite and > 0")]
    BadWeight {
        /// Index of the row.
        row: usize,
        /// The weight given.
        weight: f64,
    },
    /// A model was asked to learn from no rows.
    #[error("the data set has no rows")]
    EmptyDataset,
    /// A learning parameter is out of its range.
    #[error("parameter `{name}` {reason}")]
    InvalidParam {
        /// Name of the parameter.
        name: &'static str,
        /// Why it was refused, e.g. "= 1.5 is not in (0, 1)".
        reason: String,
    },
    /// A vector does not have the expected number of components.
    #[error("expected {expected} values, found {found}")]
    DimensionMismatch {
        /// Number expected.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// A data set was declared without attributes.
    #[error("a data set needs at least one attribute")]
    NoAttributes,
    /// The caller asked a fit to stop ([`crate::learning::DecisionTree::fit_until`]).
    #[error("the fit was stopped")]
    Stopped,
    /// A data set was declared without classes.
    #[error("a data set needs at least one class")]
    NoClasses,
    /// Two attributes, two classes or two values of one attribute share a name.
    #[error("{what} name `{name}` is used twice")]
    DuplicateName {
        /// "attribute", "class" or "value of `<attribute>`".
        what: String,
        /// The repeated name.
        name: String,
    },
    /// An attribute declaration is unusable (e.g. a discrete attribute with no values).
    #[error("attribute `{attribute}`: {reason}")]
    BadAttribute {
        /// Name of the attribute.
        attribute: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A row index is past the end of the data set.
    #[error("row {row} is out of range 0..{rows}")]
    RowOutOfRange {
        /// The index asked for.
        row: usize,
        /// Number of rows.
        rows: usize,
    },
    /// A stored (deserialised) model is inconsistent.
    #[error("invalid model: {reason}")]
    InvalidModel {
        /// What is inconsistent, e.g. "node 4: child 2 does not come after its parent".
        reason: String,
    },
}

/// Rows of attribute values (f64; NaN = unknown; a discrete value is its index) with a class index and a weight.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "DatasetRepr")]
pub struct Dataset {
    attributes: Vec<Attribute>,
    classes: Vec<String>,
    /// Row-major; JSON has no NaN, so unknown values are written as `null`.
    #[serde(serialize_with = "serialize_nan_as_null")]
    values: Vec<f64>,
    labels: Vec<usize>,
    weights: Vec<f64>,
}

fn serialize_nan_as_null<S: serde::Serializer>(values: &[f64], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(values.len()))?;
    for v in values {
        if v.is_nan() {
            seq.serialize_element(&None::<f64>)?;
        } else {
            seq.serialize_element(v)?;
        }
    }
    seq.end()
}

/// The serialised form, re-checked on the way in so a stored data set keeps its invariants.
#[derive(Deserialize)]
struct DatasetRepr {
    attributes: Vec<Attribute>,
    classes: Vec<String>,
    values: Vec<Option<f64>>,
    labels: Vec<usize>,
    weights: Vec<f64>,
}

impl TryFrom<DatasetRepr> for Dataset {
    type Error = LearningError;

    fn try_from(repr: DatasetRepr) -> Result<Self, Self::Error> {
        let mut data = Dataset::new(repr.attributes, repr.classes)?;
        let width = data.attributes.len();
        let rows = repr.labels.len();
        if repr.weights.len() != rows {
            return Err(LearningError::DimensionMismatch {
                expected: rows,
                found: repr.weights.len(),
            });
        }
        if repr.values.len() != rows * width {
            return Err(LearningError::DimensionMismatch {
                expected: rows * width,
                found: repr.values.len(),
            });
        }
        let mut row = Vec::with_capacity(width);
        for (i, (&label, &weight)) in repr.labels.iter().zip(&repr.weights).enumerate() {
            row.clear();
            row.extend(
                repr.values[i * width..(i + 1) * width]
                    .iter()
                    .map(|v| v.unwrap_or(f64::NAN)),
            );
            data.push_weighted(&row, label, weight)?;
        }
        Ok(data)
    }
}

fn check_unique<'a>(
    what: impl Fn() -> String,
    names: impl Iterator<Item = &'a str>,
) -> Result<(), LearningError> {
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if !seen.insert(name) {
            return Err(LearningError::DuplicateName {
                what: what(),
                name: name.to_string(),
            });
        }
    }
    Ok(())
}

impl Dataset {
    /// An empty data set over `attributes` and `classes`.
    ///
    /// # Errors
    /// [`LearningError::NoAttributes`], [`LearningError::NoClasses`],
    /// [`LearningError::DuplicateName`] (attribute, class or discrete value names
    /// must be unique) and [`LearningError::BadAttribute`] (a discrete attribute
    /// without values).
    pub fn new(attributes: Vec<Attribute>, classes: Vec<String>) -> Result<Self, LearningError> {
        if attributes.is_empty() {
            return Err(LearningError::NoAttributes);
        }
        if classes.is_empty() {
            return Err(LearningError::NoClasses);
        }
        check_unique(
            || "attribute".to_string(),
            attributes.iter().map(|a| a.name.as_str()),
        )?;
        check_unique(|| "class".to_string(), classes.iter().map(String::as_str))?;
        for attribute in &attributes {
            if let AttributeKind::Discrete(values) = &attribute.kind {
                if values.is_empty() {
                    return Err(LearningError::BadAttribute {
                        attribute: attribute.name.clone(),
                        reason: "a discrete attribute needs at least one value".to_string(),
                    });
                }
                check_unique(
                    || format!("value of `{}`", attribute.name),
                    values.iter().map(String::as_str),
                )?;
            }
        }
        Ok(Self {
            attributes,
            classes,
            values: Vec::new(),
            labels: Vec::new(),
            weights: Vec::new(),
        })
    }

    /// Append a row of weight 1.
    ///
    /// # Errors
    /// As [`Dataset::push_weighted`].
    pub fn push(&mut self, values: &[f64], class: usize) -> Result<(), LearningError> {
        self.push_weighted(values, class, 1.0)
    }

    /// Append a row with a case weight (a row of weight 3 counts as three copies).
    ///
    /// # Errors
    /// [`LearningError::RowLength`] if `values` does not have one entry per attribute,
    /// [`LearningError::ClassOutOfRange`], [`LearningError::BadValue`] for an infinite
    /// continuous value or a discrete value that is not NaN or a valid index,
    /// [`LearningError::BadWeight`] unless the weight is finite and > 0.
    /// The data set is unchanged on error.
    pub fn push_weighted(
        &mut self,
        values: &[f64],
        class: usize,
        weight: f64,
    ) -> Result<(), LearningError> {
        let row = self.len();
        if values.len() != self.attributes.len() {
            return Err(LearningError::RowLength {
                row,
                expected: self.attributes.len(),
                found: values.len(),
            });
        }
        if class >= self.classes.len() {
            return Err(LearningError::ClassOutOfRange {
                row,
                class,
                classes: self.classes.len(),
            });
        }
        if !(weight.is_finite() && weight > 0.0) {
            return Err(LearningError::BadWeight { row, weight });
        }
        for (attribute, &v) in self.attributes.iter().zip(values) {
            if v.is_nan() {
                continue;
            }
            let reason = match &attribute.kind {
                AttributeKind::Continuous if !v.is_finite() => {
                    Some(format!("= {v} is not finite (use NaN for unknown)"))
                }
                AttributeKind::Continuous => None,
                AttributeKind::Discrete(names) => {
                    if v.fract() != 0.0 || v < 0.0 || v >= names.len() as f64 {
                        Some(format!(
                            "= {v} is not a value index in 0..{} (use NaN for unknown)",
                            names.len()
                        ))
                    } else {
                        None
                    }
                }
            };
            if let Some(reason) = reason {
                return Err(LearningError::BadValue {
                    row,
                    attribute: attribute.name.clone(),
                    reason,
                });
            }
        }
        self.values.extend_from_slice(values);
        self.labels.push(class);
        self.weights.push(weight);
        Ok(())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// The values of row `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`, like slice indexing.
    pub fn row(&self, i: usize) -> &[f64] {
        let width = self.attributes.len();
        &self.values[i * width..(i + 1) * width]
    }

    /// The class index of row `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`, like slice indexing.
    pub fn label(&self, i: usize) -> usize {
        self.labels[i]
    }

    /// The case weight of row `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`, like slice indexing.
    pub fn weight(&self, i: usize) -> f64 {
        self.weights[i]
    }

    /// The attribute declarations, in column order.
    pub fn attributes(&self) -> &[Attribute] {
        &self.attributes
    }

    /// The class names, in index order.
    pub fn classes(&self) -> &[String] {
        &self.classes
    }

    /// Total case weight of each class.
    #[cfg(test)]
    pub fn class_weights(&self) -> Vec<f64> {
        let mut totals = vec![0.0; self.classes.len()];
        for (&label, &weight) in self.labels.iter().zip(&self.weights) {
            totals[label] += weight;
        }
        totals
    }

    /// Total case weight of all rows.
    #[cfg(test)]
    pub fn total_weight(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// A data set with the same declarations and the rows at `indices`, in that
    /// order (repeats allowed, e.g. for bootstrap samples); indices past the end are skipped.
    pub fn subset(&self, indices: &[usize]) -> Dataset {
        let width = self.attributes.len();
        let mut out = Dataset {
            attributes: self.attributes.clone(),
            classes: self.classes.clone(),
            values: Vec::with_capacity(indices.len() * width),
            labels: Vec::with_capacity(indices.len()),
            weights: Vec::with_capacity(indices.len()),
        };
        for &i in indices.iter().filter(|&&i| i < self.len()) {
            out.values.extend_from_slice(self.row(i));
            out.labels.push(self.labels[i]);
            out.weights.push(self.weights[i]);
        }
        out
    }

    /// Like [`Dataset::subset`] but refuses an index past the end.
    ///
    /// # Errors
    /// [`LearningError::RowOutOfRange`] for the first bad index.
    #[cfg(test)]
    pub fn try_subset(&self, indices: &[usize]) -> Result<Dataset, LearningError> {
        if let Some(&row) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(LearningError::RowOutOfRange {
                row,
                rows: self.len(),
            });
        }
        Ok(self.subset(indices))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Dataset {
        Dataset::new(
            vec![
                Attribute::continuous("x"),
                Attribute::discrete("colour", &["red", "green"]),
            ],
            vec!["no".into(), "yes".into()],
        )
        .unwrap()
    }

    #[test]
    fn rows_are_stored_with_label_and_weight() {
        let mut d = small();
        d.push(&[1.5, 1.0], 1).unwrap();
        d.push_weighted(&[f64::NAN, f64::NAN], 0, 2.5).unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(d.row(0), &[1.5, 1.0]);
        assert!(d.row(1)[0].is_nan());
        assert_eq!(d.label(1), 0);
        assert_eq!(d.weight(1), 2.5);
        assert_eq!(d.class_weights(), vec![2.5, 1.0]);
        assert_eq!(d.total_weight(), 3.5);
    }

    #[test]
    fn bad_declarations_are_refused() {
        assert_eq!(
            Dataset::new(vec![], vec!["a".into()]).unwrap_err(),
            LearningError::NoAttributes
        );
        assert_eq!(
            Dataset::new(vec![Attribute::continuous("x")], vec![]).unwrap_err(),
            LearningError::NoClasses
        );
        assert!(matches!(
            Dataset::new(
                vec![Attribute::continuous("x"), Attribute::continuous("x")],
                vec!["a".into()]
            ),
            Err(LearningError::DuplicateName { .. })
        ));
        assert!(matches!(
            Dataset::new(
                vec![Attribute::continuous("x")],
                vec!["a".into(), "a".into()]
            ),
            Err(LearningError::DuplicateName { .. })
        ));
        assert!(matches!(
            Dataset::new(vec![Attribute::discrete("d", &[])], vec!["a".into()]),
            Err(LearningError::BadAttribute { .. })
        ));
    }

    #[test]
    fn bad_rows_are_refused_with_what_and_where() {
        let mut d = small();
        d.push(&[0.0, 0.0], 0).unwrap();
        assert_eq!(
            d.push(&[1.0], 0).unwrap_err(),
            LearningError::RowLength {
                row: 1,
                expected: 2,
                found: 1
            }
        );
        assert_eq!(
            d.push(&[1.0, 0.0], 2).unwrap_err(),
            LearningError::ClassOutOfRange {
                row: 1,
                class: 2,
                classes: 2
            }
        );
        for bad in [[1.0, 2.0], [1.0, -1.0], [1.0, 0.5], [f64::INFINITY, 0.0]] {
            match d.push(&bad, 0).unwrap_err() {
                LearningError::BadValue { row, attribute, .. } => {
                    assert_eq!(row, 1);
                    let expected = if bad[0].is_infinite() { "x" } else { "colour" };
                    assert_eq!(attribute, expected);
                }
                other => panic!("unexpected {other:?}"),
            }
        }
        for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                d.push_weighted(&[1.0, 0.0], 0, w),
                Err(LearningError::BadWeight { row: 1, .. })
            ));
        }
        assert_eq!(d.len(), 1, "failed pushes leave the data set unchanged");
    }

    #[test]
    fn subset_picks_rows_in_order() {
        let mut d = small();
        for i in 0..5 {
            d.push_weighted(&[i as f64, (i % 2) as f64], i % 2, 1.0 + i as f64)
                .unwrap();
        }
        let s = d.subset(&[4, 0, 4, 99]);
        assert_eq!(s.len(), 3);
        assert_eq!(s.row(0), &[4.0, 0.0]);
        assert_eq!(s.row(1), &[0.0, 0.0]);
        assert_eq!(s.weight(2), 5.0);
        assert_eq!(
            d.try_subset(&[1, 7]).unwrap_err(),
            LearningError::RowOutOfRange { row: 7, rows: 5 }
        );
    }

    #[test]
    fn json_round_trip_keeps_unknowns_and_rechecks_rows() {
        let mut d = small();
        d.push(&[0.25, f64::NAN], 1).unwrap();
        d.push_weighted(&[f64::NAN, 1.0], 0, 0.5).unwrap();
        let text = serde_json::to_string(&d).unwrap();
        assert!(text.contains("null"));
        let back: Dataset = serde_json::from_str(&text).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back.row(0)[0], 0.25);
        assert!(back.row(0)[1].is_nan());
        assert!(back.row(1)[0].is_nan());
        assert_eq!(back.weight(1), 0.5);

        let mut value = serde_json::to_value(&d).unwrap();
        value["labels"][0] = serde_json::json!(5);
        assert!(serde_json::from_value::<Dataset>(value).is_err());
    }
}
