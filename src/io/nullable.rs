//! Numbers that may be NaN in a result file: serde_json writes NaN as
//! `null`, so reading takes `null` back as NaN (a 6-DoF result's positioning
//! residual, a face with no points) instead of refusing the whole file.

use serde::{Deserialize, Deserializer};

/// `f64` where `null` reads as NaN.
pub fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// `[f64; N]` where each `null` reads as NaN.
pub fn array_or_nan<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let values: Vec<Option<f64>> = Vec::deserialize(d)?;
    if values.len() != N {
        return Err(serde::de::Error::invalid_length(
            values.len(),
            &format!("an array of {N} numbers").as_str(),
        ));
    }
    let mut out = [f64::NAN; N];
    for (o, v) in out.iter_mut().zip(values) {
        *o = v.unwrap_or(f64::NAN);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, serde::Serialize)]
    struct T {
        #[serde(deserialize_with = "super::array_or_nan")]
        a: [f64; 2],
        #[serde(deserialize_with = "super::f64_or_nan")]
        b: f64,
    }

    #[test]
    fn nan_written_as_null_reads_back_as_nan() {
        let text = serde_json::to_string(&T {
            a: [f64::NAN, 1.5],
            b: f64::NAN,
        })
        .unwrap();
        assert_eq!(text, r#"{"a":[null,1.5],"b":null}"#);
        let t: T = serde_json::from_str(&text).unwrap();
        assert!(t.a[0].is_nan() && t.a[1] == 1.5 && t.b.is_nan());
        assert!(serde_json::from_str::<T>(r#"{"a":[1.0],"b":1}"#).is_err());
    }
}
