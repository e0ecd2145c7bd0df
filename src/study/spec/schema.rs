//! The TOML schema of a study file, as the user writes it: one
//! `deny_unknown_fields` struct per section, values still unchecked
//! (validation turns them into the typed options of [`super::Study`]), and
//! the list of every accepted key, read from these structs.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};

use super::{Analysis, NonlinearModel, PistonModel};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StudyFile {
    pub(super) name: String,
    pub(super) analysis: Analysis,
    pub(super) shell: ShellSection,
    pub(super) flow: Option<FlowSection>,
    pub(super) grid: GridSection,
    pub(super) flutter: Option<FlutterSection>,
    pub(super) nonlinear: Option<NonlinearSection>,
    pub(super) imperfection: Option<ImperfectionSection>,
    /// `"in-lbf-s"` or `"SI"` (checked in [`Validator::study`](super::validate::Validator::study)).
    pub(super) units: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ShellSection {
    #[serde(rename = "E")]
    pub(super) e: f64,
    pub(super) nu: f64,
    pub(super) h: f64,
    #[serde(rename = "L")]
    pub(super) length: f64,
    #[serde(rename = "R")]
    pub(super) radius: f64,
    pub(super) rho: f64,
    pub(super) ends: Vec<String>,
    /// A whole number, or "auto" (mesh by tolerance); required, and named
    /// with both choices when missing.
    pub(super) elements: Option<toml::Value>,
    pub(super) mesh_tolerance: Option<f64>,
    /// One ζ, or a list per mode.
    pub(super) damping_ratio: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FlowSection {
    pub(super) a_inf: f64,
    pub(super) gamma: Option<f64>,
    pub(super) piston_order: Option<i64>,
    pub(super) piston_model: Option<PistonModel>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GridSection {
    pub(super) n: RawAxis,
    pub(super) pm: Option<RawAxis>,
    pub(super) px: Option<RawAxis>,
    pub(super) mach: Option<RawAxis>,
    pub(super) p_inf: Option<RawAxis>,
    pub(super) amplitude: Option<RawAxis>,
    /// The factor A₀/h of every `[imperfection]` amplitude.
    pub(super) imperfection: Option<RawAxis>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FlutterSection {
    pub(super) flutter_modes: Option<i64>,
    pub(super) p_inf_max: Option<f64>,
    pub(super) check_modes: Option<i64>,
    pub(super) basis_tolerance: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NonlinearSection {
    pub(super) model: Option<NonlinearModel>,
    /// `true`, `false` or `"continuation"` (checked in [`Validator::nonlinear`](super::validate::Validator::nonlinear)).
    pub(super) lco: Option<toml::Value>,
    pub(super) continuation_orbits: Option<i64>,
    pub(super) continuation_step: Option<f64>,
    pub(super) continuation_p_min: Option<f64>,
    pub(super) continuation_amplitude_max: Option<f64>,
    pub(super) basis_check: Option<bool>,
    pub(super) basis_tolerance: Option<f64>,
    pub(super) continuation_axisymmetric: Option<String>,
    pub(super) periodic_solver: Option<String>,
    /// A list of `"standing"`, `"travelling"` (checked in [`Validator::nonlinear`](super::validate::Validator::nonlinear)).
    pub(super) waves: Option<toml::Value>,
    pub(super) companions: Option<bool>,
    pub(super) axial_modes: Option<i64>,
    pub(super) steps_per_period: Option<i64>,
    pub(super) structure: Option<String>,
    pub(super) axisymmetric_modes: Option<i64>,
    pub(super) double_modes: Option<i64>,
    pub(super) inplane_degree: Option<i64>,
    pub(super) start: Option<String>,
}

/// `[imperfection]`: a stress-free initial radial deviation of the shell, a
/// sum of modes of the perfect shell's basis.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ImperfectionSection {
    pub(super) shapes: Vec<ShapeEntry>,
}

/// One shape `{ k, trig, m, amplitude }` of `imperfection.shapes` (checked
/// in [`Validator::imperfection`](super::validate::Validator::imperfection)).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ShapeEntry {
    /// Circumferential wave number of the shape: 0, n or 2n.
    pub(super) k: i64,
    /// `"cos"` or `"sin"` (default `"cos"`).
    pub(super) trig: Option<String>,
    /// Axial mode, 1-based (1: the family's lowest radial mode).
    pub(super) m: i64,
    /// Amplitude in units of h.
    pub(super) amplitude: f64,
}

/// Every key a study file may hold, as the parser knows it: the fields of
/// the serde schema above (`name`, `shell.E`, `nonlinear.lco`, …), read from
/// the derived deserializers themselves, so that a key added to a section
/// appears here without being listed twice. The key reference
/// (`docs/study-file.md`) is checked against this list both ways.
pub fn accepted_keys() -> Vec<String> {
    let mut keys = Vec::new();
    for &top in field_names::<StudyFile>() {
        let section = match top {
            "shell" => field_names::<ShellSection>(),
            "flow" => field_names::<FlowSection>(),
            "grid" => field_names::<GridSection>(),
            "flutter" => field_names::<FlutterSection>(),
            "nonlinear" => field_names::<NonlinearSection>(),
            "imperfection" => field_names::<ImperfectionSection>(),
            _ => {
                keys.push(top.to_string());
                continue;
            }
        };
        keys.extend(section.iter().map(|k| format!("{top}.{k}")));
    }
    keys
}

/// The field names a `#[derive(Deserialize)]` struct passes to
/// `deserialize_struct` (its renamed keys: `E`, not `e`).
fn field_names<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Names(std::cell::Cell<&'static [&'static str]>);

    impl<'de> Deserializer<'de> for &Names {
        type Error = de::value::Error;

        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            self.0.set(fields);
            Err(de::Error::custom("only the field names were wanted"))
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }

    let names = Names(std::cell::Cell::new(&[]));
    let _ = T::deserialize(&names);
    names.0.get()
}

/// A grid key as written: a number, a list, `{from, to, step}` or
/// `{from, to, count}`.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum RawAxis {
    Values(Vec<f64>),
    Step { from: f64, to: f64, step: f64 },
    Count { from: f64, to: f64, count: i64 },
}

impl<'de> Deserialize<'de> for RawAxis {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct AxisVisitor;

        impl<'de> Visitor<'de> for AxisVisitor {
            type Value = RawAxis;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number, a list of numbers, {from, to, step} or {from, to, count}")
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v]))
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v as f64]))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v as f64]))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAxis, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    values.push(v);
                }
                Ok(RawAxis::Values(values))
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawAxis, A::Error> {
                const FIELDS: &[&str] = &["from", "to", "step", "count"];
                let (mut from, mut to, mut step, mut count) = (None, None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "from" => from = Some(map.next_value::<f64>()?),
                        "to" => to = Some(map.next_value::<f64>()?),
                        "step" => step = Some(map.next_value::<f64>()?),
                        "count" => count = Some(map.next_value::<i64>()?),
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    }
                }
                let from = from.ok_or_else(|| de::Error::missing_field("from"))?;
                let to = to.ok_or_else(|| de::Error::missing_field("to"))?;
                match (step, count) {
                    (Some(step), None) => Ok(RawAxis::Step { from, to, step }),
                    (None, Some(count)) => Ok(RawAxis::Count { from, to, count }),
                    (Some(_), Some(_)) => Err(de::Error::custom(
                        "a range takes either `step` or `count`, not both",
                    )),
                    (None, None) => Err(de::Error::custom(
                        "a range {from, to} needs `step` or `count`",
                    )),
                }
            }
        }

        deserializer.deserialize_any(AxisVisitor)
    }
}
