//! What a segment does to the light that reaches it.
//!
//! Each side of a segment has its own coefficients where the material allows it. The *front*
//! of a segment from `a` to `b` is the side its normal `(b − a)` turned a quarter turn
//! counter-clockwise points into (the left, walking from `a` to `b`); "from the front" means
//! light arriving from that side.

use crate::scalar::{format_exact, serde_exact, Exact};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};

/// Reflectance and transmittance for light arriving from one side.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    /// The specularly reflected fraction (for a Lambertian segment: the diffuse albedo ρ;
    /// `"albedo"` is accepted as its name in JSON).
    #[serde(with = "serde_exact", default = "zero", alias = "albedo")]
    pub reflectance: Exact,
    /// The fraction passed straight through.
    #[serde(with = "serde_exact", default = "zero")]
    pub transmittance: Exact,
}

fn zero() -> Exact {
    Exact::zero()
}

impl Coefficients {
    /// `R` and `T`.
    pub fn new(reflectance: Exact, transmittance: Exact) -> Self {
        Self {
            reflectance,
            transmittance,
        }
    }

    /// The absorbed fraction `1 − R − T`.
    pub fn absorptance(&self) -> Exact {
        Exact::one() - &self.reflectance - &self.transmittance
    }

    /// Checks `R, T ≥ 0` and `R + T ≤ 1`; the error says which and why.
    pub(crate) fn check(&self) -> Result<(), (String, String)> {
        for (name, v) in [
            ("reflectance", &self.reflectance),
            ("transmittance", &self.transmittance),
        ] {
            if v.is_negative() {
                return Err((
                    name.into(),
                    format!("{} is negative; it must be ≥ 0", format_exact(v)),
                ));
            }
        }
        let sum = &self.reflectance + &self.transmittance;
        if sum > Exact::one() {
            return Err((
                String::new(),
                format!(
                    "reflectance + transmittance = {} > 1, which would create energy; R + T must be ≤ 1",
                    format_exact(&sum)
                ),
            ));
        }
        Ok(())
    }
}

/// The material of a segment.
///
/// In JSON, tagged by `"type"`:
///
/// | JSON | meaning |
/// |---|---|
/// | `{"type": "mirror", "reflectance": "9/10"}` | specular reflectance R on both sides, the rest absorbed; or `"from_front": {"reflectance": …}, "from_back": {…}` |
/// | `{"type": "thin", "transmittance": "1/2", "reflectance": "1/4"}` | a thin sheet: T straight through, R reflected; or per side with `from_front`/`from_back` |
/// | `{"type": "dielectric"}` | the boundary between the media on its two sides: unpolarised Fresnel, Snell refraction, total internal reflection |
/// | `{"type": "black"}` | absorbs everything |
/// | `{"type": "virtual"}` | the identity: only separates cells (and media of equal index) |
/// | `{"type": "boundary"}` | the edge of the world: light that reaches it leaves |
/// | `{"type": "lambertian", "albedo": "1/2"}` | an opaque diffuse reflector of albedo ρ on both sides (BRDF ρ/2 in flatland); or `"from_front": {"albedo": …}, "from_back": {…}` |
/// | `{"type": "lambertian", "albedo": "1/4", "transmittance": "1/2"}` | a diffuse transmitter: ρ scattered back diffusely (BRDF ρ/2), τ scattered through diffusely (BTDF τ/2), per side with `from_front`/`from_back` |
///
/// A Lambertian segment has no specular part: the beam tracer books the energy it scatters
/// (ρ + τ of what arrives) to the ledger's diffuse hand-off account
/// ([`EnergyLedger::diffused`](crate::transport::EnergyLedger::diffused)) and the rest as
/// absorbed; the diffuse transport ([`super::diffuse`]) carries it on. In `from_front` /
/// `from_back`, `"albedo"` and `"reflectance"` name the same number.
///
/// Code matching on this enum outside the crate must have a catch-all arm.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawMaterial", into = "RawMaterial")]
#[non_exhaustive]
pub enum Material {
    /// A specular reflector with reflectance per side; the rest is absorbed.
    Mirror {
        /// R for light arriving from the front.
        from_front: Exact,
        /// R for light arriving from the back.
        from_back: Exact,
    },
    /// A thin transmitter: T straight through (no refraction), R specular, per side.
    Thin {
        /// For light arriving from the front.
        from_front: Coefficients,
        /// For light arriving from the back.
        from_back: Coefficients,
    },
    /// A dielectric boundary between the media on its two sides.
    Dielectric,
    /// An absorber.
    Black,
    /// The identity.
    Virtual,
    /// The world's edge: light leaves.
    Boundary,
    /// A Lambertian (diffuse) segment, per side: `reflectance` is the albedo ρ (BRDF ρ/2),
    /// `transmittance` the diffuse transmittance τ (BTDF τ/2, zero for an opaque segment);
    /// 1 − ρ − τ is absorbed.
    Lambertian {
        /// For light arriving from the front.
        from_front: Coefficients,
        /// For light arriving from the back.
        from_back: Coefficients,
    },
}

impl Material {
    /// A two-sided mirror of reflectance `r`.
    pub fn mirror(r: Exact) -> Self {
        Material::Mirror {
            from_front: r.clone(),
            from_back: r,
        }
    }

    /// A two-sided thin transmitter.
    pub fn thin(reflectance: Exact, transmittance: Exact) -> Self {
        let c = Coefficients::new(reflectance, transmittance);
        Material::Thin {
            from_front: c.clone(),
            from_back: c,
        }
    }

    /// An opaque Lambertian segment of albedo `albedo` on both sides.
    pub fn lambertian(albedo: Exact) -> Self {
        let c = Coefficients::new(albedo, Exact::zero());
        Material::Lambertian {
            from_front: c.clone(),
            from_back: c,
        }
    }

    /// A two-sided diffuse transmitter: albedo ρ back, τ through, both Lambertian.
    pub fn diffuse_transmitter(albedo: Exact, transmittance: Exact) -> Self {
        let c = Coefficients::new(albedo, transmittance);
        Material::Lambertian {
            from_front: c.clone(),
            from_back: c,
        }
    }

    /// Whether it scatters diffusely (a Lambertian segment).
    pub fn is_diffuse(&self) -> bool {
        matches!(self, Material::Lambertian { .. })
    }

    /// The diffuse albedo ρ and transmittance τ for light arriving from one side
    /// (`front = true` for the front), for Lambertian segments; `None` otherwise.
    pub fn diffuse(&self, front: bool) -> Option<&Coefficients> {
        match self {
            Material::Lambertian {
                from_front,
                from_back,
            } => Some(if front { from_front } else { from_back }),
            _ => None,
        }
    }

    /// The JSON tag, e.g. `"mirror"`.
    pub fn tag(&self) -> &'static str {
        match self {
            Material::Mirror { .. } => "mirror",
            Material::Thin { .. } => "thin",
            Material::Dielectric => "dielectric",
            Material::Black => "black",
            Material::Virtual => "virtual",
            Material::Boundary => "boundary",
            Material::Lambertian { .. } => "lambertian",
        }
    }

    /// Whether light passes straight through without refraction (so the indices on both sides
    /// must agree).
    pub fn passes_straight(&self) -> bool {
        match self {
            Material::Thin {
                from_front,
                from_back,
            }
            | Material::Lambertian {
                from_front,
                from_back,
            } => !from_front.transmittance.is_zero() || !from_back.transmittance.is_zero(),
            Material::Virtual => true,
            _ => false,
        }
    }

    /// Whether a wavefront hitting it counts as a scattering event (a bounce). Virtual segments
    /// do not scatter; every other material does.
    pub fn scatters(&self) -> bool {
        !matches!(self, Material::Virtual)
    }

    /// The fixed specular coefficients for light arriving from one side (`front = true` for
    /// the front), or `None` for dielectrics (whose coefficients depend on the angle) and
    /// boundaries (where light leaves). A Lambertian segment has no specular part (R = T = 0
    /// here; its diffuse coefficients are [`Material::diffuse`]).
    pub fn coefficients(&self, front: bool) -> Option<Coefficients> {
        let pick = |f: &Coefficients, b: &Coefficients| if front { f.clone() } else { b.clone() };
        match self {
            Material::Mirror {
                from_front,
                from_back,
            } => Some(Coefficients::new(
                if front {
                    from_front.clone()
                } else {
                    from_back.clone()
                },
                Exact::zero(),
            )),
            Material::Thin {
                from_front,
                from_back,
            } => Some(pick(from_front, from_back)),
            Material::Black | Material::Lambertian { .. } => {
                Some(Coefficients::new(Exact::zero(), Exact::zero()))
            }
            Material::Virtual => Some(Coefficients::new(Exact::zero(), Exact::one())),
            Material::Dielectric | Material::Boundary => None,
        }
    }

    pub(crate) fn check(&self) -> Result<(), (String, String)> {
        let sides: Vec<(&str, Coefficients)> = match self {
            Material::Mirror {
                from_front,
                from_back,
            } => vec![
                (
                    "from_front",
                    Coefficients::new(from_front.clone(), Exact::zero()),
                ),
                (
                    "from_back",
                    Coefficients::new(from_back.clone(), Exact::zero()),
                ),
            ],
            Material::Thin {
                from_front,
                from_back,
            } => vec![
                ("from_front", from_front.clone()),
                ("from_back", from_back.clone()),
            ],
            Material::Lambertian {
                from_front,
                from_back,
            } => {
                for (side, c) in [("from_front", from_front), ("from_back", from_back)] {
                    for (name, v) in [
                        ("albedo", &c.reflectance),
                        ("transmittance", &c.transmittance),
                    ] {
                        if v.is_negative() || *v > Exact::one() {
                            return Err((
                                format!("{side}.{name}"),
                                format!("{} is outside [0, 1]; a Lambertian {name} is a fraction of the arriving energy", format_exact(v)),
                            ));
                        }
                    }
                    let sum = &c.reflectance + &c.transmittance;
                    if sum > Exact::one() {
                        return Err((
                            side.to_string(),
                            format!(
                                "albedo + transmittance = {} > 1, which would create energy; ρ + τ must be ≤ 1",
                                format_exact(&sum)
                            ),
                        ));
                    }
                }
                vec![]
            }
            _ => vec![],
        };
        for (side, c) in sides {
            c.check().map_err(|(f, why)| {
                let field = if f.is_empty() {
                    side.to_string()
                } else {
                    format!("{side}.{f}")
                };
                (field, why)
            })?;
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum MaterialTag {
    Mirror,
    Thin,
    Dielectric,
    Black,
    Virtual,
    Boundary,
    Lambertian,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    #[serde(rename = "type")]
    tag: MaterialTag,
    #[serde(
        default,
        with = "serde_exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    reflectance: Option<Exact>,
    #[serde(
        default,
        with = "serde_exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    albedo: Option<Exact>,
    #[serde(
        default,
        with = "serde_exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    transmittance: Option<Exact>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from_front: Option<Coefficients>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from_back: Option<Coefficients>,
}

impl TryFrom<RawMaterial> for Material {
    type Error = String;
    fn try_from(mut r: RawMaterial) -> Result<Self, String> {
        if let Some(albedo) = r.albedo.take() {
            if r.tag != MaterialTag::Lambertian {
                return Err(format!(
                    "\"albedo\" is for Lambertian segments; a {} segment takes \"reflectance\"",
                    format!("{:?}", r.tag).to_lowercase()
                ));
            }
            if r.reflectance.is_some() {
                return Err(
                    "give \"albedo\" or \"reflectance\" (the same number), not both".into(),
                );
            }
            r.reflectance = Some(albedo);
        }
        let coefficient_fields = r.reflectance.is_some()
            || r.transmittance.is_some()
            || r.from_front.is_some()
            || r.from_back.is_some();
        let both = |r: &RawMaterial, kind: &str| -> Result<(Coefficients, Coefficients), String> {
            let shorthand = r.reflectance.is_some() || r.transmittance.is_some();
            let sided = r.from_front.is_some() || r.from_back.is_some();
            if shorthand && sided {
                return Err(format!(
                    "a {kind} takes either \"reflectance\"/\"transmittance\" (both sides) or \"from_front\"/\"from_back\", not both"
                ));
            }
            if sided {
                let front = r.from_front.clone().ok_or_else(|| {
                    format!("a {kind} with \"from_back\" also needs \"from_front\"")
                })?;
                let back = r.from_back.clone().unwrap_or_else(|| front.clone());
                return Ok((front, back));
            }
            let c = Coefficients::new(
                r.reflectance.clone().unwrap_or_else(Exact::zero),
                r.transmittance.clone().unwrap_or_else(Exact::zero),
            );
            Ok((c.clone(), c))
        };
        Ok(match r.tag {
            MaterialTag::Mirror => {
                if r.reflectance.is_none() && r.from_front.is_none() {
                    return Err(
                        "a mirror needs \"reflectance\" (or \"from_front\": {\"reflectance\": …})"
                            .into(),
                    );
                }
                let (f, b) = both(&r, "mirror")?;
                if !f.transmittance.is_zero() || !b.transmittance.is_zero() {
                    return Err("a mirror transmits nothing; use \"type\": \"thin\" for a partial transmitter".into());
                }
                Material::Mirror {
                    from_front: f.reflectance,
                    from_back: b.reflectance,
                }
            }
            MaterialTag::Thin => {
                let (f, b) = both(&r, "thin transmitter")?;
                Material::Thin {
                    from_front: f,
                    from_back: b,
                }
            }
            MaterialTag::Lambertian => {
                if r.reflectance.is_none() && r.from_front.is_none() {
                    return Err(
                        "a lambertian segment needs \"albedo\" (or \"from_front\": {\"albedo\": …})"
                            .into(),
                    );
                }
                let (f, b) = both(&r, "lambertian segment")?;
                Material::Lambertian {
                    from_front: f,
                    from_back: b,
                }
            }
            other => {
                if coefficient_fields {
                    return Err(format!(
                        "a {} segment takes no coefficients; remove \"reflectance\"/\"transmittance\"/\"from_front\"/\"from_back\"",
                        format!("{other:?}").to_lowercase()
                    ));
                }
                match other {
                    MaterialTag::Dielectric => Material::Dielectric,
                    MaterialTag::Black => Material::Black,
                    MaterialTag::Virtual => Material::Virtual,
                    _ => Material::Boundary,
                }
            }
        })
    }
}

impl From<Material> for RawMaterial {
    fn from(m: Material) -> Self {
        let mut raw = RawMaterial {
            tag: MaterialTag::Black,
            reflectance: None,
            albedo: None,
            transmittance: None,
            from_front: None,
            from_back: None,
        };
        match m {
            Material::Mirror {
                from_front,
                from_back,
            } => {
                raw.tag = MaterialTag::Mirror;
                if from_front == from_back {
                    raw.reflectance = Some(from_front);
                } else {
                    raw.from_front = Some(Coefficients::new(from_front, Exact::zero()));
                    raw.from_back = Some(Coefficients::new(from_back, Exact::zero()));
                }
            }
            Material::Thin {
                from_front,
                from_back,
            } => {
                raw.tag = MaterialTag::Thin;
                if from_front == from_back {
                    raw.reflectance = Some(from_front.reflectance);
                    raw.transmittance = Some(from_front.transmittance);
                } else {
                    raw.from_front = Some(from_front);
                    raw.from_back = Some(from_back);
                }
            }
            Material::Lambertian {
                from_front,
                from_back,
            } => {
                raw.tag = MaterialTag::Lambertian;
                if from_front == from_back {
                    raw.albedo = Some(from_front.reflectance);
                    if !from_front.transmittance.is_zero() {
                        raw.transmittance = Some(from_front.transmittance);
                    }
                } else {
                    raw.from_front = Some(from_front);
                    raw.from_back = Some(from_back);
                }
            }
            Material::Dielectric => raw.tag = MaterialTag::Dielectric,
            Material::Black => raw.tag = MaterialTag::Black,
            Material::Virtual => raw.tag = MaterialTag::Virtual,
            Material::Boundary => raw.tag = MaterialTag::Boundary,
        }
        raw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_forms() {
        let m: Material =
            serde_json::from_str(r#"{"type": "mirror", "reflectance": "9/10"}"#).unwrap();
        assert_eq!(m, Material::mirror(crate::scalar::ratio(9, 10)));
        let t: Material = serde_json::from_str(
            r#"{"type": "thin", "from_front": {"transmittance": "1/2"}, "from_back": {"reflectance": 1}}"#,
        )
        .unwrap();
        assert_eq!(t.coefficients(false).unwrap().reflectance, Exact::one());
        let back = serde_json::to_string(&t).unwrap();
        assert_eq!(serde_json::from_str::<Material>(&back).unwrap(), t);
        for bad in [
            r#"{"type": "mirror"}"#,
            r#"{"type": "mirror", "reflectance": 1, "transmittance": "1/2"}"#,
            r#"{"type": "dielectric", "reflectance": 1}"#,
            r#"{"type": "thin", "reflectance": 1, "from_front": {"reflectance": 1}}"#,
            r#"{"type": "glass"}"#,
        ] {
            assert!(serde_json::from_str::<Material>(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn lambertian_json_forms_and_checks() {
        use crate::scalar::ratio;
        let m: Material =
            serde_json::from_str(r#"{"type": "lambertian", "albedo": "1/2"}"#).unwrap();
        assert_eq!(m, Material::lambertian(ratio(1, 2)));
        assert!(m.is_diffuse() && !m.passes_straight());
        assert_eq!(m.diffuse(false).unwrap().reflectance, ratio(1, 2));
        // No specular part.
        assert_eq!(
            m.coefficients(true).unwrap(),
            Coefficients::new(Exact::zero(), Exact::zero())
        );
        let back = serde_json::to_string(&m).unwrap();
        assert_eq!(back, r#"{"type":"lambertian","albedo":"1/2"}"#);
        let t: Material = serde_json::from_str(
            r#"{"type": "lambertian", "from_front": {"albedo": "1/4", "transmittance": "1/2"}, "from_back": {"albedo": 1}}"#,
        )
        .unwrap();
        assert!(t.passes_straight());
        assert_eq!(t.diffuse(true).unwrap().transmittance, ratio(1, 2));
        assert_eq!(t.diffuse(false).unwrap().reflectance, Exact::one());
        let back = serde_json::to_string(&t).unwrap();
        assert_eq!(serde_json::from_str::<Material>(&back).unwrap(), t);
        let dt = Material::diffuse_transmitter(ratio(1, 4), ratio(1, 4));
        let back = serde_json::to_string(&dt).unwrap();
        assert_eq!(serde_json::from_str::<Material>(&back).unwrap(), dt);
        for bad in [
            r#"{"type": "lambertian"}"#,
            r#"{"type": "lambertian", "albedo": 1, "reflectance": 1}"#,
            r#"{"type": "mirror", "albedo": 1}"#,
            r#"{"type": "lambertian", "albedo": 1, "from_front": {"albedo": 1}}"#,
        ] {
            assert!(serde_json::from_str::<Material>(bad).is_err(), "{bad}");
        }
        // Validation names the field and the value.
        let (f, why) = Material::lambertian(ratio(3, 2)).check().unwrap_err();
        assert_eq!(f, "from_front.albedo");
        assert!(why.contains("3/2") && why.contains("[0, 1]"), "{why}");
        let (f, _) = Material::lambertian(ratio(-1, 2)).check().unwrap_err();
        assert_eq!(f, "from_front.albedo");
        let (f, why) = Material::diffuse_transmitter(ratio(3, 4), ratio(1, 2))
            .check()
            .unwrap_err();
        assert_eq!(f, "from_front");
        assert!(why.contains("5/4"), "{why}");
        assert!(Material::diffuse_transmitter(ratio(1, 2), ratio(1, 2))
            .check()
            .is_ok());
    }
}
