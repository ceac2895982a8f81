//! JSON input read strictly: serde accepts a struct written as a positional array
//! (`["vertical", "", ...]`), which hides which value went to which field; scenarios and
//! snapshots must name every field (see docs/environment.md, Snapshots).

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

/// Parses `text` as a `T` whose structs are all JSON objects; the error names the
/// path of the first struct given as an array.
pub fn from_str_named<T: DeserializeOwned + Serialize>(text: &str) -> Result<T, String> {
    let value: T = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let given: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    // The value's own serialisation says where it holds a struct (an object).
    let shape = serde_json::to_value(&value).map_err(|e| e.to_string())?;
    check_named("", &given, &shape)?;
    Ok(value)
}

fn check_named(path: &str, given: &Value, shape: &Value) -> Result<(), String> {
    match (given, shape) {
        (Value::Array(_), Value::Object(_)) => Err(format!(
            "{}: a positional array where an object with named keys is expected",
            if path.is_empty() { "(top level)" } else { path }
        )),
        (Value::Object(g), Value::Object(s)) => {
            for (k, sv) in s {
                if let Some(gv) = g.get(k) {
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    check_named(&sub, gv, sv)?;
                }
            }
            Ok(())
        }
        (Value::Array(g), Value::Array(s)) => {
            for (i, (gv, sv)) in g.iter().zip(s).enumerate() {
                check_named(&format!("{path}[{i}]"), gv, sv)?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
    struct Inner {
        a: f64,
    }
    #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
    struct Outer {
        inner: Vec<Inner>,
        pair: (f64, f64),
    }

    #[test]
    fn structs_must_be_objects_sequences_may_be_arrays() {
        let ok: Outer = from_str_named(r#"{"inner": [{"a": 1}], "pair": [1, 2]}"#).unwrap();
        assert_eq!(ok.pair, (1.0, 2.0));
        let e = from_str_named::<Outer>(r#"{"inner": [[1]], "pair": [1, 2]}"#).unwrap_err();
        assert!(e.starts_with("inner[0]: a positional array"), "{e}");
        let e = from_str_named::<Outer>(r#"[[{"a": 1}], [1, 2]]"#).unwrap_err();
        assert!(e.starts_with("(top level)"), "{e}");
    }
}
