//! `ActuatorCore`: the slow actuator (2) of every plant kind — M, ε and the
//! options by name (limits, sensor noise) — parsed and checked once, when
//! `bomac.Actuator` is built, and handed whole to the `PlantCore`
//! constructors.
//!
//! An option is parsed here ([`parse`], one arm and its name in
//! [`OPTIONS`]), is a field of [`ActuatorParams`] (`rust/src/plant/mod.rs`,
//! which checks it and where it acts) and is handed back to Python by
//! [`options`]. The parse is plain Rust over [`Value`]s, so its unit tests
//! run under `cargo test` without Python (`lib.rs` compiles this file alone
//! for them); the pyo3 half below reads Python objects into [`Value`]s.

use crate::error::{BomacError, InvalidKind, Result};
use crate::plant::{ActuatorParams, Limits, NoiseStd};
use nalgebra::DMatrix;

/// The options the constructor takes by name.
pub(crate) const OPTIONS: &[&str] = &["u_min", "u_max", "u_rate", "noise_std", "noise_seed"];

/// A Python value as the parse reads it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Value {
    /// A real number (a float, a NumPy float, a 0-d float64 array).
    Real(f64),
    /// An integer: its value when it fits a u64, and as a float.
    Int(Option<u64>, f64),
    /// A 1-D float64 array.
    Reals(Vec<f64>),
    /// A 2-D float64 array.
    Matrix(DMatrix<f64>),
    /// Anything else, by what it is ("str", "a 3-D array").
    Other(String),
}

impl Value {
    /// What it is, for a type error.
    fn what(&self) -> String {
        match self {
            Value::Real(_) => "float".into(),
            Value::Int(..) => "int".into(),
            Value::Reals(_) => "a 1-D array".into(),
            Value::Matrix(_) => "a 2-D array".into(),
            Value::Other(what) => what.clone(),
        }
    }

    fn type_error(&self, name: &str, expected: &str) -> BomacError {
        BomacError::invalid(
            name,
            InvalidKind::Type {
                expected: expected.into(),
                got: self.what(),
            },
        )
    }

    /// A number (an int read as its float).
    fn real(&self, name: &str) -> Result<f64> {
        match self {
            Value::Real(v) | Value::Int(_, v) => Ok(*v),
            other => Err(other.type_error(name, "a real number")),
        }
    }
}

/// M: a 2-D array (`bomac.Actuator` makes a number 1×1).
fn matrix(value: &Value) -> Result<DMatrix<f64>> {
    match value {
        Value::Matrix(m) => Ok(m.clone()),
        other => Err(other.type_error("M", "a 2-D float64 array")),
    }
}

/// A per-input option: a number (the same on every input) or one per input.
fn per_channel(name: &str, value: &Value, m: usize) -> Result<Vec<f64>> {
    match value {
        Value::Real(v) | Value::Int(_, v) => Ok(vec![*v; m]),
        Value::Reals(v) => Ok(v.clone()),
        other => Err(other.type_error(name, "a number or a 1-D array")),
    }
}

/// The seed: an integer in [0, 2⁶⁴ − 1].
fn seed(value: &Value) -> Result<u64> {
    match value {
        Value::Int(Some(v), _) => Ok(*v),
        Value::Int(None, got) => Err(BomacError::invalid(
            "noise_seed",
            InvalidKind::OutOfRange {
                low: crate::error::Bound::Closed(0.0),
                high: crate::error::Bound::Closed(u64::MAX as f64),
                got: *got,
                unit: None,
                what: None,
            },
        )),
        other => Err(other.type_error("noise_seed", "an integer")),
    }
}

/// The actuator of M, ε and the options by name (a None option is absent:
/// its default), checked as far as it can be without a plant.
pub(crate) fn parse(m: &Value, eps: &Value, options: &[(String, Value)]) -> Result<ActuatorParams> {
    let mut a = ActuatorParams::new(matrix(m)?, eps.real("eps")?);
    let size = a.m.nrows();
    let mut limits: [Option<Vec<f64>>; 3] = [None, None, None];
    for (name, value) in options {
        match name.as_str() {
            "u_min" => limits[0] = Some(per_channel(name, value, size)?),
            "u_max" => limits[1] = Some(per_channel(name, value, size)?),
            "u_rate" => limits[2] = Some(per_channel(name, value, size)?),
            "noise_std" => {
                a.noise = Some(match value {
                    Value::Reals(v) => NoiseStd::PerState(v.clone()),
                    other => NoiseStd::All(
                        other
                            .real(name)
                            .map_err(|_| other.type_error(name, "a number or a 1-D array"))?,
                    ),
                })
            }
            "noise_seed" => a.noise_seed = seed(value)?,
            other => {
                return Err(BomacError::invalid(
                    "actuator",
                    InvalidKind::Choice {
                        allowed: OPTIONS,
                        got: other.to_string(),
                    },
                ))
            }
        }
    }
    if limits.iter().any(Option::is_some) {
        let [lo, hi, rate] = limits;
        let or = |v: Option<Vec<f64>>, x: f64| v.unwrap_or_else(|| vec![x; size]);
        a.limits = Some(Limits {
            u_min: or(lo, f64::NEG_INFINITY),
            u_max: or(hi, f64::INFINITY),
            rate: or(rate, f64::INFINITY),
        });
    }
    a.check()?;
    Ok(a)
}

/// The actuator's values by name, as `bomac.Actuator` holds them: M, eps,
/// the options with their defaults filled in (limits ∓inf / inf, noise_std
/// 0, one number for every state unless given per state).
pub(crate) fn options(a: &ActuatorParams) -> Vec<(&'static str, Value)> {
    let m = a.m.nrows();
    let limit = |pick: fn(&Limits) -> &Vec<f64>, none: f64| {
        Value::Reals(
            a.limits
                .as_ref()
                .map_or_else(|| vec![none; m], |l| pick(l).clone()),
        )
    };
    vec![
        ("M", Value::Matrix(a.m.clone())),
        ("eps", Value::Real(a.eps)),
        ("u_min", limit(|l| &l.u_min, f64::NEG_INFINITY)),
        ("u_max", limit(|l| &l.u_max, f64::INFINITY)),
        ("u_rate", limit(|l| &l.rate, f64::INFINITY)),
        (
            "noise_std",
            match &a.noise {
                None => Value::Real(0.0),
                Some(NoiseStd::All(s)) => Value::Real(*s),
                Some(NoiseStd::PerState(v)) => Value::Reals(v.clone()),
            },
        ),
        (
            "noise_seed",
            Value::Int(Some(a.noise_seed), a.noise_seed as f64),
        ),
    ]
}

#[cfg(feature = "python")]
pub(crate) use bindings::ActuatorCore;

#[cfg(feature = "python")]
mod bindings {
    use super::{options, parse, Value};
    use crate::plant::ActuatorParams;
    use nalgebra::DMatrix;
    use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
    use pyo3::prelude::*;
    use pyo3::types::{PyBool, PyDict, PyFloat, PyInt};

    /// The slow actuator u̇ = εM(u − v) of (2) with its options, checked.
    #[pyclass(module = "bomac._core", name = "ActuatorCore", frozen)]
    pub struct ActuatorCore {
        pub(crate) params: ActuatorParams,
    }

    /// A Python value as the parse reads it.
    fn read(value: &Bound<'_, PyAny>) -> Value {
        if value.is_instance_of::<PyBool>() || value.is_none() {
            return Value::Other(if value.is_none() { "None" } else { "bool" }.into());
        }
        if let Ok(arr) = value.cast::<PyArrayDyn<f64>>() {
            let Ok(ro) = arr.try_readonly() else {
                return Value::Other("an array being written".into());
            };
            let v = ro.as_array();
            return match v.ndim() {
                0 => Value::Real(v.iter().copied().next().unwrap_or(f64::NAN)),
                1 => Value::Reals(v.iter().copied().collect()),
                2 => {
                    let (r, c) = (v.shape()[0], v.shape()[1]);
                    Value::Matrix(DMatrix::from_fn(r, c, |i, j| v[[i, j]]))
                }
                d => Value::Other(format!("a {d}-D array")),
            };
        }
        if let Ok(arr) = value.cast::<numpy::PyUntypedArray>() {
            return Value::Other(format!("an array of dtype {}", arr.dtype()));
        }
        if value.is_instance_of::<PyInt>() || value.hasattr("__index__").unwrap_or(false) {
            let as_float = value.extract::<f64>().unwrap_or(f64::NAN);
            return Value::Int(value.extract::<u64>().ok(), as_float);
        }
        match value.extract::<f64>() {
            Ok(v)
                if value.is_instance_of::<PyFloat>()
                    || value.hasattr("__float__").unwrap_or(false) =>
            {
                Value::Real(v)
            }
            _ => Value::Other(
                value
                    .get_type()
                    .name()
                    .map_or_else(|_| "an object".into(), |n| n.to_string()),
            ),
        }
    }

    fn to_python<'py>(py: Python<'py>, value: Value) -> PyResult<Bound<'py, PyAny>> {
        Ok(match value {
            Value::Real(v) => v.into_pyobject(py)?.into_any(),
            Value::Int(Some(v), _) => v.into_pyobject(py)?.into_any(),
            Value::Int(None, v) => v.into_pyobject(py)?.into_any(),
            Value::Reals(v) => PyArray1::from_vec(py, v).into_any(),
            Value::Matrix(m) => {
                let rows: Vec<Vec<f64>> =
                    m.row_iter().map(|r| r.iter().copied().collect()).collect();
                match PyArray2::from_vec2(py, &rows) {
                    Ok(a) => a.into_any(),
                    // 0 rows: from_vec2 cannot tell the columns.
                    Err(_) => PyArray1::<f64>::zeros(py, 0, false)
                        .reshape([m.nrows(), m.ncols()])?
                        .into_any(),
                }
            }
            Value::Other(s) => s.into_pyobject(py)?.into_any(),
        })
    }

    #[pymethods]
    impl ActuatorCore {
        /// M (m×m), ε and the options by name (`OPTIONS`; None: the
        /// default), each checked: an unknown name is refused (kind `choice`).
        #[new]
        #[allow(non_snake_case)]
        #[pyo3(signature = (M, eps, **options))]
        fn new(
            M: &Bound<'_, PyAny>,
            eps: &Bound<'_, PyAny>,
            options: Option<&Bound<'_, PyDict>>,
        ) -> PyResult<Self> {
            let mut given = Vec::new();
            for (key, value) in options.into_iter().flat_map(|d| d.iter()) {
                if !value.is_none() {
                    given.push((key.extract::<String>()?, read(&value)));
                }
            }
            Ok(ActuatorCore {
                params: parse(&read(M), &read(eps), &given)?,
            })
        }

        /// Number of inputs.
        #[getter]
        fn m(&self) -> usize {
            self.params.m.nrows()
        }

        /// M, eps and every option by name, defaults filled in.
        #[getter]
        fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
            let out = PyDict::new(py);
            for (name, value) in options(&self.params) {
                out.set_item(name, to_python(py, value)?)?;
            }
            Ok(out)
        }

        /// Checks this actuator against a plant of `n` states and `m` inputs
        /// and returns the sensor noise's std per state (zeros for none).
        fn for_plant<'py>(
            &self,
            py: Python<'py>,
            n: usize,
            m: usize,
        ) -> PyResult<Bound<'py, PyArray1<f64>>> {
            let noise = self.params.noise_for(n, m)?;
            Ok(PyArray1::from_vec(
                py,
                noise.map_or_else(|| vec![0.0; n], |s| s.std),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(pairs: &[(&str, Value)]) -> Vec<(String, Value)> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    }

    fn m2() -> Value {
        Value::Matrix(DMatrix::identity(2, 2) * -20.0)
    }

    fn refusal(options: &[(&str, Value)]) -> (String, InvalidKind) {
        match parse(&m2(), &Value::Real(0.1), &opts(options)) {
            Err(BomacError::InvalidArgument { name, kind }) => (name, kind),
            other => panic!("accepted {options:?}: {other:?}"),
        }
    }

    #[test]
    fn options_are_parsed_by_name_with_their_defaults() {
        let a = parse(
            &m2(),
            &Value::Int(Some(1), 1.0),
            &opts(&[
                ("u_min", Value::Real(-1.0)),
                ("u_rate", Value::Reals(vec![2.0, 3.0])),
                ("noise_std", Value::Real(0.5)),
                ("noise_seed", Value::Int(Some(7), 7.0)),
            ]),
        )
        .unwrap();
        assert_eq!(a.eps, 1.0);
        let l = a.limits.as_ref().unwrap();
        assert_eq!(l.u_min, vec![-1.0, -1.0]);
        assert_eq!(l.u_max, vec![f64::INFINITY; 2]);
        assert_eq!(l.rate, vec![2.0, 3.0]);
        assert_eq!(a.noise, Some(NoiseStd::All(0.5)));
        assert_eq!(a.noise_seed, 7);
        // Nothing given: no limits, no noise, seed 0.
        let one = Value::Matrix(DMatrix::from_element(1, 1, -1.0));
        let bare = parse(&one, &Value::Real(0.1), &[]).unwrap();
        assert_eq!(
            bare,
            ActuatorParams::new(DMatrix::from_element(1, 1, -1.0), 0.1)
        );
        let names: Vec<&str> = options(&a).iter().map(|(k, _)| *k).collect();
        assert_eq!(names[2..], *OPTIONS);
    }

    #[test]
    fn an_unknown_option_is_a_choice_of_the_known_ones() {
        let (name, kind) = refusal(&[("u_mni", Value::Real(1.0))]);
        assert_eq!(name, "actuator");
        assert_eq!(
            kind,
            InvalidKind::Choice {
                allowed: OPTIONS,
                got: "u_mni".into()
            }
        );
    }

    /// Options, the name refused and the kind.
    type Refusal = (Vec<(&'static str, Value)>, &'static str, &'static str);

    #[test]
    fn each_refusal_names_its_option_and_kind() {
        let cases: Vec<Refusal> = vec![
            (
                vec![("u_min", Value::Real(1.0)), ("u_max", Value::Real(0.0))],
                "u_min",
                "order",
            ),
            (vec![("u_rate", Value::Real(0.0))], "u_rate", "out_of_range"),
            (
                vec![("u_max", Value::Reals(vec![1.0; 3]))],
                "u_max",
                "length",
            ),
            (vec![("u_min", Value::Real(f64::NAN))], "u_min", "nan"),
            (vec![("u_min", Value::Other("str".into()))], "u_min", "type"),
            (
                vec![("noise_std", Value::Real(-0.1))],
                "noise_std",
                "negative",
            ),
            (
                vec![("noise_std", Value::Reals(vec![0.0, f64::INFINITY]))],
                "noise_std",
                "negative",
            ),
            (
                vec![("noise_seed", Value::Int(None, -1.0))],
                "noise_seed",
                "out_of_range",
            ),
            (vec![("noise_seed", Value::Real(1.5))], "noise_seed", "type"),
        ];
        for (options, want, kind) in cases {
            let (name, got) = refusal(&options);
            assert_eq!(
                (name.as_str(), got.kind_name()),
                (want, kind),
                "{options:?}"
            );
        }
        let eps = parse(&m2(), &Value::Real(0.0), &[]).unwrap_err();
        assert!(eps
            .to_string()
            .starts_with("eps: must be a finite number > 0"));
        let m = parse(&Value::Real(1.0), &Value::Real(0.1), &[]).unwrap_err();
        assert_eq!(m.to_string(), "M: must be a 2-D float64 array, got float");
    }

    #[test]
    fn the_noise_meets_the_plant_s_states() {
        let a = parse(
            &m2(),
            &Value::Real(0.1),
            &opts(&[("noise_std", Value::Real(0.5))]),
        )
        .unwrap();
        assert_eq!(a.noise_for(3, 2).unwrap().unwrap().std, vec![0.5; 3]);
        let zero = parse(
            &m2(),
            &Value::Real(0.1),
            &opts(&[("noise_std", Value::Real(0.0))]),
        )
        .unwrap();
        assert_eq!(zero.noise_for(3, 2).unwrap(), None);
        let per = parse(
            &m2(),
            &Value::Real(0.1),
            &opts(&[("noise_std", Value::Reals(vec![0.0, 0.0]))]),
        )
        .unwrap();
        assert!(per
            .noise_for(3, 2)
            .unwrap_err()
            .to_string()
            .starts_with("noise_std: expected 3"));
        assert!(a
            .noise_for(3, 3)
            .unwrap_err()
            .to_string()
            .starts_with("M: expected shape (3, 3)"));
    }
}
