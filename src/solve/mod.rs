//! The flutter search in a modal basis, and meshes chosen by tolerance.

pub mod flutter;
pub mod mesh;
