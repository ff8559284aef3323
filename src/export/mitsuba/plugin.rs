//! A Mitsuba 3 scene description: plugins with typed properties, written as XML
//! (`mi.load_file`) or as the JSON tree of a `mi.load_dict` dictionary.

use serde_json::{json, Map, Value as Json};
use std::fmt::Write as _;

/// A property value of a Mitsuba plugin.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `<boolean>`.
    Bool(bool),
    /// `<integer>`.
    Integer(i64),
    /// `<float>`.
    Float(f64),
    /// `<string>`.
    String(String),
    /// `<transform>`: operations applied in order (the first to the object first).
    Transform(Vec<TransformOp>),
    /// A nested plugin.
    Object(Plugin),
}

/// One step of a `<transform>`.
#[derive(Debug, Clone, PartialEq)]
pub enum TransformOp {
    /// Scale by (x, y, z).
    Scale([f64; 3]),
    /// Rotate by `angle` degrees about `axis`.
    Rotate {
        /// The axis.
        axis: [f64; 3],
        /// The angle in degrees.
        angle: f64,
    },
    /// Translate by (x, y, z).
    Translate([f64; 3]),
    /// A camera frame at `origin` looking at `target`.
    LookAt {
        /// The eye.
        origin: [f64; 3],
        /// A point on the view axis.
        target: [f64; 3],
        /// The up direction.
        up: [f64; 3],
    },
}

/// A Mitsuba plugin: its category (`bsdf`, `shape`, …), type and properties in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Plugin {
    /// The XML tag: `scene`, `integrator`, `sensor`, `film`, `rfilter`, `sampler`, `shape`,
    /// `bsdf`, `emitter`.
    pub category: &'static str,
    /// The plugin type (`"rectangle"`, `"dielectric"`, …).
    pub kind: String,
    /// The properties, in order (nested plugins included).
    pub props: Vec<(String, Value)>,
}

impl Plugin {
    pub(super) fn new(category: &'static str, kind: &str) -> Self {
        Plugin {
            category,
            kind: kind.to_string(),
            props: Vec::new(),
        }
    }

    pub(super) fn with(mut self, name: &str, value: Value) -> Self {
        self.props.push((name.to_string(), value));
        self
    }

    pub(super) fn float(self, name: &str, x: f64) -> Self {
        self.with(name, Value::Float(x))
    }

    pub(super) fn int(self, name: &str, x: i64) -> Self {
        self.with(name, Value::Integer(x))
    }

    pub(super) fn object(self, name: &str, p: Plugin) -> Self {
        self.with(name, Value::Object(p))
    }

    /// The dictionary `mi.load_dict` takes, as JSON: `{"type": kind, name: value, …}`, with
    /// each transform as `{"__transform__": [{"scale": [x, y, z]}, {"rotate": {"axis": […],
    /// "angle": a}}, {"translate": […]}, {"look_at": {"origin", "target", "up"}}]}` (the
    /// Python side turns these into `mi.ScalarTransform4f`).
    pub fn to_json(&self) -> Json {
        let mut m = Map::new();
        m.insert("type".into(), json!(self.kind));
        for (name, v) in &self.props {
            let value = match v {
                Value::Bool(b) => json!(b),
                Value::Integer(i) => json!(i),
                Value::Float(x) => json!(x),
                Value::String(s) => json!(s),
                Value::Object(p) => p.to_json(),
                Value::Transform(ops) => {
                    let ops: Vec<Json> = ops
                        .iter()
                        .map(|op| match op {
                            TransformOp::Scale(s) => json!({ "scale": s }),
                            TransformOp::Rotate { axis, angle } => {
                                json!({ "rotate": { "axis": axis, "angle": angle } })
                            }
                            TransformOp::Translate(t) => json!({ "translate": t }),
                            TransformOp::LookAt { origin, target, up } => json!({
                                "look_at": { "origin": origin, "target": target, "up": up }
                            }),
                        })
                        .collect();
                    json!({ "__transform__": ops })
                }
            };
            m.insert(name.clone(), value);
        }
        Json::Object(m)
    }

    pub(super) fn write_xml(
        &self,
        out: &mut String,
        depth: usize,
        name: Option<&str>,
        id: Option<&str>,
    ) {
        let pad = "    ".repeat(depth);
        let mut attrs = if self.category == "scene" {
            " version=\"3.0.0\"".to_string()
        } else {
            format!(" type=\"{}\"", xml_escape(&self.kind))
        };
        if let Some(id) = id {
            let _ = write!(attrs, " id=\"{}\"", xml_escape(id));
        }
        if let Some(name) = name {
            let _ = write!(attrs, " name=\"{}\"", xml_escape(name));
        }
        if self.props.is_empty() {
            let _ = writeln!(out, "{pad}<{}{attrs}/>", self.category);
            return;
        }
        let _ = writeln!(out, "{pad}<{}{attrs}>", self.category);
        let inner = "    ".repeat(depth + 1);
        for (n, v) in &self.props {
            let n_attr = xml_escape(n);
            match v {
                Value::Bool(b) => {
                    let _ = writeln!(out, "{inner}<boolean name=\"{n_attr}\" value=\"{b}\"/>");
                }
                Value::Integer(i) => {
                    let _ = writeln!(out, "{inner}<integer name=\"{n_attr}\" value=\"{i}\"/>");
                }
                Value::Float(x) => {
                    let _ = writeln!(out, "{inner}<float name=\"{n_attr}\" value=\"{x}\"/>");
                }
                Value::String(s) => {
                    let _ = writeln!(
                        out,
                        "{inner}<string name=\"{n_attr}\" value=\"{}\"/>",
                        xml_escape(s)
                    );
                }
                Value::Transform(ops) => {
                    let _ = writeln!(out, "{inner}<transform name=\"{n_attr}\">");
                    let op_pad = "    ".repeat(depth + 2);
                    for op in ops {
                        let line = match op {
                            TransformOp::Scale([x, y, z]) => {
                                format!("<scale x=\"{x}\" y=\"{y}\" z=\"{z}\"/>")
                            }
                            TransformOp::Rotate {
                                axis: [x, y, z],
                                angle,
                            } => {
                                format!("<rotate x=\"{x}\" y=\"{y}\" z=\"{z}\" angle=\"{angle}\"/>")
                            }
                            TransformOp::Translate([x, y, z]) => {
                                format!("<translate x=\"{x}\" y=\"{y}\" z=\"{z}\"/>")
                            }
                            TransformOp::LookAt { origin, target, up } => format!(
                                "<lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
                                triple(origin),
                                triple(target),
                                triple(up)
                            ),
                        };
                        let _ = writeln!(out, "{op_pad}{line}");
                    }
                    let _ = writeln!(out, "{inner}</transform>");
                }
                Value::Object(p) => {
                    // Top-level shapes carry their key as an id; nested plugins as a name.
                    if self.category == "scene" {
                        p.write_xml(out, depth + 1, None, Some(n));
                    } else {
                        p.write_xml(out, depth + 1, Some(n), None);
                    }
                }
            }
        }
        let _ = writeln!(out, "{pad}</{}>", self.category);
    }
}

fn triple(v: &[f64; 3]) -> String {
    format!("{}, {}, {}", v[0], v[1], v[2])
}

pub(super) fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
