//! Time-domain analyses of the modal system: RK4 runs read by their zero
//! crossings and extrema.
//!
//! ```text
//! frequency   ω from 2·periods + 1 zero crossings of one coordinate (cubic Hermite in the step)
//! point       a frequency–amplitude point: ω_NL / ω_L at A/h and p∞  (seed Eq. 22–23)
//! lco         a limit cycle by simulation until its envelope settles
//! ```
//!
//! Each file imports only from those above it in this list, and from
//! [`super::orbits`] and [`super::model`].

pub mod frequency;
pub mod lco;
pub mod point;
