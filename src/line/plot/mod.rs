//! Figures of line worlds, after the seed's 1D "Supporting Figures":
//!
//! - [`plot_world`]: a diagram of a 1D world;
//! - [`plot_wavefront_tree`]: the wavefront tree as a space–time lattice diagram;
//! - [`plot_wavefront_tree_abstract`]: the wavefront tree as boxes in generations;
//! - [`plot_streak`]: a streak image (position × time heat map) of the light in flight;
//! - [`plot_spectral_streak`]: a spectral streak image (wavelength × time) and the colour of
//!   the time-resolved spectrum.
//!
//! They share the backends, fonts and labels of [`crate::plot`].

mod spectral;
mod streak;
mod tree;
mod world;

pub use spectral::plot_spectral_streak;
pub use streak::plot_streak;
pub use tree::{plot_wavefront_tree, plot_wavefront_tree_abstract};
pub use world::plot_world;
