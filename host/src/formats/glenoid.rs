//! The glenoid sidecar (`wmido solve --glenoid FILE`): GH stability for a
//! model without its own `[glenoid]` (any `.osim`, or a TOML model), or in
//! place of it.
//!
//! A small TOML file with the fields of the model file's `[glenoid]`
//! section, and `frame`, saying in which frame its three axes are given:
//!
//! ```toml
//! joint = "GlenoHumeral"          # its reaction on the child is the GH force,
//!                                 # at the child's joint centre (the humeral head)
//! frame = "markers"               # or "joint_parent", or "body"
//! markers = { aa = "aa", ts = "ts", ai = "ai" }   # frame = "markers" only
//! normal = [0.0, 0.0, 1.0]        # glenoid centre towards the humeral head
//! superior = [0.0, 1.0, 0.0]      # towards the superior rim (made ⊥ normal)
//! anterior = [1.0, 0.0, 0.0]      # towards the anterior rim (made ⊥ both)
//! thresholds = { anterior = 0.30, posterior = 0.30, superior = 0.55, inferior = 0.55 }
//! source = "…"
//!
//! [elevation]                     # optional, as [glenoid.elevation]
//! body = "thorax"
//! down = [0.0, -1.0, 0.0]
//! humerus_axis = [0.0, -1.0, 0.0]
//! ```
//!
//! The frames, each fixed to the parent body of `joint` (the scapula):
//! - `body`: the parent body's own frame (as `[glenoid]` in a model file);
//! - `joint_parent`: the joint's parent frame (OpenSim's parent offset
//!   frame, the model file's `parent_orientation`);
//! - `markers`: an ISB-like scapula frame (Wu et al. 2005, J Biomech
//!   38:981) from three `.osim` markers on the parent body: `z` from `ts`
//!   towards `aa`, `x` perpendicular to the plane `ai`–`aa`–`ts`,
//!   `(ai − aa) × (ts − aa)` (anterior for a right scapula), `y = z × x`
//!   (superior). Follows the markers if a model is scaled.
//!
//! [`read_glenoid_sidecar`] checks the file on its own (fields, finite
//! non-zero vectors, thresholds >= 0); [`GlenoidSidecar::resolve`] checks it
//! against the model (joint, bodies, markers, degenerate axes) and gives the
//! model's [`GlenoidSpec`], axes in the parent body's frame. Every error
//! names the sidecar file, line and field.

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::formats::file_error::{parse_xml, read_text, FileError};
use crate::formats::model::{ElevationSpec, GhThresholds, GlenoidSpec, JointKind, ModelFile};

/// The three marker names of `frame = "markers"`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsbMarkers {
    /// Angulus acromialis.
    pub aa: Spanned<String>,
    /// Trigonum spinae.
    pub ts: Spanned<String>,
    /// Angulus inferior.
    pub ai: Spanned<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    joint: Spanned<String>,
    frame: Spanned<String>,
    #[serde(default)]
    markers: Option<Spanned<IsbMarkers>>,
    normal: Spanned<[f64; 3]>,
    superior: Spanned<[f64; 3]>,
    anterior: Spanned<[f64; 3]>,
    thresholds: Spanned<GhThresholds>,
    #[serde(default)]
    elevation: Option<ElevationSpec>,
    #[serde(default)]
    source: Option<String>,
}

/// In which frame the sidecar's axes are given (see the module docs).
#[derive(Clone, Debug)]
pub enum AxesFrame {
    /// The parent body's frame.
    Body,
    /// The joint's parent frame.
    JointParent,
    /// The ISB-like frame of three markers on the parent body.
    Markers(IsbMarkers),
}

/// A checked sidecar, not yet applied to a model.
#[derive(Clone, Debug)]
pub struct GlenoidSidecar {
    /// The file, as given (for messages).
    pub file: String,
    text: String,
    raw: Raw,
    /// The frame of the axes.
    pub frame: AxesFrame,
}

/// A marker of an `.osim` model: name, the body it is fixed to (the last
/// part of its `socket_parent_frame`), location in that body's frame (m).
pub type OsimMarker = (String, String, [f64; 3]);

fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

fn nonzero(v: &[f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite()) && v.iter().any(|c| *c != 0.0)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// `R v` with `R = R_x(o0) R_y(o1) R_z(o2)` (body-fixed X-Y-Z angles, rad,
/// as a joint's `parent_orientation`).
fn rotate_xyz(o: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let (s, c) = (o.map(f64::sin), o.map(f64::cos));
    // R_z
    let v = [c[2] * v[0] - s[2] * v[1], s[2] * v[0] + c[2] * v[1], v[2]];
    // R_y
    let v = [c[1] * v[0] + s[1] * v[2], v[1], -s[1] * v[0] + c[1] * v[2]];
    // R_x
    [v[0], c[0] * v[1] - s[0] * v[2], s[0] * v[1] + c[0] * v[2]]
}

impl GlenoidSidecar {
    fn err(&self, span: Range<usize>, field: &str, message: impl Into<String>) -> FileError {
        FileError {
            file: self.file.clone(),
            line: if span.end > 0 {
                line_of(&self.text, span.start)
            } else {
                0
            },
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// The joint the sidecar names.
    pub fn joint(&self) -> &str {
        self.raw.joint.get_ref()
    }

    /// Checks the sidecar against `model` and gives its `[glenoid]`: the
    /// axes in the parent body's frame (`body`: as written, bit for bit).
    /// `markers`: the `.osim` model's markers (`None`: the model is not an
    /// `.osim`, so `frame = "markers"` is an error).
    ///
    /// # Errors
    /// Naming the sidecar's line and field: an unknown joint or a weld, an
    /// unknown elevation body, an unknown marker or one on another body
    /// than the joint's parent, markers in a line, axes that do not span
    /// a frame (superior along normal, anterior in their plane).
    pub fn resolve(
        &self,
        model: &ModelFile,
        markers: Option<&[OsimMarker]>,
    ) -> Result<GlenoidSpec, FileError> {
        let r = &self.raw;
        let jn = r.joint.get_ref();
        let Some(joint) = model.joint.iter().find(|j| j.name.get_ref() == jn) else {
            return Err(self.err(
                r.joint.span(),
                "joint",
                format!("unknown joint `{jn}` in the model"),
            ));
        };
        if joint.kind == JointKind::Weld {
            return Err(self.err(
                r.joint.span(),
                "joint",
                format!("`{jn}` is a weld: it has no GH force to limit"),
            ));
        }
        if let Some(e) = &r.elevation {
            let b = e.body.get_ref();
            if b != "ground" && !model.body.iter().any(|x| x.name.get_ref() == b) {
                return Err(self.err(
                    e.body.span(),
                    "elevation.body",
                    format!("unknown body `{b}` in the model"),
                ));
            }
        }
        // the frame's x, y, z axes in the parent body's frame (`None`: the
        // body's own, the axes kept bit for bit)
        let basis: Option<[[f64; 3]; 3]> = match &self.frame {
            AxesFrame::Body => None,
            AxesFrame::JointParent => {
                joint
                    .parent_orientation
                    .as_ref()
                    .map(|o| o.value())
                    .map(|o| {
                        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                            .map(|e| rotate_xyz(o, e))
                    })
            }
            AxesFrame::Markers(m) => {
                let parent = joint.parent.get_ref();
                let Some(all) = markers else {
                    return Err(self.err(
                        r.frame.span(),
                        "frame",
                        "`markers` needs an .osim model (its MarkerSet); use `joint_parent` or `body`",
                    ));
                };
                let mut at = Vec::new();
                for (field, name) in [
                    ("markers.aa", &m.aa),
                    ("markers.ts", &m.ts),
                    ("markers.ai", &m.ai),
                ] {
                    let n = name.get_ref();
                    let Some((_, body, p)) = all.iter().find(|(x, _, _)| x == n) else {
                        return Err(self.err(
                            name.span(),
                            field,
                            format!("unknown marker `{n}` in the model's MarkerSet"),
                        ));
                    };
                    if body != parent {
                        return Err(self.err(
                            name.span(),
                            field,
                            format!("marker `{n}` is on `{body}`, not on `{parent}` (the parent of `{jn}`)"),
                        ));
                    }
                    at.push(*p);
                }
                let (aa, ts, ai) = (at[0], at[1], at[2]);
                let z = unit(sub(aa, ts));
                let x = unit(cross(sub(ai, aa), sub(ts, aa)));
                let (Some(z), Some(x)) = (z, x) else {
                    return Err(self.err(
                        r.markers.as_ref().map_or(0..0, Spanned::span),
                        "markers",
                        "the three markers are in a line (or coincide): no frame",
                    ));
                };
                Some([x, cross(z, x), z])
            }
        };
        let to_body = |v: [f64; 3]| {
            basis.map_or(v, |b| {
                [0, 1, 2].map(|k| b[0][k] * v[0] + b[1][k] * v[1] + b[2][k] * v[2])
            })
        };
        let (n, s, a) = (
            to_body(*r.normal.get_ref()),
            to_body(*r.superior.get_ref()),
            to_body(*r.anterior.get_ref()),
        );
        // degenerate axes: what the assembly makes orthogonal must be left
        // with a direction (relative tolerance 1e-6)
        let Some(nu) = unit(n) else {
            return Err(self.err(
                r.normal.span(),
                "normal",
                "expected a non-zero finite vector",
            ));
        };
        let s_perp = sub(s, nu.map(|c| c * dot(s, nu)));
        let su = unit(s_perp).filter(|_| dot(s_perp, s_perp).sqrt() > 1e-6 * dot(s, s).sqrt());
        let Some(su) = su else {
            return Err(self.err(
                r.superior.span(),
                "superior",
                "parallel to `normal`: the axes do not span a frame",
            ));
        };
        let a_perp = sub(
            sub(a, nu.map(|c| c * dot(a, nu))),
            su.map(|c| c * dot(a, su)),
        );
        if dot(a_perp, a_perp).sqrt() <= 1e-6 * dot(a, a).sqrt() {
            return Err(self.err(
                r.anterior.span(),
                "anterior",
                "in the plane of `normal` and `superior`: the axes do not span a frame",
            ));
        }
        Ok(GlenoidSpec {
            joint: r.joint.clone(),
            normal: Spanned::new(r.normal.span(), n),
            superior: Spanned::new(r.superior.span(), s),
            anterior: Spanned::new(r.anterior.span(), a),
            thresholds: r.thresholds.get_ref().clone(),
            elevation: r.elevation.clone(),
            source: Some(match &r.source {
                Some(src) => format!("{} (sidecar {})", src, self.file),
                None => format!("sidecar {}", self.file),
            }),
        })
    }
}

/// Reads and checks a glenoid sidecar (see the module docs).
///
/// # Errors
/// The file cannot be read or parsed, a field is unknown or missing,
/// `frame` is not `body`, `joint_parent` or `markers` (or `markers` is
/// missing or given without `frame = "markers"`), a vector is zero or not
/// finite, a threshold is negative or NaN: naming the line and field.
pub fn read_glenoid_sidecar(path: &Path) -> Result<GlenoidSidecar, FileError> {
    let (file, text) = read_text(path, |e| format!("cannot read the glenoid sidecar: {e}"))?;
    parse_glenoid_sidecar(&text, &file)
}

/// [`read_glenoid_sidecar`] on text (`file` names it in messages).
///
/// # Errors
/// As [`read_glenoid_sidecar`].
pub fn parse_glenoid_sidecar(text: &str, file: &str) -> Result<GlenoidSidecar, FileError> {
    let raw: Raw = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let line = if span.end > 0 {
            line_of(text, span.start)
        } else {
            0
        };
        let msg = e.message().to_string();
        // the key of the line, when the message does not name one
        let field = text
            .lines()
            .nth(line.saturating_sub(1))
            .and_then(|l| l.split_once('='))
            .map_or("glenoid sidecar".to_string(), |(k, _)| {
                k.trim().trim_start_matches(['{', '[', ' ']).to_string()
            });
        FileError {
            file: file.to_string(),
            line,
            field,
            message: if msg.contains("untagged enum Num") {
                "expected a number (or { value = <number>, source = \"…\" })".into()
            } else {
                msg
            },
        }
    })?;
    let mut sc = GlenoidSidecar {
        file: file.to_string(),
        text: text.to_string(),
        raw,
        frame: AxesFrame::Body,
    };
    let r = &sc.raw;
    let frame = match (r.frame.get_ref().as_str(), &r.markers) {
        ("body", None) => AxesFrame::Body,
        ("joint_parent", None) => AxesFrame::JointParent,
        ("markers", Some(m)) => AxesFrame::Markers(m.get_ref().clone()),
        ("markers", None) => {
            return Err(sc.err(
                r.frame.span(),
                "markers",
                "frame = \"markers\" needs markers = { aa = …, ts = …, ai = … }",
            ))
        }
        ("body" | "joint_parent", Some(m)) => {
            return Err(sc.err(
                m.span(),
                "markers",
                "markers are used only with frame = \"markers\"",
            ))
        }
        (f, _) => {
            return Err(sc.err(
                r.frame.span(),
                "frame",
                format!("expected \"body\", \"joint_parent\" or \"markers\", got \"{f}\""),
            ))
        }
    };
    let mut vectors = vec![
        ("normal", &r.normal),
        ("superior", &r.superior),
        ("anterior", &r.anterior),
    ];
    let elevation: Vec<(&str, &Spanned<[f64; 3]>)> = r
        .elevation
        .iter()
        .flat_map(|e| {
            std::iter::once(("elevation.down", &e.down))
                .chain(e.humerus_axis.iter().map(|a| ("elevation.humerus_axis", a)))
        })
        .collect();
    vectors.extend(elevation);
    for (name, v) in vectors {
        if !nonzero(v.get_ref()) {
            return Err(sc.err(v.span(), name, "expected a non-zero finite vector"));
        }
    }
    if let Some((name, x)) = r.thresholds.get_ref().first_invalid() {
        return Err(sc.err(
            r.thresholds.span(),
            &format!("thresholds.{name}"),
            format!("expected a ratio >= 0 (or inf), got {x}"),
        ));
    }
    sc.frame = frame;
    Ok(sc)
}

/// The markers of an `.osim` model's text (`<Marker>` elements: 4.x
/// `socket_parent_frame`, 3.x `body`).
///
/// # Errors
/// The text is not XML, or a marker has no parent or no three-number
/// `location` (naming `file`, the line and the marker).
pub fn osim_markers(text: &str, file: &str) -> Result<Vec<OsimMarker>, FileError> {
    let doc = parse_xml(text, file)?;
    let mut out = Vec::new();
    for m in doc.descendants().filter(|n| n.has_tag_name("Marker")) {
        let name = m.attribute("name").unwrap_or("").to_string();
        let err = |message: &str| FileError {
            file: file.to_string(),
            line: doc.text_pos_at(m.range().start).row as usize,
            field: format!("Marker {name}"),
            message: message.to_string(),
        };
        let child = |tag: &str| {
            m.children()
                .find(|c| c.has_tag_name(tag))
                .and_then(|c| c.text())
                .map(str::trim)
        };
        let parent = child("socket_parent_frame")
            .or_else(|| child("body"))
            .ok_or_else(|| err("no socket_parent_frame (or body)"))?;
        let body = parent.rsplit('/').next().unwrap_or(parent).to_string();
        let loc: Vec<f64> = child("location")
            .ok_or_else(|| err("no location"))?
            .split_whitespace()
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|_| err("location is not three numbers"))?;
        let [x, y, z] = loc[..] else {
            return Err(err("location is not three numbers"));
        };
        out.push((name, body, [x, y, z]));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_xyz_is_rx_ry_rz() {
        // R_z(90°) takes x to y; R_x(90°) then takes y to z
        let v = rotate_xyz(
            [
                std::f64::consts::FRAC_PI_2,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ],
            [1.0, 0.0, 0.0],
        );
        assert!(
            (v[0]).abs() < 1e-15 && (v[1]).abs() < 1e-15 && (v[2] - 1.0).abs() < 1e-15,
            "{v:?}"
        );
    }

    /// `joint_parent`: the axes turned by the joint's `parent_orientation`
    /// into the parent body's frame; `body`: as written, bit for bit.
    #[test]
    fn joint_parent_axes_are_turned_into_the_body_frame() {
        use crate::formats::model::{parse_model, tests_support::GOOD};
        let text = GOOD.replace(
            "child_location = [0.0, 0.0, 0.0]\naxis",
            "child_location = [0.0, 0.0, 0.0]\nparent_orientation = [0.0, 0.0, 1.5707963267948966]\naxis",
        );
        let model = parse_model(&text, "m.toml").unwrap();
        assert!(model.joint[0].parent_orientation.is_some());
        let sidecar = |frame: &str| {
            format!("joint = \"shoulder\"\nframe = \"{frame}\"\nnormal = [1.0, 0.0, 0.0]\nsuperior = [0.0, 1.0, 0.0]\nanterior = [0.0, 0.0, 1.0]\nthresholds = {{ anterior = 0.3, posterior = 0.3, superior = 0.5, inferior = 0.5 }}\n")
        };
        let g = parse_glenoid_sidecar(&sidecar("joint_parent"), "g.toml")
            .unwrap()
            .resolve(&model, None)
            .unwrap();
        // R_z(90°): x -> y, y -> -x, z stays
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-15);
        assert!(
            close(*g.normal.get_ref(), [0.0, 1.0, 0.0]),
            "{:?}",
            g.normal
        );
        assert!(
            close(*g.superior.get_ref(), [-1.0, 0.0, 0.0]),
            "{:?}",
            g.superior
        );
        assert!(
            close(*g.anterior.get_ref(), [0.0, 0.0, 1.0]),
            "{:?}",
            g.anterior
        );
        let g = parse_glenoid_sidecar(&sidecar("body"), "g.toml")
            .unwrap()
            .resolve(&model, None)
            .unwrap();
        assert_eq!(*g.normal.get_ref(), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn sidecar_syntax_errors_name_line_and_field() {
        let good = "joint = \"gh\"\nframe = \"body\"\nnormal = [1.0, 0.0, 0.0]\nsuperior = [0.0, 1.0, 0.0]\nanterior = [0.0, 0.0, 1.0]\nthresholds = { anterior = 0.3, posterior = 0.3, superior = 0.5, inferior = 0.5 }\n";
        assert!(parse_glenoid_sidecar(good, "g.toml").is_ok());
        let e =
            parse_glenoid_sidecar(&good.replace("\"body\"", "\"scapula\""), "g.toml").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (2, "frame"), "{e}");
        let e = parse_glenoid_sidecar(
            &good.replace("[0.0, 1.0, 0.0]", "[0.0, 0.0, 0.0]"),
            "g.toml",
        )
        .unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (4, "superior"), "{e}");
        let e = parse_glenoid_sidecar(&good.replace("inferior = 0.5", "inferior = -0.5"), "g.toml")
            .unwrap_err();
        assert_eq!(
            (e.line, e.field.as_str()),
            (6, "thresholds.inferior"),
            "{e}"
        );
        let e = parse_glenoid_sidecar(&format!("{good}centre = [0.0, 0.0, 0.0]\n"), "g.toml")
            .unwrap_err();
        assert!(e.line == 7 && e.message.contains("centre"), "{e}");
        let e =
            parse_glenoid_sidecar(&good.replace("frame = \"body\"\n", ""), "g.toml").unwrap_err();
        assert!(e.message.contains("frame"), "{e}");
    }
}
