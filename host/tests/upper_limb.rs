//! The default upper-limb model on its own 701-frame abduction (issue #5):
//! SO and WMIDO with activation dynamics (k = 10, l = 5) solve every frame
//! with no reserve actuators and satisfy the equations of motion; the GH
//! reaction is in the band 0.6-1.0 BW at 90° (Poppen & Walker 1978;
//! Bergmann et al. 2011, J Biomech 44:1543-1552) and inside its
//! stability limits; the deltoid and the supraspinatus carry the
//! abduction; WMIDO_ac is smoother than SO at nearly the same cost; the
//! fibre-length rule the model file states holds.

use std::path::PathBuf;
use std::sync::OnceLock;

use wmido::formats::model::{read_model, ModelFile};
use wmido::formats::motion::read_motion;
use wmido::pipeline::prepare::{prepare, PrepareOptions, Prepared};
use wmido_core::{ActivationDynamics, FrameResult, Method, SolveStatus};

/// Body weight of the model's subject, N (75 kg, the de Leva 1996 subject).
const BW: f64 = 75.0 * 9.81;

fn model_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/upper-limb")
}

fn model() -> &'static (ModelFile, Prepared) {
    static P: OnceLock<(ModelFile, Prepared)> = OnceLock::new();
    P.get_or_init(|| {
        let model = read_model(&model_dir().join("model.toml")).unwrap();
        let motion = read_motion(&model_dir().join("abduction.mot")).unwrap();
        let p = prepare(&model, &motion, &PrepareOptions::default()).unwrap();
        (model, p)
    })
}

/// What one run keeps of every frame.
struct Run {
    status: Vec<SolveStatus>,
    activations: Vec<Vec<f64>>,
    forces: Vec<Vec<f64>>,
    gh: Vec<wmido_core::GhForce>,
    /// Largest `|A x − b|` of the frame's equations of motion, N or N·m.
    eom_residual: Vec<f64>,
    cost: f64,
}

fn run(method: Method) -> Run {
    let (_, p) = model();
    let mut ws = p.workspace(&method);
    let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
    let nr = p.dims.reactions;
    let mut r = Run {
        status: Vec::new(),
        activations: Vec::new(),
        forces: Vec::new(),
        gh: Vec::new(),
        eom_residual: Vec::new(),
        cost: 0.0,
    };
    let mut sink = |f: &FrameResult<'_>| {
        assert_eq!(f.index, r.status.len(), "frames out of order");
        let fr = &p.frames[f.index];
        let na = f.activations.len();
        let worst = fr
            .eom_mat
            .chunks(nr + na)
            .zip(&fr.eom_rhs)
            .map(|(row, b)| {
                let ax: f64 = row[..nr]
                    .iter()
                    .zip(f.reactions)
                    .chain(row[nr..].iter().zip(f.activations))
                    .map(|(c, x)| c * x)
                    .sum();
                (ax - b).abs()
            })
            .fold(0.0f64, f64::max);
        r.status.push(f.status);
        r.activations.push(f.activations.to_vec());
        r.forces.push(f.muscle_forces.to_vec());
        r.gh.push(f.gh.expect("the upper-limb model has a glenoid"));
        r.eom_residual.push(worst);
        r.cost += f.cost;
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    r
}

fn so() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run(Method::so()))
}

fn wmido_ac() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run(Method::wmido(10, 5, Some(ActivationDynamics::default()))))
}

/// Humeral elevation of the generated motion at time `t`, degrees
/// (`wmido::biomech::rhythm::abduction`: 0 → 150° → 0 over 7 s, raised-cosine).
fn elevation(t: f64) -> f64 {
    150.0 * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * t / 7.0).cos())
}

/// The frame of the raising half closest to `deg` of elevation.
fn frame_at(deg: f64) -> usize {
    let (_, p) = model();
    (0..=350)
        .min_by(|a, b| {
            let d = |i: usize| (elevation(p.time[i]) - deg).abs();
            d(*a).total_cmp(&d(*b))
        })
        .unwrap()
}

fn check_feasible(name: &str, r: &Run) {
    assert_eq!(r.status.len(), 701, "{name}: frames saved");
    let bad: Vec<_> = r
        .status
        .iter()
        .enumerate()
        .filter(|(_, s)| **s != SolveStatus::Solved)
        .collect();
    assert!(bad.is_empty(), "{name}: not solved {bad:?}");
    let (i, worst) = r
        .eom_residual
        .iter()
        .enumerate()
        .fold((0, 0.0f64), |a, (i, v)| if *v > a.1 { (i, *v) } else { a });
    assert!(
        worst <= 1e-8,
        "{name}: equations of motion off by {worst:e} at frame {i}"
    );
}

#[test]
fn so_solves_every_frame_without_reserves() {
    check_feasible("SO", so());
}

#[test]
fn wmido_with_activation_dynamics_solves_every_frame() {
    check_feasible("WMIDO_ac", wmido_ac());
}

#[test]
fn gh_reaction_is_plausible_and_stable() {
    let (_, p) = model();
    let limits = p.gh.unwrap().threshold;
    for (name, r) in [("SO", so()), ("WMIDO_ac", wmido_ac())] {
        let at90 = r.gh[frame_at(90.0)].magnitude / BW;
        assert!(
            (0.6..=1.0).contains(&at90),
            "{name}: GH force at 90° = {at90:.3} BW"
        );
        let peak = r.gh.iter().map(|g| g.magnitude).fold(0.0, f64::max) / BW;
        assert!(peak <= 1.0, "{name}: peak GH force {peak:.3} BW");
        for (i, gh) in r.gh.iter().enumerate() {
            assert!(gh.normal > 0.0, "{name} frame {i}: GH not compressive");
            for d in 0..4 {
                assert!(
                    gh.ratios[d] <= limits[d] + 1e-6,
                    "{name} frame {i}: GH ratio {d} = {} > {}",
                    gh.ratios[d],
                    limits[d]
                );
            }
        }
    }
}

#[test]
fn deltoid_and_supraspinatus_carry_the_abduction() {
    let (model, _) = model();
    let r = so();
    let muscles = &model.muscle;
    // peak over the raising half of mean stress Σ F / Σ PCSA per muscle
    // (proportional to the muscle's force-weighted activation)
    let mut stress = vec![0.0f64; muscles.len()];
    let mut force_at_90 = vec![0.0f64; muscles.len()];
    let i90 = frame_at(90.0);
    for (i, f) in r.forces.iter().enumerate().take(351) {
        let mut b = 0;
        for (k, mu) in muscles.iter().enumerate() {
            let nb = mu.bundle.len();
            let sum: f64 = f[b..b + nb].iter().sum();
            let pcsa: f64 = mu.bundle.iter().map(|x| x.pcsa.get_ref().value()).sum();
            stress[k] = stress[k].max(sum / pcsa);
            if i == i90 {
                force_at_90[k] = sum;
            }
            b += nb;
        }
    }
    let rank = |v: &[f64], name: &str| {
        let k = muscles
            .iter()
            .position(|m| m.name.get_ref() == name)
            .unwrap();
        v.iter().filter(|x| **x > v[k]).count()
    };
    // the deltoid carries the largest force; both are among the six most
    // stressed of the 22 muscles while the arm goes up
    assert_eq!(rank(&force_at_90, "deltoid"), 0, "{force_at_90:?}");
    assert!(rank(&stress, "deltoid") < 6, "{stress:?}");
    assert!(rank(&stress, "supraspinatus") < 6, "{stress:?}");
}

#[test]
fn activation_dynamics_smooths_at_nearly_the_same_cost() {
    let jump = |r: &Run| {
        r.activations
            .windows(2)
            .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()))
            .fold(0.0f64, f64::max)
    };
    let (s, w) = (so(), wmido_ac());
    assert!(
        jump(w) < jump(s),
        "largest activation change per frame: WMIDO_ac {} vs SO {}",
        jump(w),
        jump(s)
    );
    // SO is the unconstrained optimum frame by frame, so WMIDO_ac costs more,
    // but only a little
    assert!(w.cost >= s.cost * (1.0 - 1e-9), "{} < {}", w.cost, s.cost);
    assert!(w.cost <= s.cost * 1.01, "{} vs {}", w.cost, s.cost);
}

/// The rule stated in model.toml: over abduction.mot every bundle's fibre
/// length stays in [0.6, 1.2] l_opt, except the bundles whose length range
/// is wider than that interval, which straddle it.
#[test]
fn fibre_lengths_follow_the_model_files_rule() {
    let (model, p) = model();
    let bundles: Vec<_> = model.muscle.iter().flat_map(|m| &m.bundle).collect();
    assert_eq!(bundles.len(), 74);
    let mut wide = 0;
    for (b, spec) in bundles.iter().enumerate() {
        let lo = spec.optimal_fibre_length.get_ref().value();
        let ts = spec.tendon_slack_length.get_ref().value();
        let (min, max) = p.frames.iter().fold((f64::INFINITY, 0.0f64), |(a, z), f| {
            (a.min(f.lengths[b]), z.max(f.lengths[b]))
        });
        let (nmin, nmax) = ((min - ts) / lo, (max - ts) / lo);
        let name = spec.name.get_ref();
        if nmax / nmin <= 1.2 / 0.6 + 1e-9 {
            assert!(
                nmin >= 0.6 - 1e-3 && nmax <= 1.2 + 1e-3,
                "{name}: fibre length in [{nmin:.3}, {nmax:.3}] l_opt"
            );
        } else {
            // straddles the interval, overshooting it a little at both ends
            wide += 1;
            assert!(
                (0.55..0.6).contains(&nmin) && nmax > 1.2 && nmax <= 1.25,
                "{name}: [{nmin:.3}, {nmax:.3}] not centred on [0.6, 1.2]"
            );
        }
    }
    assert!(wide <= 5, "{wide} bundles with a range wider than 2:1");
}

/// The larger variant (models/upper-limb-full, one bundle per DAS element,
/// generated by its generate.py): the same muscles with the same total F0
/// (the default's bundles sum their elements' F_max), pronator quadratus
/// added, and SO solves every frame of the abduction.
#[test]
fn full_variant_has_every_element_and_solves() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/upper-limb-full");
    let full = read_model(&dir.join("model.toml")).unwrap();
    let (base, _) = model();
    let bundles: usize = full.muscle.iter().map(|m| m.bundle.len()).sum();
    assert_eq!((full.muscle.len(), bundles), (23, 138));
    let f0 = |m: &wmido::formats::model::Muscle| -> f64 {
        m.bundle.iter().map(|b| b.f0.get_ref().value()).sum()
    };
    for mb in &base.muscle {
        let mf = full
            .muscle
            .iter()
            .find(|m| m.name.get_ref() == mb.name.get_ref())
            .unwrap_or_else(|| panic!("{} missing", mb.name.get_ref()));
        assert!(
            (f0(mf) - f0(mb)).abs() <= 1e-9 * f0(mb),
            "{}: F0 {} vs {}",
            mb.name.get_ref(),
            f0(mf),
            f0(mb)
        );
    }
    let motion = read_motion(&dir.join("../upper-limb/abduction.mot")).unwrap();
    let p = prepare(&full, &motion, &PrepareOptions::default()).unwrap();
    let mut ws = p.workspace(&Method::so());
    let mut m = p.marcher(p.criterion, Method::so(), &mut ws).unwrap();
    let mut solved = 0;
    let mut sink = |f: &FrameResult<'_>| solved += usize::from(f.status == SolveStatus::Solved);
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    assert_eq!(solved, 701);
}

/// The humeral elevation the assembly reports (GH centre to elbow against
/// gravity) is the generated motion's, up to the 2.7° by which the DAS
/// elbow centre, (−12.3, −290.4, −6.1) mm in the humerus frame, lies off
/// the frame's long axis the generator elevates.
#[test]
fn assembled_elevation_is_the_motions() {
    let (_, p) = model();
    let worst = p
        .frames
        .iter()
        .zip(&p.time)
        .map(|(f, t)| (f.elevation_deg.unwrap() - elevation(*t)).abs())
        .fold(0.0f64, f64::max);
    assert!(worst <= 3.0, "elevation off by {worst}°");
}
