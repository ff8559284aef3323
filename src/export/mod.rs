//! Exact references for other renderers: a scene in their format beside the exact answer it
//! must converge to.
//!
//! - [`mitsuba`]: a 1D layered world as a 3D stack of infinite slabs seen at normal incidence,
//!   for mitransient (transient Mitsuba 3): the scene (XML, or a tree for `mi.load_dict`), the
//!   exact expected histogram, and the Monte Carlo variance model to compare a render with.
//!
//! `tprf export mitsuba WORLD.json --bins …` and the Python `tprf.mitsuba` module are built on
//! this module.

pub mod mitsuba;
