//! Diffuse (Lambertian) transport in 2D: the exact single-bounce response of a Lambertian
//! segment as a continuous term of the shared response.
//!
//! # The single bounce (REFERENCE §5)
//!
//! A point source a of intensity I (per radian), a Lambertian segment x(s) = p0 + s·(p1 − p0),
//! s ∈ [0, 1], of albedo ρ (BRDF ρ/2 in flatland) or diffuse transmittance τ, and an
//! observer b with weighting W(ω) (its [`Definition`](crate::plane::Definition), sectors,
//! or a camera pixel's window). Light leaving at t = 0 reaches b by way of x(s) after the
//! optical path length L(s) = n_a|x − a| + n_b|x − b|; per unit s it brings
//!
//! g(s) = (k/2) · I cos θin / r_a · cos θout · W(ω) / r_b · |p1 − p0|   (k = ρ or τ).
//!
//! The response is the density h(t) = Σᵢ g(sᵢ)/|dL/ds(sᵢ)| over the roots of L(sᵢ) = t: the
//! points where the ellipse with foci a and b (of "radius" t) meets the segment.
//!
//! - L is convex in s (a sum of distances to fixed points along a line), so each visible
//!   piece of the segment splits at its Fermat (specular) point s* into at most two monotone
//!   parts. Where s* is inside a piece, dL/ds = 0 there and h has an integrable 1/√(t − t*)
//!   singularity ([`BreakpointKind::Singularity`](crate::response::BreakpointKind)).
//! - The ends of the pieces (segment ends, visibility cuts, cone and pixel window edges,
//!   sector edges, a one-sided meter's horizon) make h jump.
//! - The cuts are **exact**: each is where a line through a, b or an occluder's endpoint (in
//!   rational directions) meets the segment's line, a rational parameter; every sub-interval
//!   between cuts is classified at its exact rational midpoint (unoccluded from the source
//!   and from the observer, inside the windows), so partial occlusion is exact. The pieces'
//!   ends are those rationals rounded to `f64`.
//!
//! # Binning without sampling h
//!
//! A sensor reads [`ContinuousTerm::mass_in`](crate::response::ContinuousTerm::mass_in):
//!
//! - with a Dirac kernel, ∫ g(s) ds over the s where L(s) ∈ [a, b); on each monotone part the
//!   limits are the roots of L(s) = a and L(s) = b (safeguarded Newton inside a bracket, to a
//!   few ulps), and the integral is adaptive Gauss–Kronrod over s, where g is smooth — the
//!   1/√ onset in t is only the Jacobian of s ↦ L(s), so it never has to be sampled;
//! - with a box, Gaussian or other kernel of cumulative F, ∫ g(s)·[F(b − L(s)) − F(a − L(s))] ds
//!   over the s where it is not zero, with the kernel's support ends as breakpoints.
//!
//! The stated error of each window is the sum of the Gauss–Kronrod estimates (relative
//! tolerance 10⁻¹¹, [`crate::numerics::quadrature`]) and 8ε·(g at the root limits) for the
//! roots. The term's total mass (its time integral) is ∫ g ds over the visible pieces: the
//! steady-state single-bounce reading.
//!
//! # What is and is not computed
//!
//! [`single_bounce_terms`] (and [`single_bounce_chains`] with explicit [`ChainOptions`])
//! builds the terms of a scene for point and cone emitters: each Lambertian segment lit
//! directly (bounce count 1) or through chains of specular reflections (mirrors, thin
//! sheets' reflections), and seen directly or through such chains.
//!
//! - **Before the bounce**: the emitter's image in the chain's mirrors, in order, is the
//!   virtual source (images of images for two reflections and more).
//! - **After the bounce**: the observer's image in the chain's mirrors, taken from the
//!   observer outwards, is the virtual observer; the meter's normal and its windows (sectors,
//!   horizon, pixel edges) are mapped into the unfolded frame with it, and the reading's
//!   direction is the real one at the observer.
//! - The term is the single bounce between the two images, with coefficient k·ΠR, so L(s)
//!   is the unfolded (optical) path length and g(s) the unfolded spreading.
//! - **Windows composed, exactly**: the cuts on the segment are the lines from each image
//!   through the unfolded images of every segment end, and of every point where a segment's
//!   line meets a chain mirror's line, leg by leg, plus the emitter's cone edges and the
//!   observer's window edges unfolded; each sub-interval is classified at its exact rational
//!   midpoint by unwinding the real path (each mirror hit inside, in order, nothing
//!   occluding: the corner-reflector pitfall of REFERENCE §12 is a chain that fails this).
//! - **Thin sheets on a leg**: a leg that crosses a thin sheet (same medium on both sides)
//!   carries its transmittance T as a piece factor, and the crossing counts as a bounce
//!   (the terms are split by bounce count).
//! - **Dielectric boundaries**: a Fresnel reflection is a chain step like a mirror's, with
//!   the unpolarised reflectance R(θ) of the unfolded ray's angle as a factor of g(s)
//!   ([`FresnelReflection`]; total past the critical angle, a kink of h, where the pieces
//!   split). One refraction on either leg or on both (the other leg straight) bends the leg
//!   at the vertex that solves Snell's law for each s ([`Refraction`]): L(s) stays convex,
//!   and g(s) carries the Fresnel transmittance, the ray-tube spreading and, on the
//!   observer's leg, the factor n_b/n_x (basic radiance L/n is conserved in flatland). Its
//!   windows are `f64` cuts (module `refracted`).
//! - Limits: at most [`ChainOptions::max_reflections`] reflections around one bounce
//!   (default [`DEFAULT_MAX_REFLECTIONS`]), and bounce counts within the render's bounce
//!   budget; chains are pruned by a conservative `f64` window test that never decides a
//!   result.
//!
//! Not computed (and listed in [`SingleBounceSet::omitted`], which renders report in their
//! [`Stop::omitted`](crate::transport::Stop::omitted)): collimated emitters on diffuse
//! segments; chains beyond the reflection limit; two or more refractions on one leg (a slab),
//! or a refraction and a specular reflection around the same bounce (treated as blocked);
//! legs through a thin sheet between media of
//! different absorption. Two or more diffuse bounces are not single-bounce terms: they are the layers of
//! [`diffuse_layers`], a transient panel radiosity. The
//! specular tracer books what reaches a Lambertian segment to the ledger's diffuse hand-off
//! account ([`EnergyLedger::diffused`](crate::transport::EnergyLedger::diffused)).

mod build;
mod flat;
mod images;
mod layer;
pub mod multi;
pub mod nested;
mod refracted;
mod single;

pub use build::{
    single_bounce_chains, single_bounce_terms, ChainOptions, DiffuseError, SingleBounceSet,
    DEFAULT_MAX_REFLECTIONS,
};
pub use layer::LayerTerm;
pub use multi::{
    diffuse_layers, DiffuseLayers, DiffuseLedger, Layer, LayerOptions, LayerStop, Level, Tail,
};
pub use nested::{two_bounce_layer, NestedLayer, NestedOptions, NestedStop};
pub use single::{FresnelReflection, Meter, Piece, Refraction, SingleBounce};
