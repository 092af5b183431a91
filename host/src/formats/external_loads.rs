//! OpenSim's external loads (`ExternalLoads` `.xml`, 4.x: document version
//! 20301 and later) and their data file, as `ExternalLoads` and
//! `ExternalForce` read them (`OpenSim/Simulation/Model/ExternalLoads.cpp`,
//! `ExternalForce.cpp`; `../shared/research/opensim-mechanics.md` §10).
//!
//! - `datafile` is read through [`crate::formats::motion`], relative to the
//!   XML's folder when it is not a path that exists as given; every force
//!   takes its data from it (`data_source_name` is a label, as in OpenSim,
//!   where the data file overrides it).
//! - `force_identifier`, `point_identifier`, `torque_identifier` are column
//!   prefixes: every data column whose label starts with one is taken, in
//!   file order, as x, y, z, and exactly three must match. An identifier
//!   that is empty or `Unassigned` is absent; a force or a torque is
//!   required, a point needs a force.
//! - Each component is a function of time: 1 sample a constant, 2–3
//!   piecewise linear (extended by the end segments), 4 or more a natural
//!   cubic through the samples, extended linearly (OpenSim's `GCVSpline`
//!   of degree 3 with error variance 0). The data are not filtered.
//! - The values are as written: a data file's `inDegrees=yes` does not
//!   apply to loads (OpenSim converts coordinates only), and is reported
//!   in [`ExternalLoads::notes`].
//!
//! What the frames mean (a point moving with the body it is given in,
//! torques in the force's frame) is applied by
//! [`crate::biomech::dynamics`]. Everything not read is an error or a note:
//! disabled forces, the removed `external_loads_model_kinematics_file` and
//! `lowpass_cutoff_frequency_for_load_kinematics`, unknown elements.

use std::path::Path;

use roxmltree::{Document, Node};

use crate::formats::file_error::{parse_xml, read_text, FileError};
use crate::formats::function::Function;
use crate::formats::motion::read_motion;

/// One component of a load as a function of time (s), as OpenSim's
/// `ExternalForce` makes it of `n` samples `y` at times `x`: a
/// [`Function::Constant`] for 1, a [`Function::piecewise_linear`] for 2–3,
/// a [`Function::gcv_spline`] of degree 3 (error variance 0: the natural
/// cubic through the samples, linear beyond them) for 4 or more.
///
/// # Errors
/// No sample, or the function's own (a value that is not finite, times
/// not increasing).
pub fn load_curve(x: &[f64], y: &[f64]) -> Result<Function, String> {
    match x.len() {
        0 => Err("no samples".into()),
        1 => Function::constant(y[0]),
        2 | 3 => Function::piecewise_linear(x.to_vec(), y.to_vec()),
        _ => Function::gcv_spline(3, x.to_vec(), y.to_vec()),
    }
}

/// Three components (x, y, z) of a force, point or torque from three data
/// columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Load3 {
    /// The columns' labels, in file order (x, y, z).
    pub columns: [String; 3],
    /// Their curves ([`load_curve`]).
    pub curves: [Function; 3],
}

impl Load3 {
    /// The value at time `t` (s).
    pub fn at(&self, t: f64) -> [f64; 3] {
        [0, 1, 2].map(|k| self.curves[k].eval(t)[0])
    }
}

/// One `ExternalForce`.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalForce {
    /// Its name.
    pub name: String,
    /// The line of its element in the XML.
    pub line: usize,
    /// The body it acts on (a `bodyset/` path prefix removed).
    pub applied_to_body: String,
    /// The frame its force and torque are expressed in (default `ground`).
    pub force_expressed_in_body: String,
    /// The frame its point is expressed in (default `ground`).
    pub point_expressed_in_body: String,
    /// The force, N (`None`: a pure torque).
    pub force: Option<Load3>,
    /// The point of application, m (`None`: the body's origin).
    pub point: Option<Load3>,
    /// A free torque, N·m.
    pub torque: Option<Load3>,
}

/// An `ExternalLoads` file with its data.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalLoads {
    /// The XML file, as given.
    pub file: String,
    /// The data file, as found.
    pub data_file: String,
    /// The enabled forces, in file order.
    pub forces: Vec<ExternalForce>,
    /// What was read but not used, one line each (disabled forces, removed
    /// properties, unknown elements), for the caller to print.
    pub notes: Vec<String>,
}

const REMOVED: [&str; 2] = [
    "external_loads_model_kinematics_file",
    "lowpass_cutoff_frequency_for_load_kinematics",
];

struct Reader<'a> {
    file: &'a str,
    doc: &'a Document<'a>,
}

impl Reader<'_> {
    fn err(&self, n: Node, field: impl Into<String>, message: impl Into<String>) -> FileError {
        FileError {
            file: self.file.to_string(),
            line: self.doc.text_pos_at(n.range().start).row as usize,
            field: field.into(),
            message: message.into(),
        }
    }

    fn line(&self, n: Node) -> usize {
        self.doc.text_pos_at(n.range().start).row as usize
    }
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn content(n: Node) -> String {
    n.text().unwrap_or("").trim().to_string()
}

/// A body or frame name: `ground`, or a body's name, from a name or a
/// component path (`/bodyset/calcn_r`, `./bodyset/calcn_r`).
fn frame_name(s: &str) -> String {
    let s = s.trim();
    let s = s.strip_prefix("./").unwrap_or(s);
    let s = s.strip_prefix('/').unwrap_or(s);
    let s = s.strip_prefix("bodyset/").unwrap_or(s);
    s.to_string()
}

/// Reads an `ExternalLoads` file and its data file.
///
/// # Errors
/// A [`FileError`] naming the file, line and element: unreadable or
/// malformed XML, a document older than version 20301 (the pre-4.0
/// format), no `datafile`, the data file's own errors (its line and
/// field), an `ExternalForce` without a body or with neither a force nor a
/// torque, a point without a force, an identifier matching other than
/// three columns, an element in `objects` that is not an `ExternalForce`.
pub fn read_external_loads(path: &Path) -> Result<ExternalLoads, FileError> {
    let (file, text) = read_text(path, |e| format!("cannot read the external loads: {e}"))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    parse_external_loads(&text, &file, |name| {
        let given = Path::new(name);
        let found = if given.is_absolute() || given.exists() {
            given.to_path_buf()
        } else {
            dir.join(given)
        };
        let motion = read_motion(&found)?;
        Ok((found.display().to_string(), motion))
    })
}

/// [`read_external_loads`] of the XML `text` (named `file` in messages);
/// `data` reads the data file named by `datafile` and gives its name as
/// found and its contents.
///
/// # Errors
/// As [`read_external_loads`].
pub fn parse_external_loads(
    text: &str,
    file: &str,
    data: impl FnOnce(&str) -> Result<(String, crate::formats::motion::Motion), FileError>,
) -> Result<ExternalLoads, FileError> {
    let doc = parse_xml(text, file)?;
    let r = Reader { file, doc: &doc };
    let root = doc.root_element();
    let loads = if root.tag_name().name() == "OpenSimDocument" {
        let version = root.attribute("Version").unwrap_or("");
        match version.trim().parse::<u64>() {
            Ok(v) if v >= 20301 => {}
            Ok(v) => {
                return Err(r.err(
                    root,
                    "OpenSimDocument",
                    format!("version {v} is the pre-4.0 external loads format (PrescribedForce); open and save it in OpenSim 4 to upgrade"),
                ))
            }
            Err(_) => {
                return Err(r.err(
                    root,
                    "OpenSimDocument",
                    format!("Version \"{version}\" is not a number"),
                ))
            }
        }
        elements(root)
            .find(|c| c.tag_name().name() == "ExternalLoads")
            .ok_or_else(|| r.err(root, "OpenSimDocument", "no ExternalLoads element"))?
    } else if root.tag_name().name() == "ExternalLoads" {
        root
    } else {
        return Err(r.err(
            root,
            root.tag_name().name(),
            "not an OpenSim ExternalLoads file (root element OpenSimDocument or ExternalLoads)",
        ));
    };
    let mut notes = Vec::new();
    let mut datafile = None;
    let mut objects = None;
    for c in elements(loads) {
        let tag = c.tag_name().name();
        match tag {
            "datafile" => datafile = Some(c),
            "objects" => objects = Some(c),
            "groups" => {
                if elements(c).next().is_some() {
                    notes.push(format!(
                        "{file}:{}: ExternalLoads groups: ignored (groups do not change the loads)",
                        r.line(c)
                    ));
                }
            }
            _ if REMOVED.contains(&tag) => {
                if !content(c).is_empty() {
                    notes.push(format!(
                        "{file}:{}: {tag}: ignored: not supported any more, as in OpenSim 4 (the loads are applied as given)",
                        r.line(c)
                    ));
                }
            }
            _ => notes.push(format!(
                "{file}:{}: ExternalLoads: ignored: unknown element <{tag}>",
                r.line(c)
            )),
        }
    }
    let datafile = datafile
        .map(content)
        .filter(|s| !s.is_empty())
        .ok_or_else(|| {
            r.err(
                loads,
                "ExternalLoads datafile",
                "no data file given (datafile)",
            )
        })?;
    let (data_file, motion) = data(&datafile)?;
    if motion.in_degrees {
        notes.push(format!(
            "{data_file}: inDegrees=yes: not applied to loads (OpenSim converts coordinates only)"
        ));
    }
    let mut forces = Vec::new();
    if let Some(objects) = objects {
        for c in elements(objects) {
            if c.tag_name().name() != "ExternalForce" {
                return Err(r.err(
                    c,
                    c.tag_name().name(),
                    "not supported in external loads (only ExternalForce)",
                ));
            }
            if let Some(f) = read_force(&r, c, &motion, &data_file, &mut notes)? {
                forces.push(f);
            }
        }
    }
    if forces.is_empty() {
        notes.push(format!(
            "{file}: no enabled ExternalForce: no loads applied"
        ));
    }
    Ok(ExternalLoads {
        file: file.into(),
        data_file,
        forces,
        notes,
    })
}

/// An identifier's property value: `None` when absent, blank or
/// `Unassigned`.
fn identifier(n: Option<Node>) -> Option<String> {
    let s = content(n?);
    (!s.is_empty() && s != "Unassigned").then_some(s)
}

fn read_force(
    r: &Reader,
    n: Node,
    motion: &crate::formats::motion::Motion,
    data_file: &str,
    notes: &mut Vec<String>,
) -> Result<Option<ExternalForce>, FileError> {
    let name = n.attribute("name").unwrap_or("").to_string();
    let what = format!("ExternalForce `{name}`");
    let mut props = std::collections::BTreeMap::new();
    for c in elements(n) {
        let tag = c.tag_name().name();
        match tag {
            "applied_to_body"
            | "force_expressed_in_body"
            | "point_expressed_in_body"
            | "force_identifier"
            | "point_identifier"
            | "torque_identifier"
            | "data_source_name"
            | "isDisabled"
            | "appliesForce" => {
                props.insert(tag, c);
            }
            _ => notes.push(format!(
                "{}:{}: {what}: ignored: unknown element <{tag}>",
                r.file,
                r.line(c)
            )),
        }
    }
    let flag = |tag: &str| props.get(tag).map(|c| content(*c).to_ascii_lowercase());
    let disabled = flag("isDisabled").is_some_and(|v| v == "true")
        || flag("appliesForce").is_some_and(|v| v == "false");
    if disabled {
        notes.push(format!(
            "{}:{}: {what}: disabled: not applied",
            r.file,
            r.line(n)
        ));
        return Ok(None);
    }
    let body = props
        .get("applied_to_body")
        .map(|c| frame_name(&content(*c)))
        .filter(|s| !s.is_empty())
        .ok_or_else(|| r.err(n, format!("{what} applied_to_body"), "no body given"))?;
    let frame = |tag: &str| {
        props
            .get(tag)
            .map(|c| frame_name(&content(*c)))
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "ground".into())
    };
    let columns = |tag: &str| -> Result<Option<Load3>, FileError> {
        let Some(id) = identifier(props.get(tag).copied()) else {
            return Ok(None);
        };
        let hits: Vec<usize> = (0..motion.names.len())
            .filter(|&c| motion.names[c].starts_with(&id))
            .collect();
        if hits.len() != 3 {
            let listed = hits
                .iter()
                .map(|&c| motion.names[c].as_str())
                .collect::<Vec<_>>()
                .join(", ");
            return Err(r.err(
                props[tag],
                format!("{what} {tag}"),
                format!(
                    "\"{id}\" is the prefix of {} data columns{}{}, it must be of exactly 3 (x, y, z)",
                    hits.len(),
                    if hits.is_empty() { "" } else { ": " },
                    listed
                ),
            ));
        }
        let names = [0, 1, 2].map(|k| motion.names[hits[k]].clone());
        let curve = |k: usize| {
            load_curve(&motion.time, &motion.values[hits[k]]).map_err(|e| FileError {
                file: data_file.to_string(),
                line: 0,
                field: names[k].clone(),
                message: e,
            })
        };
        let curves = [curve(0)?, curve(1)?, curve(2)?];
        Ok(Some(Load3 {
            columns: names,
            curves,
        }))
    };
    let force = columns("force_identifier")?;
    let point = columns("point_identifier")?;
    let torque = columns("torque_identifier")?;
    if force.is_none() && torque.is_none() {
        return Err(r.err(
            n,
            what,
            "applies neither a force nor a torque (force_identifier, torque_identifier)",
        ));
    }
    if force.is_none() && point.is_some() {
        return Err(r.err(
            props["point_identifier"],
            format!("{what} point_identifier"),
            "a point is given for no force",
        ));
    }
    Ok(Some(ExternalForce {
        name,
        line: r.line(n),
        applied_to_body: body,
        force_expressed_in_body: frame("force_expressed_in_body"),
        point_expressed_in_body: frame("point_expressed_in_body"),
        force,
        point,
        torque,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::motion::Motion;

    fn data(names: &[&str], time: &[f64]) -> Motion {
        Motion {
            names: names.iter().map(|s| s.to_string()).collect(),
            time: time.to_vec(),
            values: (0..names.len())
                .map(|c| time.iter().map(|t| c as f64 + 2.0 * t).collect())
                .collect(),
            in_degrees: false,
            labels_at: None,
        }
    }

    fn xml(force: &str) -> String {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="loads">
    <objects>
      <ExternalForce name="f">
{force}
      </ExternalForce>
    </objects>
    <groups />
    <datafile>data.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
"#
        )
    }

    fn parse(force: &str, names: &[&str], time: &[f64]) -> Result<ExternalLoads, FileError> {
        let m = data(names, time);
        parse_external_loads(&xml(force), "loads.xml", |f| {
            assert_eq!(f, "data.mot");
            Ok(("data.mot".into(), m))
        })
    }

    const GRF: [&str; 9] = [
        "ground_force_vx",
        "ground_force_vy",
        "ground_force_vz",
        "ground_force_px",
        "ground_force_py",
        "ground_force_pz",
        "ground_torque_x",
        "ground_torque_y",
        "ground_torque_z",
    ];

    #[test]
    fn identifiers_are_prefixes_taken_in_file_order() {
        let l = parse(
            "<applied_to_body>/bodyset/calcn_r</applied_to_body>
             <force_identifier>ground_force_v</force_identifier>
             <point_identifier>ground_force_p</point_identifier>
             <torque_identifier>ground_torque_</torque_identifier>
             <data_source_name>Unassigned</data_source_name>",
            &GRF,
            &[0.0, 0.5],
        )
        .unwrap();
        let f = &l.forces[0];
        assert_eq!(f.applied_to_body, "calcn_r");
        assert_eq!(f.force_expressed_in_body, "ground");
        assert_eq!(f.point_expressed_in_body, "ground");
        assert_eq!(f.force.as_ref().unwrap().columns, GRF[0..3]);
        assert_eq!(f.point.as_ref().unwrap().columns, GRF[3..6]);
        assert_eq!(f.torque.as_ref().unwrap().columns, GRF[6..9]);
        // column c is c + 2 t
        assert_eq!(f.torque.as_ref().unwrap().at(0.25), [6.5, 7.5, 8.5]);
        assert!(l.notes.is_empty(), "{:?}", l.notes);
    }

    #[test]
    fn an_identifier_matching_other_than_three_columns_is_an_error() {
        let e = parse(
            "<applied_to_body>calcn_r</applied_to_body>
             <force_identifier>ground_force_</force_identifier>",
            &GRF,
            &[0.0, 0.5],
        )
        .unwrap_err();
        assert_eq!(e.line, 7, "{e}");
        assert!(e.field.contains("force_identifier"), "{e}");
        assert!(e.message.contains("prefix of 6 data columns"), "{e}");
        let e = parse(
            "<applied_to_body>calcn_r</applied_to_body>
             <force_identifier>knee_</force_identifier>",
            &GRF,
            &[0.0],
        )
        .unwrap_err();
        assert!(e.message.contains("prefix of 0 data columns"), "{e}");
    }

    #[test]
    fn missing_parts_are_errors_and_disabled_forces_notes() {
        let e = parse(
            "<force_identifier>ground_force_v</force_identifier>",
            &GRF,
            &[0.0],
        )
        .unwrap_err();
        assert!(e.field.contains("applied_to_body"), "{e}");
        let e = parse(
            "<applied_to_body>calcn_r</applied_to_body>
             <force_identifier>Unassigned</force_identifier>",
            &GRF,
            &[0.0],
        )
        .unwrap_err();
        assert!(e.message.contains("neither a force nor a torque"), "{e}");
        let e = parse(
            "<applied_to_body>calcn_r</applied_to_body>
             <point_identifier>ground_force_p</point_identifier>
             <torque_identifier>ground_torque_</torque_identifier>",
            &GRF,
            &[0.0],
        )
        .unwrap_err();
        assert!(e.message.contains("point is given for no force"), "{e}");
        let l = parse(
            "<isDisabled>true</isDisabled>
             <applied_to_body>calcn_r</applied_to_body>
             <force_identifier>ground_force_v</force_identifier>
             <mystery>1</mystery>",
            &GRF,
            &[0.0],
        )
        .unwrap();
        assert!(l.forces.is_empty());
        assert_eq!(l.notes.len(), 3, "{:?}", l.notes);
        assert!(l.notes[0].contains("<mystery>"), "{:?}", l.notes);
        assert!(l.notes[1].contains("disabled"), "{:?}", l.notes);
    }

    #[test]
    fn removed_properties_and_old_documents_are_reported() {
        let text = xml("<applied_to_body>calcn_r</applied_to_body>
             <torque_identifier>ground_torque_</torque_identifier>")
        .replace(
            "<groups />",
            "<external_loads_model_kinematics_file>ik.mot</external_loads_model_kinematics_file>
    <lowpass_cutoff_frequency_for_load_kinematics>6</lowpass_cutoff_frequency_for_load_kinematics>",
        );
        let l = parse_external_loads(&text, "loads.xml", |_| Ok(("d".into(), data(&GRF, &[0.0]))))
            .unwrap();
        assert_eq!(l.forces.len(), 1);
        assert_eq!(l.notes.len(), 2, "{:?}", l.notes);
        assert!(l.notes.iter().all(|n| n.contains("not supported any more")));
        let old = text.replace("40000", "20300");
        let e = parse_external_loads(&old, "loads.xml", |_| unreachable!()).unwrap_err();
        assert!(e.message.contains("pre-4.0"), "{e}");
        let none = text.replace("<datafile>data.mot</datafile>", "<datafile> </datafile>");
        let e = parse_external_loads(&none, "loads.xml", |_| unreachable!()).unwrap_err();
        assert!(e.message.contains("no data file"), "{e}");
        let other = text.replace("ExternalForce", "PrescribedForce");
        let e = parse_external_loads(&other, "loads.xml", |_| {
            Ok(("d".into(), data(&GRF, &[0.0])))
        })
        .unwrap_err();
        assert!(e.field.contains("PrescribedForce"), "{e}");
        let e = parse_external_loads("<a>", "loads.xml", |_| unreachable!()).unwrap_err();
        assert_eq!(e.field, "XML");
    }

    #[test]
    fn curves_follow_the_number_of_samples() {
        assert_eq!(
            load_curve(&[0.3], &[2.0]).unwrap().eval(7.0),
            [2.0, 0.0, 0.0]
        );
        let l = load_curve(&[0.0, 1.0, 3.0], &[1.0, 3.0, 2.0]).unwrap();
        assert!(matches!(l, Function::PiecewiseLinear(_)));
        assert_eq!(l.eval(0.5)[..2], [2.0, 2.0]);
        assert_eq!(l.eval(2.0)[..2], [2.5, -0.5]);
        // beyond the ends along the end segments
        assert_eq!(l.eval(-1.0)[..2], [-1.0, 2.0]);
        assert_eq!(l.eval(5.0)[..2], [1.0, -0.5]);
        // four samples or more: the natural cubic, which reproduces a line
        let x = [0.0, 0.2, 0.5, 0.9, 1.0];
        let line: Vec<f64> = x.iter().map(|t| 3.0 - 2.0 * t).collect();
        let c = load_curve(&x, &line).unwrap();
        assert!(matches!(c, Function::GcvSpline(_)));
        for t in [-0.5, 0.1, 0.7, 1.4] {
            let [v, d, _] = c.eval(t);
            assert!(
                (v - (3.0 - 2.0 * t)).abs() < 1e-13 && (d + 2.0).abs() < 1e-12,
                "{t}: {v} {d}"
            );
        }
        assert!(load_curve(&[], &[]).is_err());
        assert!(load_curve(&[0.0, 1.0], &[1.0, f64::NAN]).is_err());
    }
}
