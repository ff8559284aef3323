//! The report of a 2D render: the shared `tprf-render/2` format ([`RenderReport`]), with
//! each observer's definition (what its reading means, REFERENCE §12) and the ledger's
//! stated error bound filled in.

use super::render::PlaneRender;
use super::scene::Scene;
use crate::io::{RenderReport, ReportError};
use crate::transport::Budget;

/// The `tprf-render/2` report of `render`, a render of `scene` under `budget`: one entry per
/// point observer and per camera pixel, each naming its definition
/// (`"cosine: one-sided cosine meter: …"`); the ledger with its certified error bound.
///
/// # Example
/// ```
/// use tprf::plane::*;
/// let scene = SceneSpec::new("wall")
///     .segment(SegmentSpec::new("wall", Point::new_i(-5, 3), Point::new_i(5, 3), Material::mirror(tprf::scalar::ratio(1, 2))))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(1, 0))))
///     .build().unwrap();
/// let budget = tprf::Budget::new().with_max_bounces(1);
/// let r = render(&scene, &RenderOptions::new(budget.clone())).unwrap();
/// let report = report::render_report(&scene, &budget, &r).unwrap();
/// assert_eq!((report.format.as_str(), report.dimension), ("tprf-render/2", 2));
/// assert!(report.observers[0].definition.as_deref().unwrap().starts_with("fluence"));
/// // Direct light at distance 1, then the mirror image (0, 6) at distance √37.
/// assert_eq!(report.observers[0].terms[0].time.exact.as_deref(), Some("1"));
/// assert_eq!(report.observers[0].terms[1].time.exact.as_deref(), Some("sqrt(37)"));
/// // The report reads back as it was written.
/// assert_eq!(tprf::io::RenderReport::from_json(&report.to_json()).unwrap(), report);
/// ```
pub fn render_report(
    scene: &Scene,
    budget: &Budget,
    render: &PlaneRender,
) -> Result<RenderReport, ReportError> {
    let mut report = RenderReport::new(scene.name(), budget, &render.render, None)?;
    for (entry, &k) in report.observers.iter_mut().zip(&render.observer_of) {
        if let Some(o) = scene.observers().get(k) {
            let d = o.definition();
            let what = match o {
                super::Observer::Point(_) => d.describe().to_string(),
                super::Observer::Camera(_) => format!(
                    "{}, at the pinhole facing the optical axis, over the pixel's angular window",
                    d.describe()
                ),
            };
            entry.definition = Some(format!("{}: {what}", d.name()));
        }
    }
    report.ledger.error_bound = Some(render.error_bound());
    Ok(report)
}
