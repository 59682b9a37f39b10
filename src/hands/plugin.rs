//! What every plugin shares: its parameters read by serde (defaults filled in, unknown fields
//! refused, the field named), checked, built into a [`Hand`]; its JSON Schema derived from the
//! same struct. A plugin is a [`HandParams`] struct and a [`Hand`] impl; [`Plugin`] makes it
//! a [`HandPlugin`] for the registry. `docs/plugins.md` walks through adding one.

use super::{Dims, Hand, HandError, HandPlugin};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::marker::PhantomData;
use std::sync::Arc;

/// A plugin's parameters: a `#[derive(Serialize, Deserialize, ToSchema)]` struct with
/// `#[serde(deny_unknown_fields)]` whose defaults are stated once (`#[serde(default)]` and a
/// `Default` impl, or per field), its doc comments the descriptions of its JSON Schema. A
/// field without a default is marked `#[schema(required)]` (and, under a container default,
/// `#[schema(required, default)]`, so that the schema shows no default for it): it is
/// refused when absent, before serde fills it in.
pub trait HandParams: Serialize + DeserializeOwned + utoipa::ToSchema + Send + Sync {
    /// Registry name, e.g. `parallel_jaw`.
    const NAME: &'static str;
    /// One line on what it models.
    const DESCRIPTION: &'static str;
    /// Dimensions its hands work in, the default first.
    const DIMS: &'static [Dims];
    /// Finger count of a hand built with the default parameters.
    const FINGERS: usize;
    /// Fewest and most fingers its hands can have.
    const FINGER_RANGE: [usize; 2] = [Self::FINGERS, Self::FINGERS];

    /// Checks what serde's types cannot say: ranges, and relations between fields.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn check(&self) -> Result<(), HandError> {
        Ok(())
    }

    /// The hand these (checked) parameters describe.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] when the hand cannot be built from them.
    fn build(self) -> Result<Arc<dyn Hand>, HandError>;
}

/// The [`HandPlugin`] of a [`HandParams`] type: register `Plugin::<MyParams>::new()`.
pub struct Plugin<P>(PhantomData<fn() -> P>);

impl<P> Plugin<P> {
    /// The plugin of `P`.
    pub const fn new() -> Self {
        Self(PhantomData)
    }
}

impl<P> Default for Plugin<P> {
    fn default() -> Self {
        Self::new()
    }
}

impl<P> Clone for Plugin<P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for Plugin<P> {}

impl<P: HandParams> std::fmt::Debug for Plugin<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Plugin({})", P::NAME)
    }
}

impl<P: HandParams> HandPlugin for Plugin<P> {
    fn name(&self) -> &'static str {
        P::NAME
    }

    fn description(&self) -> &'static str {
        P::DESCRIPTION
    }

    fn dims(&self) -> Vec<Dims> {
        P::DIMS.to_vec()
    }

    fn fingers(&self) -> usize {
        P::FINGERS
    }

    fn finger_range(&self) -> [usize; 2] {
        P::FINGER_RANGE
    }

    fn params_schema(&self) -> serde_json::Value {
        params_schema::<P>()
    }

    fn build(&self, params: &serde_json::Value) -> Result<Arc<dyn Hand>, HandError> {
        read_params::<P>(params)?.build()
    }
}

/// The JSON Schema (draft 2020-12) of `P`, from its `ToSchema` derive: descriptions on one
/// line each, and an inlined enum (`dims`) as one schema with its field's description and
/// default, where utoipa writes `allOf` [the enum's schema, an object holding them].
pub fn params_schema<P: HandParams>() -> serde_json::Value {
    let mut schema = serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
    });
    let mut derived = serde_json::to_value(P::schema()).unwrap_or_default();
    tidy(&mut derived);
    if let (Some(out), serde_json::Value::Object(derived)) = (schema.as_object_mut(), derived) {
        out.extend(derived);
    }
    schema
}

/// See [`params_schema`].
fn tidy(schema: &mut serde_json::Value) {
    use serde_json::Value;
    match schema {
        Value::Object(m) => {
            if let Some(Value::Array(parts)) = m.get("allOf")
                && let [Value::Object(inner), Value::Object(field)] = parts.as_slice()
                && field.get("type") == Some(&Value::from("object"))
                && field
                    .keys()
                    .all(|k| ["type", "description", "default"].contains(&k.as_str()))
            {
                let mut merged = inner.clone();
                merged.extend(
                    field
                        .iter()
                        .filter(|(k, _)| *k != "type")
                        .map(|(k, v)| (k.clone(), v.clone())),
                );
                *m = merged;
            }
            for (k, v) in m.iter_mut() {
                match v {
                    Value::String(s) if k == "description" => *s = s.replace('\n', " "),
                    _ => tidy(v),
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(tidy),
        _ => {}
    }
}

/// Reads `params` as `P` and checks it: not an object, a required field absent, a value of
/// the wrong type or an unknown field are each [`HandError::InvalidParam`] naming the field
/// (its path inside the params object, as `fingers[0].contact`).
///
/// # Errors
/// [`HandError::InvalidParam`] naming the parameter.
pub fn read_params<P: HandParams>(params: &serde_json::Value) -> Result<P, HandError> {
    let bad = |field: String, reason: String| HandError::InvalidParam { field, reason };
    let Some(given) = params.as_object() else {
        return Err(bad(String::new(), "params must be a JSON object".into()));
    };
    let schema = serde_json::to_value(P::schema()).unwrap_or_default();
    let required = schema["required"].as_array().into_iter().flatten();
    if let Some(name) = required
        .filter_map(serde_json::Value::as_str)
        .find(|name| !given.contains_key(*name))
    {
        return Err(bad(name.into(), "is required".into()));
    }
    let p: P = serde_path_to_error::deserialize(params).map_err(|e| {
        let known = e
            .path()
            .iter()
            .any(|s| !matches!(s, serde_path_to_error::Segment::Unknown));
        let field = if known {
            e.path().to_string()
        } else {
            String::new()
        };
        bad(field, in_words(&e.into_inner().to_string()))
    })?;
    p.check()?;
    Ok(p)
}

/// serde's message with Rust's type names in words (`expected f64` → `expected a number`).
fn in_words(reason: &str) -> String {
    [
        ("expected f64", "expected a number"),
        ("expected usize", "expected an integer ≥ 0"),
        ("expected a borrowed string", "expected a string"),
    ]
    .iter()
    .fold(reason.to_string(), |r, (rust, words)| {
        r.replace(rust, words)
    })
}

#[cfg(test)]
mod tests {
    use super::{params_schema, read_params};
    use crate::hands::{HandError, ParallelJawParams, UrdfParams};
    use serde_json::json;

    fn field_of<P: super::HandParams + std::fmt::Debug>(
        params: serde_json::Value,
    ) -> (String, String) {
        match read_params::<P>(&params) {
            Err(HandError::InvalidParam { field, reason }) => (field, reason),
            other => panic!("{params}: {other:?}"),
        }
    }

    #[test]
    fn the_derived_schema_reads_as_the_hand_written_one_did() {
        let s = params_schema::<ParallelJawParams>();
        assert_eq!(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
        assert_eq!(s["additionalProperties"], false);
        assert_eq!(s["required"], json!(["max_aperture"]));
        let p = &s["properties"];
        assert!(p["max_aperture"].get("default").is_none(), "{p}");
        assert_eq!(p["finger_width"]["default"], 0.01);
        // The inlined enum is one schema with its field's description and default.
        assert_eq!(p["dims"]["enum"], json!(["2d", "3d"]));
        assert_eq!(p["dims"]["default"], "2d");
        assert_eq!(
            p["dims"]["description"],
            "Contours (2d) or point clouds (3d)."
        );
        assert!(p["dims"].get("allOf").is_none(), "{p}");
        assert!(
            !s.to_string().contains("\\n"),
            "a description spans lines: {s}"
        );
        let u = params_schema::<UrdfParams>();
        assert_eq!(u["required"], json!(["urdf", "palm_link", "fingers"]));
        assert_eq!(
            u["properties"]["fingers"]["items"]["additionalProperties"],
            false
        );
        assert_eq!(
            u["properties"]["joint_weights"]["additionalProperties"]["minimum"],
            0.0
        );
    }

    #[test]
    fn every_error_names_its_field() {
        let e = field_of::<ParallelJawParams>(json!({}));
        assert_eq!(e, ("max_aperture".into(), "is required".into()));
        let e = field_of::<ParallelJawParams>(json!({"max_aperture": true}));
        assert_eq!(e.0, "max_aperture");
        assert!(e.1.contains("expected a number"), "{e:?}");
        let e = field_of::<ParallelJawParams>(json!({"max_aperture": 0.08, "dims": "4d"}));
        assert_eq!(e.0, "dims");
        assert_eq!(field_of::<ParallelJawParams>(json!(3)).0, "");
        // The path of a value inside, not a piece of serde's message ("params.3" before).
        let e = field_of::<UrdfParams>(json!({"urdf": 3, "palm_link": "p", "fingers": []}));
        assert_eq!(e.0, "urdf");
        let e = field_of::<UrdfParams>(json!({"urdf": "", "palm_link": "p",
            "fingers": [{"tip_link": "t", "contact": [0, 0, 0], "normal": [1, 0]}]}));
        assert_eq!(e.0, "fingers[0].normal");
        // The plugin's own check, after serde.
        let e = field_of::<ParallelJawParams>(json!({"max_aperture": 0.08, "min_aperture": 0.1}));
        assert_eq!(e.0, "min_aperture");
    }
}
