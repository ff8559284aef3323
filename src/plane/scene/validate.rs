//! [`Scene::new`]: the validation of a [`SceneSpec`] into a [`Scene`], and the checks it is
//! made of (points, cameras, media, boundary loops, nesting, the media on each side).

use super::error::invalid;
use super::{
    Medium, MediumProperties, MediumSpec, Scene, SceneError, SceneSpec, Segment, SegmentSpec,
};
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::{
    contact, cross_sign, in_segment_interior, locate_in_polygon, on_segment, twice_signed_area,
    Contact, Location, Point,
};
use crate::plane::material::Material;
use crate::plane::observer::{Camera, Observer};
use crate::scalar::{format_exact, Exact};
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;

fn seg_field(i: usize) -> String {
    format!("segments[{i}]")
}

impl Scene {
    /// Validates a spec. Polygons are expanded into segments (appended after `segments`, in
    /// order) and media (appended after `media`).
    pub fn new(spec: SceneSpec) -> Result<Self, SceneError> {
        if spec.dimension != 2 {
            return Err(SceneError::Dimension {
                value: spec.dimension,
            });
        }
        // Expand polygons.
        let mut segs: Vec<(String, SegmentSpec)> = spec
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut s = s.clone();
                if s.name.is_empty() {
                    s.name = format!("s{i}");
                }
                (seg_field(i), s)
            })
            .collect();
        let mut media_specs: Vec<(String, MediumSpec)> = spec
            .media
            .iter()
            .enumerate()
            .map(|(i, m)| (format!("media[{i}]"), m.clone()))
            .collect();
        for (pi, p) in spec.polygons.iter().enumerate() {
            let field = format!("polygons[{pi}]");
            let n = p.vertices.len();
            let need = if p.closed { 3 } else { 2 };
            if n < need {
                return Err(invalid(
                    format!("{field}.vertices"),
                    format!(
                        "{n} vertices given; a {} needs at least {need}",
                        if p.closed {
                            "closed polygon"
                        } else {
                            "polyline"
                        }
                    ),
                ));
            }
            let edges = if p.closed { n } else { n - 1 };
            let mut names = Vec::new();
            for k in 0..edges {
                let name = format!("{}.{k}", p.name);
                names.push(name.clone());
                segs.push((
                    format!("{field}.vertices[{k}]"),
                    SegmentSpec::new(
                        &name,
                        p.vertices[k].clone(),
                        p.vertices[(k + 1) % n].clone(),
                        p.material.clone(),
                    ),
                ));
            }
            if let Some(props) = &p.medium {
                if !p.closed {
                    return Err(invalid(
                        format!("{field}.medium"),
                        "an open polyline has no interior; set \"closed\": true or drop \"medium\"",
                    ));
                }
                media_specs.push((
                    field.clone(),
                    MediumSpec {
                        name: p.name.clone(),
                        properties: props.clone(),
                        boundary: names,
                    },
                ));
            }
        }
        check_properties("ambient", &spec.ambient)?;

        // Segments: names, lengths, materials.
        let mut by_name = std::collections::HashMap::new();
        for (i, (field, s)) in segs.iter().enumerate() {
            if let Some(&j) = by_name.get(&s.name) {
                let other: &(String, SegmentSpec) = &segs[j];
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name: s.name.clone(),
                    other: other.0.clone(),
                });
            }
            by_name.insert(s.name.clone(), i);
            if s.from == s.to {
                return Err(SceneError::ZeroLength {
                    field: field.clone(),
                    point: s.from.to_string(),
                });
            }
            s.material
                .check()
                .map_err(|(f, why)| invalid(format!("{field}.material.{f}"), why))?;
        }
        // Pairwise: no overlaps, no crossings.
        for i in 0..segs.len() {
            for j in i + 1..segs.len() {
                let (fi, si) = &segs[i];
                let (fj, sj) = &segs[j];
                match contact(&si.from, &si.to, &sj.from, &sj.to) {
                    Contact::Overlap => {
                        return Err(SceneError::Overlap {
                            field: format!("{fi} ({:?})", si.name),
                            other: format!("{fj} ({:?})", sj.name),
                        })
                    }
                    Contact::Proper(p) => {
                        return Err(SceneError::Crossing {
                            field: format!("{fi} ({:?})", si.name),
                            other: format!("{fj} ({:?})", sj.name),
                            point: p.to_string(),
                        })
                    }
                    _ => {}
                }
            }
        }

        // Media.
        let mut media = vec![Medium {
            name: "ambient".into(),
            properties: spec.ambient.clone(),
            boundary: Vec::new(),
            vertices: Vec::new(),
            twice_area: Exact::zero(),
        }];
        let mut medium_names = std::collections::HashMap::new();
        medium_names.insert("ambient".to_string(), "the ambient medium".to_string());
        for (field, m) in &media_specs {
            if let Some(other) = medium_names.get(&m.name) {
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name: m.name.clone(),
                    other: other.clone(),
                });
            }
            medium_names.insert(m.name.clone(), field.clone());
            check_properties(field, &m.properties)?;
            let mut ids = Vec::new();
            for (k, name) in m.boundary.iter().enumerate() {
                let id = *by_name
                    .get(name)
                    .ok_or_else(|| SceneError::UnknownSegment {
                        field: format!("{field}.boundary[{k}]"),
                        name: name.clone(),
                    })?;
                if ids.contains(&id) {
                    return Err(SceneError::DuplicateName {
                        field: format!("{field}.boundary[{k}]"),
                        name: name.clone(),
                        other: "an earlier entry of the same boundary".into(),
                    });
                }
                ids.push(id);
            }
            let vertices = boundary_loop(field, &m.name, &ids, &segs)?;
            let twice_area = twice_signed_area(&vertices).abs();
            media.push(Medium {
                name: m.name.clone(),
                properties: m.properties.clone(),
                boundary: ids,
                vertices,
                twice_area,
            });
        }
        check_nesting(&media, &media_specs, &segs)?;

        // Side media of every segment.
        let mut segments = Vec::with_capacity(segs.len());
        for (i, (field, s)) in segs.iter().enumerate() {
            let (front, back) = side_media(i, field, s, &segs, &media)?;
            let dir = &s.to - &s.from;
            let normal = dir.perp();
            let seg = Segment {
                name: s.name.clone(),
                a: s.from.clone(),
                b: s.to.clone(),
                material: s.material.clone(),
                front_medium: front,
                back_medium: back,
                dir,
                normal,
            };
            if matches!(seg.material, Material::Dielectric) && front == back {
                return Err(SceneError::DielectricWithoutMedia {
                    field: field.clone(),
                    name: s.name.clone(),
                    medium: media[front].name.clone(),
                });
            }
            let (nf, nb) = (
                &media[front].properties.index,
                &media[back].properties.index,
            );
            if seg.material.passes_straight() && nf != nb {
                return Err(SceneError::IndexJump {
                    field: field.clone(),
                    name: s.name.clone(),
                    material: seg.material.tag(),
                    front: format_exact(nf),
                    back: format_exact(nb),
                });
            }
            segments.push(seg);
        }

        let index_points = media
            .iter()
            .map(|m| Point::new(m.properties.index.clone(), Exact::zero()))
            .collect();
        let mut scene = Scene {
            spec,
            segments,
            media,
            emitter_media: Vec::new(),
            observer_media: Vec::new(),
            index_points,
            trace_cache: super::TraceCache::default(),
        };
        scene.trace_cache = super::TraceCache::of(&scene.segments, &scene.media);
        scene.check_points()?;
        Ok(scene)
    }

    fn point_checks(&self, field: &str, p: &Point) -> Result<usize, SceneError> {
        for s in &self.segments {
            if on_segment(p, &s.a, &s.b) {
                return Err(SceneError::OnSegment {
                    field: field.to_string(),
                    point: p.to_string(),
                    segment: s.name.clone(),
                });
            }
        }
        Ok(self.medium_at(p).unwrap_or(0))
    }

    fn check_points(&mut self) -> Result<(), SceneError> {
        let mut points: Vec<(String, Point)> = Vec::new();
        let mut names = std::collections::HashMap::new();
        for (i, e) in self.spec.emitters.iter().enumerate() {
            let field = format!("emitters[{i}]");
            if e.energy.is_negative() {
                return Err(invalid(
                    format!("{field}.energy"),
                    format!("{} is negative; it must be ≥ 0", format_exact(&e.energy)),
                ));
            }
            if !e.name.is_empty() {
                if let Some(other) = names.insert(e.name.clone(), field.clone()) {
                    return Err(SceneError::DuplicateName {
                        field: format!("{field}.name"),
                        name: e.name.clone(),
                        other,
                    });
                }
            }
            let medium = match &e.shape {
                EmitterShape::Point { position } => {
                    self.point_checks(&format!("{field}.position"), position)?
                }
                EmitterShape::Cone { position, from, to } => {
                    for (n, d) in [("from", from), ("to", to)] {
                        if d.is_zero() {
                            return Err(invalid(
                                format!("{field}.{n}"),
                                "(0, 0) is not a direction",
                            ));
                        }
                    }
                    if cross_sign(from, to) == Ordering::Equal
                        && crate::plane::geometry::dot_sign(from, to) == Ordering::Greater
                    {
                        return Err(invalid(
                            format!("{field}.to"),
                            format!(
                                "{to} points the same way as \"from\" {from}: the cone is empty (use a point emitter for a full turn)"
                            ),
                        ));
                    }
                    self.point_checks(&format!("{field}.position"), position)?
                }
                EmitterShape::Collimated {
                    from,
                    to,
                    direction,
                } => {
                    if from == to {
                        return Err(SceneError::ZeroLength {
                            field: format!("{field} (source segment)"),
                            point: from.to_string(),
                        });
                    }
                    if direction.is_zero() {
                        return Err(invalid(
                            format!("{field}.direction"),
                            "(0, 0) is not a direction",
                        ));
                    }
                    if cross_sign(&(to - from), direction) == Ordering::Equal {
                        return Err(invalid(
                            format!("{field}.direction"),
                            format!("{direction} is parallel to the source segment; a collimated beam must leave its source segment"),
                        ));
                    }
                    for s in &self.segments {
                        if contact(from, to, &s.a, &s.b) != Contact::Disjoint {
                            return Err(SceneError::OnSegment {
                                field: format!("{field} (source segment {from}–{to})"),
                                point: "the source segment".into(),
                                segment: s.name.clone(),
                            });
                        }
                    }
                    self.point_checks(&format!("{field}.from"), from)?
                }
            };
            self.emitter_media.push(medium);
            points.push((field, e.anchor().clone()));
        }
        for (i, o) in self.spec.observers.iter().enumerate() {
            let field = format!("observers[{i}]");
            let name = if o.name().is_empty() {
                format!("o{i}")
            } else {
                o.name().to_string()
            };
            if let Some(other) = names.insert(name.clone(), field.clone()) {
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name,
                    other,
                });
            }
            let p = o.position();
            let medium = self.point_checks(&format!("{field}.position"), p)?;
            for (other, q) in &points {
                if q == p {
                    return Err(SceneError::Coincident {
                        field: format!("{field}.position"),
                        point: p.to_string(),
                        other: other.clone(),
                    });
                }
            }
            for (k, e) in self.spec.emitters.iter().enumerate() {
                if let EmitterShape::Collimated { from, to, .. } = &e.shape {
                    if on_segment(p, from, to) {
                        return Err(SceneError::Coincident {
                            field: format!("{field}.position"),
                            point: p.to_string(),
                            other: format!("the source segment of emitters[{k}]"),
                        });
                    }
                }
            }
            match o {
                Observer::Point(po) => {
                    if let Some(n) = &po.normal {
                        if n.is_zero() {
                            return Err(invalid(
                                format!("{field}.normal"),
                                "(0, 0) is not a direction",
                            ));
                        }
                    } else if po.definition != crate::plane::observer::Definition::Fluence {
                        return Err(invalid(
                            format!("{field}.normal"),
                            format!(
                                "missing; a {} observer needs a normal (or use \"definition\": \"fluence\")",
                                po.definition.name()
                            ),
                        ));
                    }
                    for (k, s) in po.sectors.iter().enumerate() {
                        let f = format!("{field}.sectors[{k}]");
                        if s.from.is_zero() || s.to.is_zero() {
                            return Err(invalid(
                                f,
                                "a sector edge is (0, 0), which is not a direction",
                            ));
                        }
                        if s.value.is_negative() {
                            return Err(invalid(
                                format!("{f}.value"),
                                format!("{} is negative; it must be ≥ 0", format_exact(&s.value)),
                            ));
                        }
                    }
                }
                Observer::Camera(c) => check_camera(&field, c)?,
            }
            self.observer_media.push(medium);
            points.push((field, p.clone()));
        }
        Ok(())
    }
}

fn check_camera(field: &str, c: &Camera) -> Result<(), SceneError> {
    if c.look.is_zero() {
        return Err(invalid(
            format!("{field}.look"),
            "(0, 0) is not a direction",
        ));
    }
    if c.pixels == 0 || c.pixels > 1 << 20 {
        return Err(invalid(
            format!("{field}.pixels"),
            format!("{} is not in 1..=1048576", c.pixels),
        ));
    }
    if !c.tan_half_fov.is_positive() {
        return Err(invalid(
            format!("{field}.tan_half_fov"),
            format!("{} is not positive", format_exact(&c.tan_half_fov)),
        ));
    }
    Ok(())
}

fn check_properties(field: &str, m: &MediumProperties) -> Result<(), SceneError> {
    if !m.index.is_positive() {
        return Err(invalid(
            format!("{field}.index"),
            format!(
                "refractive index {} is not positive; it must be > 0",
                format_exact(&m.index)
            ),
        ));
    }
    if m.absorption.is_negative() {
        return Err(invalid(
            format!("{field}.absorption"),
            format!(
                "{} is negative; it must be ≥ 0",
                format_exact(&m.absorption)
            ),
        ));
    }
    Ok(())
}

/// Orders the boundary segments of a medium into a closed simple loop of vertices.
fn boundary_loop(
    field: &str,
    name: &str,
    ids: &[usize],
    segs: &[(String, SegmentSpec)],
) -> Result<Vec<Point>, SceneError> {
    let unclosed = |why: String| SceneError::UnclosedMedium {
        field: format!("{field}.boundary"),
        name: name.to_string(),
        why,
    };
    if ids.len() < 3 {
        return Err(unclosed(format!(
            "{} boundary segment(s) cannot enclose a region; a closed loop needs at least 3",
            ids.len()
        )));
    }
    // Degree of every vertex.
    let mut ends: Vec<(Point, Vec<usize>)> = Vec::new();
    for &id in ids {
        for p in [&segs[id].1.from, &segs[id].1.to] {
            match ends.iter_mut().find(|(q, _)| q == p) {
                Some((_, list)) => list.push(id),
                None => ends.push((p.clone(), vec![id])),
            }
        }
    }
    for (p, list) in &ends {
        if list.len() != 2 {
            return Err(unclosed(format!(
                "{} of its boundary segments end at {p}; in a closed loop exactly 2 meet at every vertex",
                list.len()
            )));
        }
    }
    // Walk the loop.
    let start = ids[0];
    let mut vertices = vec![segs[start].1.from.clone()];
    let mut current = segs[start].1.to.clone();
    let mut prev = start;
    let mut visited = 1;
    while current != vertices[0] {
        vertices.push(current.clone());
        let (_, list) = ends
            .iter()
            .find(|(q, _)| *q == current)
            .expect("vertex listed");
        let next = if list[0] == prev { list[1] } else { list[0] };
        let s = &segs[next].1;
        current = if s.from == current {
            s.to.clone()
        } else {
            s.from.clone()
        };
        prev = next;
        visited += 1;
        if visited > ids.len() {
            break;
        }
    }
    if visited != ids.len() {
        return Err(unclosed(format!(
            "its boundary splits into more than one loop (the loop through {} has {visited} of the {} segments)",
            vertices[0],
            ids.len()
        )));
    }
    // A simple loop: no vertex inside another boundary edge.
    for v in &vertices {
        for &id in ids {
            let s = &segs[id].1;
            if in_segment_interior(v, &s.from, &s.to) {
                return Err(unclosed(format!(
                    "the loop touches itself: vertex {v} lies inside its boundary segment {:?}",
                    s.name
                )));
            }
        }
    }
    Ok(vertices)
}

/// Midpoints of the pieces of `[a, b]` cut at the given points (those strictly inside it).
fn piece_midpoints(a: &Point, b: &Point, cuts: &[&Point]) -> Vec<Point> {
    let d = b - a;
    let len2 = d.norm2();
    let mut ts: Vec<Exact> = cuts
        .iter()
        .filter(|p| in_segment_interior(p, a, b))
        .map(|p| Point::dot(&(*p - a), &d) / &len2)
        .collect();
    ts.push(Exact::zero());
    ts.push(Exact::one());
    ts.sort();
    ts.dedup();
    ts.windows(2)
        .map(|w| Point::lerp(a, b, &((&w[0] + &w[1]) / Exact::from_integer(2.into()))))
        .collect()
}

/// Whether the interior of medium `m` lies on the front of its boundary segment `id`.
fn interior_on_front(m: &Medium, id: usize, segs: &[(String, SegmentSpec)]) -> bool {
    let s = &segs[id].1;
    let n = m.vertices.len();
    let forward = (0..n).any(|k| m.vertices[k] == s.from && m.vertices[(k + 1) % n] == s.to);
    let ccw = twice_signed_area(&m.vertices).is_positive();
    forward == ccw
}

fn check_nesting(
    media: &[Medium],
    specs: &[(String, MediumSpec)],
    segs: &[(String, SegmentSpec)],
) -> Result<(), SceneError> {
    for p in 1..media.len() {
        for q in 1..media.len() {
            if p == q {
                continue;
            }
            let (mp, mq) = (&media[p], &media[q]);
            let (mut inside, mut outside, mut shared) = (false, false, 0usize);
            for &e in &mq.boundary {
                if mp.boundary.contains(&e) {
                    shared += 1;
                    if interior_on_front(mp, e, segs) == interior_on_front(mq, e, segs) {
                        inside = true;
                    } else {
                        outside = true;
                    }
                    continue;
                }
                let s = &segs[e].1;
                let cuts: Vec<&Point> = mp.vertices.iter().collect();
                for m in piece_midpoints(&s.from, &s.to, &cuts) {
                    match locate_in_polygon(&m, &mp.vertices) {
                        Location::Inside => inside = true,
                        Location::Outside => outside = true,
                        Location::Boundary => {}
                    }
                }
            }
            if shared == mq.boundary.len() && shared == mp.boundary.len() {
                return Err(SceneError::DuplicateName {
                    field: format!("{}.boundary", specs[q - 1].0),
                    name: mq.name.clone(),
                    other: format!("medium {:?}, which has the same boundary", mp.name),
                });
            }
            if inside && outside {
                return Err(SceneError::MediaOverlap {
                    field: specs[q - 1].0.clone(),
                    name: mq.name.clone(),
                    other: mp.name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// The media on the front and back of segment `i`, constant along its length.
fn side_media(
    i: usize,
    field: &str,
    s: &SegmentSpec,
    segs: &[(String, SegmentSpec)],
    media: &[Medium],
) -> Result<(usize, usize), SceneError> {
    let cuts: Vec<&Point> = media.iter().flat_map(|m| m.vertices.iter()).collect();
    let mids = piece_midpoints(&s.from, &s.to, &cuts);
    let mut result: Option<((usize, usize), Point)> = None;
    for m in mids {
        let mut best = [None::<usize>, None::<usize>];
        for (k, med) in media.iter().enumerate().skip(1) {
            let sides = if med.boundary.contains(&i) {
                let front = interior_on_front(med, i, segs);
                [front, !front]
            } else {
                let inside = locate_in_polygon(&m, &med.vertices) == Location::Inside;
                [inside, inside]
            };
            for side in 0..2 {
                if sides[side]
                    && best[side].is_none_or(|b: usize| med.twice_area < media[b].twice_area)
                {
                    best[side] = Some(k);
                }
            }
        }
        let here = (best[0].unwrap_or(0), best[1].unwrap_or(0));
        match &result {
            None => result = Some((here, m)),
            Some((prev, at)) if *prev != here => {
                let (side, a, b) = if prev.0 != here.0 {
                    ("front", prev.0, here.0)
                } else {
                    ("back", prev.1, here.1)
                };
                return Err(SceneError::MixedSide {
                    field: field.to_string(),
                    name: s.name.clone(),
                    side,
                    first: media[a].name.clone(),
                    at_first: at.to_string(),
                    second: media[b].name.clone(),
                    at_second: m.to_string(),
                });
            }
            _ => {}
        }
    }
    Ok(result.map(|(r, _)| r).unwrap_or((0, 0)))
}
