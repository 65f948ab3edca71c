//! Sheen: inspect and repair the surface quality of triangle meshes with highlight lines.
//!
//! The crate is layered so that the dependencies point one way:
//! - [`core`]: geometry, file formats and the highlight line model. Pure computation, no GUI imports.
//! - [`render`]: wgpu pipelines and GPU buffers for meshes and polylines; knows no GUI panels.
//! - [`app`]: the eframe window, its panels, tools and background workers.
//! - [`cli`]: the headless `sheen` subcommands, thin clients of [`core`].

#[cfg(feature = "app")]
pub mod app;
pub mod cli;
pub mod core;
#[cfg(feature = "app")]
pub mod render;
