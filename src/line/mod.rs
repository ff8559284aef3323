//! The 1D model: the seed's line world and everything that is specific to it.
//!
//! - [`world`]: interfaces (points on the line), media (the cells between them), emitters
//!   and observers; the JSON world format.
//! - [`propagate`]: the seed's `Propagate` in 1D, precomputed hops across the cells.
//! - the engine (private): `Scatter` and the Neumann series R* = Σ Gᵏ R0 in time order, with
//!   merging on exact integer ticks of the world's time quantum; [`render`] runs it.
//! - [`wavefront`]: the explicit, unmerged wavefront tree, and an unmerged path-by-path
//!   renderer used as an independent check.
//! - [`steady`]: the exact steady state (Id − G) R* = R0.
//! - [`closed_form`]: the whole infinite series as an exact rational generating function
//!   P(z)/Q(z) over the time quantum: any term in O(log n), the recurrence as a second
//!   engine, exact tails, the certified dominant pole, the printed closed form.
//! - [`motion`]: interfaces moving at constant velocities, with exact meeting times,
//!   Doppler factors and the work of the moving interfaces in the ledger.
//! - [`spectral`]: wavelength-dependent worlds (dispersion: delays from the group index,
//!   Fresnel from the phase index), rendered per wavelength by the exact engine.
//! - [`plot`]: figures of line worlds (world diagram, wavefront trees, light in flight).
//!
//! What is not 1D-specific (budgets, the ledger, the response types, the sensor, the inverse
//! problems) lives outside this module and reads only the shared types.

pub mod closed_form;
mod engine;
pub mod motion;
pub mod plot;
pub mod propagate;
pub mod spectral;
pub mod steady;
pub mod wavefront;
pub mod world;

pub use propagate::Direction;
pub use steady::{steady_state, SteadyError, SteadyState};
pub use wavefront::{
    unmerged_render, wavefront_tree, wavefront_tree_within, WavefrontEvent, WavefrontNode,
    WavefrontTree,
};
pub use world::{
    fresnel_normal, Coefficients, Emitter, Interface, InterfaceKind, Medium, Observer,
    ScatteringKernel, World, WorldError, WorldSpec,
};

use crate::scalar::{Exact, Scalar};
use crate::transport::{check_budget, Budget, Render, Renderer, TransportError};

impl Renderer for World {
    type Time = Exact;

    fn name(&self) -> &str {
        World::name(self)
    }

    fn render_exact(&self, budget: &Budget) -> Result<Render<Exact, Exact>, TransportError> {
        render(self, budget)
    }

    fn render_f64(&self, budget: &Budget) -> Result<Render<Exact, f64>, TransportError> {
        render(self, budget)
    }
}

/// Renders the TPRF of every observer of `world`: the Neumann series summed in time order,
/// with merging, until a budget binds.
///
/// Times are tracked as exact integer multiples of the world's time quantum, in `i64` with
/// checked arithmetic; if a time would overflow, the run is repeated with arbitrary-precision
/// ticks (the result is the same, only slower).
///
/// # Example
/// The seed's two-wall world (REFERENCE.md §2): walls at ±1 with R = 1/2, a pulse at 0, an
/// observer at 1/2 reading right-travelling light sees 1, 1/2, 1/4, … at 1/2, 5/2, 9/2, ….
/// ```
/// use tprf::{Budget, Exact, parse_exact as q};
/// use tprf::line::{render, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let r = render::<Exact>(&world, &Budget::new().with_horizon(q("9")?)).unwrap();
/// let train = r.tprfs[0].terms.train();
/// let times: Vec<String> = train.terms().iter().map(|t| tprf::format_exact(&t.time)).collect();
/// assert_eq!(times, ["1/2", "5/2", "9/2", "13/2", "17/2"]);
/// assert_eq!(train.terms()[2].weight, q("1/4")?);
/// assert!(r.ledger.imbalance() == Exact::from_integer(0.into())); // exact balance
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn render<S: Scalar>(
    world: &World,
    budget: &Budget,
) -> Result<Render<Exact, S>, TransportError> {
    check_budget(budget)?;
    Ok(engine::render(world, budget))
}
