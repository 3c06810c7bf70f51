//! The paper's parameter studies (Özdemir 2019, §3, Figs. 8–11) as point lists over the
//! protocol A preset (Table 1): each point is the preset with a few fields set, run and
//! measured by its swimming velocity like a sweep point ([`super::param_sweep`]), so the
//! studies run in parallel, share phase I where they can, and resume point by point.
//!
//! The paper's figures give no tabulated values (only the curves' shapes and the text's
//! findings), and its text numbers the field and L* figures the other way round from their
//! captions; the studies are named by what they vary.

use super::param_sweep::PointDef;
use crate::table1::TABLE1;
use std::f64::consts::TAU;

/// Fig. 9's caption (L* study): ω = 628.3185 rad/s.
const FIG9_OMEGA: f64 = 628.3185307179587;

/// One of the paper's swept studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperStudy {
    /// V against ω for three field intensities (three M_n), the step-out marked (Fig. 8).
    StepOut,
    /// V against b for three frequencies (three F_n): the saturation (text's Fig. 9).
    Field,
    /// V against L* = L_m/L from 0.05 to 1 (text's Fig. 10).
    MagneticLength,
    /// V against the middle piece's area for B varied (S = 2/3 mm) and S varied (B = 2 mm)
    /// (Fig. 11): equal areas, so the gap between the curves is the arm spacing's effect.
    ArmSpacing,
}

/// A study made concrete: its points and how to draw them.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyPlan {
    pub name: &'static str,
    /// The paper's figure, e.g. "Fig. 8".
    pub figure: &'static str,
    pub title: String,
    /// The names of each point's recorded values (the first is the x axis, the second the
    /// series), with units.
    pub keys: Vec<String>,
    pub x_label: String,
    pub x_log: bool,
    /// One label per series; a point's series is its second value (an index).
    pub series: Vec<String>,
    pub points: Vec<PointDef>,
    /// Periods of phase II at every point.
    pub periods: usize,
}

/// How large a study runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudySize {
    /// The one of docs/studies.md: the paper's mesh, six periods, the full point lists.
    Full,
    /// A check that runs in well under a minute: a coarse arm mesh, a short ramp, three
    /// periods, the end points of each series only.
    Quick,
}

impl PaperStudy {
    /// Every swept study.
    pub const ALL: [PaperStudy; 4] = [
        PaperStudy::StepOut,
        PaperStudy::Field,
        PaperStudy::MagneticLength,
        PaperStudy::ArmSpacing,
    ];

    /// The study's points.
    pub fn plan(self, size: StudySize) -> StudyPlan {
        let mut plan = match self {
            PaperStudy::StepOut => step_out(),
            PaperStudy::Field => field(),
            PaperStudy::MagneticLength => magnetic_length(),
            PaperStudy::ArmSpacing => arm_spacing(),
        };
        // each oscillation gets `periods` periods when the points are run
        // (`SweepOptions::periods`), the protocol's end set before the preset is checked
        if size == StudySize::Quick {
            quicken(&mut plan);
        }
        plan
    }
}

/// The quick forms' coarse mesh: the paper's width (3 cells across each arm, a 1 × 2 middle
/// piece) and 10 cells along each arm, uniform, 109 nodes against the default's 303; a check
/// that the studies run, not a converged velocity.
pub const QUICK_MESH: [&str; 5] = [
    "geometry.arm_divisions_length=10",
    "geometry.arm_divisions_width=3",
    "geometry.middle_divisions_width=1",
    "geometry.middle_divisions_length=2",
    "geometry.edge_grading=1",
];

/// The quick form: per series only the first and last points, on a coarse and short run.
fn quicken(plan: &mut StudyPlan) {
    let mut kept = Vec::new();
    for s in 0..plan.series.len() {
        let of: Vec<&PointDef> = plan
            .points
            .iter()
            .filter(|p| p.values[1] == s as f64)
            .collect();
        if let (Some(first), Some(last)) = (of.first(), of.last()) {
            kept.push((*first).clone());
            if last.index != first.index {
                kept.push((*last).clone());
            }
        }
    }
    for (i, p) in kept.iter_mut().enumerate() {
        p.index = i;
        p.overrides.extend(
            QUICK_MESH
                .into_iter()
                .chain([
                    "protocol.t_p1=0.2",
                    "time.ramp_dt=0.05",
                    "time.skip_periods=1",
                ])
                .map(String::from),
        );
    }
    plan.points = kept;
    plan.periods = 3;
}

/// `count` log-spaced values from `from` to `to`, both included.
fn log_space(from: f64, to: f64, count: usize) -> Vec<f64> {
    let r = (to / from).ln() / (count - 1).max(1) as f64;
    (0..count)
        .map(|i| match i {
            0 => from,
            i if i + 1 == count => to,
            i => from * (r * i as f64).exp(),
        })
        .collect()
}

/// The overrides of a point at field intensity `b` (N/(mm·A)) and frequency `omega` (rad/s).
fn field_and_frequency(b: f64, omega: f64) -> Vec<String> {
    vec![
        format!("protocol.period={:?}", TAU / omega),
        format!("protocol.field={b:?}"),
    ]
}

/// Numbers the points in order.
fn numbered(points: Vec<(Vec<f64>, Vec<String>)>) -> Vec<PointDef> {
    points
        .into_iter()
        .enumerate()
        .map(|(index, (values, overrides))| PointDef {
            index,
            values,
            overrides,
        })
        .collect()
}

/// Fig. 8: ω from 10² to 10^5.5 rad/s for b = 0.01, 0.1 and 1 × Table 1's (M_n ∝ b, Eq. 42).
/// The range and the fields reach far from Table 1's (ω = 167.6 rad/s) because this model's
/// magnetic tips, 1 mm long, follow the field up to ω of order 10⁴ rad/s per 0.01 × Table 1's
/// b, the step-out rising in proportion to b (docs/studies.md).
fn step_out() -> StudyPlan {
    let b = TABLE1.field;
    let fields = [0.01 * b, 0.1 * b, b];
    let omegas = log_space(1.0e2, 10f64.powf(5.5), 15);
    let mut points = Vec::new();
    for (s, &b) in fields.iter().enumerate() {
        for &w in &omegas {
            points.push((vec![w, s as f64, b], field_and_frequency(b, w)));
        }
    }
    StudyPlan {
        name: "step-out",
        figure: "Fig. 8",
        title: "V against the field frequency for three field intensities (paper Fig. 8)".into(),
        keys: vec![
            "omega_rad_s".into(),
            "series".into(),
            "field_N_per_mmA".into(),
        ],
        x_label: "field frequency ω = 2π/T (rad/s)".into(),
        x_log: true,
        series: fields
            .iter()
            .map(|b| format!("b = {b:.4e} N/(mm·A)"))
            .collect(),
        points: numbered(points),
        periods: 6,
    }
}

/// Text's Fig. 9: b from 0.01 to 10 × Table 1's at three frequencies (three F_n, Eq. 42),
/// all below the step-out of the weakest field (Fig. 8 study): Table 1's ω, Fig. 9's
/// 628.3 rad/s and 4× that.
fn field() -> StudyPlan {
    let omegas = [TAU / TABLE1.period, FIG9_OMEGA, 4.0 * FIG9_OMEGA];
    let fields = log_space(0.01 * TABLE1.field, 10.0 * TABLE1.field, 10);
    let mut points = Vec::new();
    for (s, &w) in omegas.iter().enumerate() {
        for &b in &fields {
            points.push((vec![b, s as f64, w], field_and_frequency(b, w)));
        }
    }
    StudyPlan {
        name: "field",
        figure: "text's Fig. 9 (caption Fig. 10)",
        title: "V against the field intensity for three frequencies (paper text's Fig. 9)".into(),
        keys: vec![
            "field_N_per_mmA".into(),
            "series".into(),
            "omega_rad_s".into(),
        ],
        x_label: "field intensity b (N/(mm·A))".into(),
        x_log: true,
        series: omegas.iter().map(|w| format!("ω = {w:.1} rad/s")).collect(),
        points: numbered(points),
        periods: 6,
    }
}

/// Text's Fig. 10: L* = L_m/L from 0.05 to 1 at L = 10 mm (the magnetic segment at the tip,
/// the rest elastic), b of Table 1 and ω = 628.3 rad/s (Fig. 9's caption). Every L_m is a
/// multiple of the paper mesh's 0.5 mm cells along the arm.
fn magnetic_length() -> StudyPlan {
    let l_stars = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
    let points = l_stars
        .iter()
        .map(|&l| {
            let lm = l * TABLE1.arm_length();
            (
                vec![l, 0.0, lm],
                vec![
                    format!("protocol.period={:?}", TAU / FIG9_OMEGA),
                    format!("geometry.arm_magnetic_length={lm:?}"),
                    format!("geometry.arm_elastic_length={:?}", TABLE1.arm_length() - lm),
                ],
            )
        })
        .collect();
    StudyPlan {
        name: "magnetic-length",
        figure: "text's Fig. 10 (caption Fig. 9)",
        title: "V against L* = L_m/L (paper text's Fig. 10)".into(),
        keys: vec!["l_star".into(), "series".into(), "L_m_mm".into()],
        x_label: "magnetic length fraction L* = L_m / L".into(),
        x_log: false,
        series: vec![format!("L = 10 mm, ω = {FIG9_OMEGA:.1} rad/s")],
        points: numbered(points),
        periods: 6,
    }
}

/// Fig. 11: set 1 B = 0.5, 1, 2, 4 mm with S = 2/3 mm; set 2 B = 2 mm with S = 1/6, 1/3,
/// 2/3, 4/3 mm; case k of both sets has the same middle-piece area B·S.
fn arm_spacing() -> StudyPlan {
    let s0 = TABLE1.middle_width;
    let mut points = Vec::new();
    for (set, pairs) in [
        [(0.5, s0), (1.0, s0), (2.0, s0), (4.0, s0)],
        [(2.0, s0 / 4.0), (2.0, s0 / 2.0), (2.0, s0), (2.0, 2.0 * s0)],
    ]
    .iter()
    .enumerate()
    {
        for &(b, s) in pairs {
            points.push((
                vec![b * s, set as f64, b, s],
                vec![
                    format!("geometry.middle_length={b:?}"),
                    format!("geometry.middle_width={s:?}"),
                ],
            ));
        }
    }
    StudyPlan {
        name: "arm-spacing",
        figure: "Fig. 11",
        title: "V against the middle piece's area B·S: B varied, and S varied (paper Fig. 11)"
            .into(),
        keys: vec![
            "middle_area_mm2".into(),
            "series".into(),
            "B_mm".into(),
            "S_mm".into(),
        ],
        x_label: "middle-piece area B·S (mm²)".into(),
        x_log: true,
        series: vec![
            "set 1: B = 0.5 … 4 mm, S = 2/3 mm".into(),
            "set 2: B = 2 mm, S = 1/6 … 4/3 mm".into(),
        ],
        points: numbered(points),
        periods: 6,
    }
}

/// The peak |V| of each series: `(series, x, V, interior)`, `interior` when the peak is not
/// at either end of the sampled range (a step-out, a critical L*, or a saturation's knee
/// cannot be read off a monotone series).
pub fn peaks(points: &[(usize, f64, f64)], series: usize) -> Vec<(usize, f64, f64, bool)> {
    (0..series)
        .filter_map(|s| {
            let mut of: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.0 == s)
                .map(|p| (p.1, p.2))
                .collect();
            of.sort_by(|a, b| a.0.total_cmp(&b.0));
            let k = (0..of.len()).max_by(|&i, &j| of[i].1.abs().total_cmp(&of[j].1.abs()))?;
            Some((s, of[k].0, of[k].1, k > 0 && k + 1 < of.len()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_space_has_exact_ends_and_a_constant_ratio() {
        let v = log_space(1.0e2, 1.0e6, 13);
        assert_eq!((v[0], v[12]), (1.0e2, 1.0e6));
        let r = v[1] / v[0];
        for w in v.windows(2) {
            assert!((w[1] / w[0] / r - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn fig11_sets_pair_equal_middle_areas() {
        // Paper §3.2: "each case of the first set matches with the corresponding case of
        // the second set" in middle-piece area.
        let plan = PaperStudy::ArmSpacing.plan(StudySize::Full);
        let (a, b): (Vec<_>, Vec<_>) = plan.points.iter().partition(|p| p.values[1] == 0.0);
        assert_eq!((a.len(), b.len()), (4, 4));
        for (p, q) in a.iter().zip(&b) {
            assert!((p.values[0] - q.values[0]).abs() < 1e-12);
            assert!((p.values[2] * p.values[3] - p.values[0]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_l_star_study_keeps_the_arm_length_and_spans_005_to_1() {
        let plan = PaperStudy::MagneticLength.plan(StudySize::Full);
        let first = &plan.points[0];
        let last = plan.points.last().unwrap();
        assert_eq!((first.values[0], last.values[0]), (0.05, 1.0));
        assert!(last
            .overrides
            .contains(&"geometry.arm_elastic_length=0.0".to_string()));
        for p in &plan.points {
            // L_m on the paper mesh's 0.5 mm grid along the arm
            let cells = p.values[2] / 0.5;
            assert!((cells - cells.round()).abs() < 1e-9, "{:?}", p.values);
        }
    }

    #[test]
    fn quick_plans_keep_each_series_ends_renumbered() {
        for s in PaperStudy::ALL {
            let full = s.plan(StudySize::Full);
            let quick = s.plan(StudySize::Quick);
            assert_eq!(quick.points.len(), 2 * full.series.len());
            for (i, p) in quick.points.iter().enumerate() {
                assert_eq!(p.index, i);
            }
        }
    }

    #[test]
    fn peaks_mark_interior_maxima_only() {
        let pts = [
            (0, 1.0, -1.0),
            (0, 2.0, -3.0),
            (0, 3.0, -2.0),
            (1, 1.0, 1.0),
            (1, 2.0, 2.0),
        ];
        let p = peaks(&pts, 2);
        assert_eq!(p[0], (0, 2.0, -3.0, true));
        assert_eq!(p[1], (1, 2.0, 2.0, false));
    }
}
