//! Parts: extruded outlines with a height and a gray level, and the thesis'
//! targets (§8.1–§8.3) in millimetres, sized for a ~10 cm workspace (§2.1).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::error::SimError;
use crate::geometry::{Outline, P2};

/// What a part is, for the sorter's ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PartClass {
    /// A cup round enough to ship (good, marginal oval): the accept bin.
    IntactCup,
    /// A deformed cup (dented, crushed): the reject bin.
    DefectiveCup,
    /// Something that is not a cup at all (the plug of Fig. 45): the reject bin.
    Contaminant,
    /// A workpiece of the grasping experiments (§8.2), not part of the sort.
    Workpiece,
}

impl PartClass {
    /// True for the parts the sorting cell of §8.3 should accept.
    pub fn accept(&self) -> bool {
        matches!(self, PartClass::IntactCup)
    }
}

/// A rigid part: a top-view outline extruded to `height`, with a uniform gray
/// level. Its frame's origin is the outline's area centroid, so a part's
/// pose is the pose of its centroid.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    name: String,
    outline: Outline,
    height: f64,
    gray: u8,
    class: PartClass,
}

impl Part {
    /// A part from its outline (re-centred on its area centroid), height in
    /// mm (finite, > 0), gray level (brightness of its top face under the
    /// nominal lighting) and class.
    pub fn new(
        name: impl Into<String>,
        outline: Outline,
        height: f64,
        gray: u8,
        class: PartClass,
    ) -> Result<Part, SimError> {
        if !height.is_finite() || height <= 0.0 {
            return Err(SimError::InvalidPart {
                name: "height",
                reason: format!("must be finite and positive, got {height}"),
            });
        }
        Ok(Part {
            name: name.into(),
            outline: outline.centred(),
            height,
            gray,
            class,
        })
    }

    /// Name, for reports.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Top-view outline in the part frame (origin at the area centroid), mm.
    pub fn outline(&self) -> &Outline {
        &self.outline
    }
    /// Height of the top face above the part's base, mm.
    pub fn height(&self) -> f64 {
        self.height
    }
    /// Gray level of the top face under the nominal lighting.
    pub fn gray(&self) -> u8 {
        self.gray
    }
    /// Ground-truth class.
    pub fn class(&self) -> PartClass {
        self.class
    }
    /// True for an intact cup (what the sorter should accept).
    pub fn intact(&self) -> bool {
        self.class.accept()
    }
}

/// The parts of the thesis' experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LibraryPart {
    /// A round dixie cup, 70 mm across (Figs. 21, 41). Intact.
    GoodCup,
    /// A cup with a deep dent in its rim (Fig. 42, which the thesis sorts as
    /// a crushed, bad cup). Defective.
    DentedCup,
    /// A cup flattened into a wavy lozenge. Defective.
    CrushedCup,
    /// A crumpled, strongly concave cup (Fig. 43). Defective.
    BadlyCrushedCup,
    /// A cup squeezed into a slight oval (the marginal cup of Fig. 44). Intact.
    OvalCup,
    /// An electrical plug header (the contaminant of Fig. 45).
    Plug,
    /// A rectangular backing plate with two holes (Fig. 21).
    BackingPlate,
    /// An L-shaped brace, longer than the gripper opens (Fig. 36).
    Brace,
    /// A 90° PVC elbow lying on its side, with sockets (Fig. 21).
    Elbow,
    /// A square block (Fig. 34).
    SquareBlock,
    /// A circular sleeve: a ring (Fig. 35).
    Sleeve,
    /// An irregular concave polygon, like CorelDraw's elastic band (Fig. 37).
    ComplexPolygon,
    /// Several merged ellipses (Fig. 39).
    MergedEllipses,
}

impl LibraryPart {
    /// The parts a sorting cell grades: the cups in every condition and the
    /// plug contaminant (the thesis' §8.3 batch).
    pub const SORTING: [LibraryPart; 6] = [
        LibraryPart::GoodCup,
        LibraryPart::DentedCup,
        LibraryPart::CrushedCup,
        LibraryPart::BadlyCrushedCup,
        LibraryPart::OvalCup,
        LibraryPart::Plug,
    ];

    /// Every library part, in the order above.
    pub const ALL: [LibraryPart; 13] = [
        LibraryPart::GoodCup,
        LibraryPart::DentedCup,
        LibraryPart::CrushedCup,
        LibraryPart::BadlyCrushedCup,
        LibraryPart::OvalCup,
        LibraryPart::Plug,
        LibraryPart::BackingPlate,
        LibraryPart::Brace,
        LibraryPart::Elbow,
        LibraryPart::SquareBlock,
        LibraryPart::Sleeve,
        LibraryPart::ComplexPolygon,
        LibraryPart::MergedEllipses,
    ];

    /// The part's name.
    pub fn name(&self) -> &'static str {
        match self {
            LibraryPart::GoodCup => "good cup",
            LibraryPart::DentedCup => "dented cup",
            LibraryPart::CrushedCup => "crushed cup",
            LibraryPart::BadlyCrushedCup => "badly crushed cup",
            LibraryPart::OvalCup => "oval cup",
            LibraryPart::Plug => "plug",
            LibraryPart::BackingPlate => "backing plate",
            LibraryPart::Brace => "brace",
            LibraryPart::Elbow => "PVC elbow",
            LibraryPart::SquareBlock => "square block",
            LibraryPart::Sleeve => "circular sleeve",
            LibraryPart::ComplexPolygon => "complex polygon",
            LibraryPart::MergedEllipses => "merged ellipses",
        }
    }

    /// Builds the part.
    pub fn part(&self) -> Part {
        let (outline, height, gray, class) = match self {
            LibraryPart::GoodCup => (circle(35.0, 180), 58.0, 215, PartClass::IntactCup),
            LibraryPart::DentedCup => (dented_cup(), 56.0, 212, PartClass::DefectiveCup),
            LibraryPart::CrushedCup => (crushed_cup(), 28.0, 210, PartClass::DefectiveCup),
            LibraryPart::BadlyCrushedCup => {
                (badly_crushed_cup(), 22.0, 208, PartClass::DefectiveCup)
            }
            LibraryPart::OvalCup => (ellipse(38.0, 32.0, 180), 58.0, 214, PartClass::IntactCup),
            LibraryPart::Plug => (plug(), 14.0, 190, PartClass::Contaminant),
            LibraryPart::BackingPlate => (backing_plate(), 4.0, 200, PartClass::Workpiece),
            LibraryPart::Brace => (brace(), 6.0, 205, PartClass::Workpiece),
            LibraryPart::Elbow => (elbow(), 30.0, 225, PartClass::Workpiece),
            LibraryPart::SquareBlock => (
                polygon(vec![
                    [-20.0, -20.0],
                    [20.0, -20.0],
                    [20.0, 20.0],
                    [-20.0, 20.0],
                ]),
                40.0,
                200,
                PartClass::Workpiece,
            ),
            LibraryPart::Sleeve => (sleeve(), 30.0, 210, PartClass::Workpiece),
            LibraryPart::ComplexPolygon => (complex_polygon(), 8.0, 200, PartClass::Workpiece),
            LibraryPart::MergedEllipses => (merged_ellipses(), 10.0, 205, PartClass::Workpiece),
        };
        Part {
            name: self.name().to_string(),
            outline: outline.centred(),
            height,
            gray,
            class,
        }
    }
}

// The library shapes are fixed, valid polygons; building them cannot fail.
fn polygon(v: Vec<P2>) -> Outline {
    Outline::polygon(v).expect("library outline is a valid simple polygon")
}

/// A star-shaped outline from its radius as a function of angle.
fn radial(n: usize, r: impl Fn(f64) -> f64) -> Outline {
    polygon(
        (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * TAU;
                let rr = r(a);
                [rr * a.cos(), rr * a.sin()]
            })
            .collect(),
    )
}

fn circle(r: f64, n: usize) -> Outline {
    radial(n, |_| r)
}

fn ellipse(a: f64, b: f64, n: usize) -> Outline {
    polygon(
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * TAU;
                [a * t.cos(), b * t.sin()]
            })
            .collect(),
    )
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    if d > PI { d - TAU } else { d }
}

fn dented_cup() -> Outline {
    // A 70 mm rim pushed in 20 mm over ±50°, plus a smaller dent opposite.
    radial(240, |a| {
        let bump = |centre: f64, half: f64, depth: f64| {
            let d = angle_diff(a, centre).abs();
            if d < half {
                depth * (FRAC_PI_2 * d / half).cos().powi(2)
            } else {
                0.0
            }
        };
        35.0 - bump(0.3, 50f64.to_radians(), 20.0) - bump(0.3 + PI, 25f64.to_radians(), 7.0)
    })
}

fn crushed_cup() -> Outline {
    // Flattened to about 92 × 42 mm with a wavy rim.
    radial(240, |a| {
        let e = 46.0 * 21.0 / ((21.0 * a.cos()).powi(2) + (46.0 * a.sin()).powi(2)).sqrt();
        e * (1.0 + 0.07 * (5.0 * a).sin() + 0.05 * (9.0 * a + 1.0).sin())
    })
}

fn badly_crushed_cup() -> Outline {
    // Crumpled: strong low-order lobes make deep concavities.
    radial(240, |a| {
        let e = 42.0 * 30.0 / ((30.0 * a.cos()).powi(2) + (42.0 * a.sin()).powi(2)).sqrt();
        e * (1.0
            + 0.20 * (3.0 * a + 0.5).sin()
            + 0.13 * (7.0 * a).sin()
            + 0.07 * (11.0 * a + 2.0).sin())
    })
}

fn plug() -> Outline {
    // A 48 × 14 mm header with a latch tab on one side and a keyed notch.
    polygon(vec![
        [-24.0, -7.0],
        [24.0, -7.0],
        [24.0, 7.0],
        [6.0, 7.0],
        [6.0, 13.0],
        [-6.0, 13.0],
        [-6.0, 7.0],
        [-16.0, 7.0],
        [-16.0, 3.0],
        [-20.0, 3.0],
        [-20.0, 7.0],
        [-24.0, 7.0],
    ])
}

fn rounded_rect(w: f64, h: f64, r: f64, per_corner: usize) -> Vec<P2> {
    let (cx, cy) = (w / 2.0 - r, h / 2.0 - r);
    let corners = [
        (cx, cy, 0.0),
        (-cx, cy, FRAC_PI_2),
        (-cx, -cy, PI),
        (cx, -cy, 1.5 * PI),
    ];
    let mut v = Vec::new();
    for (x, y, start) in corners {
        for k in 0..=per_corner {
            let a = start + FRAC_PI_2 * k as f64 / per_corner as f64;
            v.push([x + r * a.cos(), y + r * a.sin()]);
        }
    }
    v
}

fn ring(cx: f64, cy: f64, r: f64, n: usize) -> Vec<P2> {
    (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * TAU;
            [cx + r * a.cos(), cy + r * a.sin()]
        })
        .collect()
}

fn backing_plate() -> Outline {
    Outline::new(
        rounded_rect(80.0, 56.0, 6.0, 8),
        vec![ring(-28.0, 0.0, 4.0, 32), ring(28.0, 0.0, 4.0, 32)],
    )
    .expect("library outline is valid")
}

fn brace() -> Outline {
    // Legs of 100 and 60 mm, 18 mm wide.
    polygon(vec![
        [0.0, 0.0],
        [100.0, 0.0],
        [100.0, 18.0],
        [18.0, 18.0],
        [18.0, 60.0],
        [0.0, 60.0],
    ])
}

fn elbow() -> Outline {
    // Centre line: a quarter circle of radius 34 mm with 16 mm straight ends;
    // the pipe is 28 mm wide, the sockets on the last 12 mm 34 mm wide.
    let (rc, straight, socket) = (34.0, 16.0, 12.0);
    let (pipe, sock) = (14.0, 17.0);
    // (centre point, left normal, half width) along the centre line.
    let mut samples: Vec<(P2, P2, f64)> = Vec::new();
    // End A: from (rc, -straight) up to (rc, 0), direction +y, left normal −x.
    let push_straight = |samples: &mut Vec<(P2, P2, f64)>, from: P2, dir: P2, reverse: bool| {
        let normal = [-dir[1], dir[0]];
        let stations = [
            (0.0, sock),
            (socket, sock),
            (socket, pipe),
            (straight, pipe),
        ];
        let mut pts: Vec<(P2, P2, f64)> = stations
            .iter()
            .map(|&(s, hw)| ([from[0] + dir[0] * s, from[1] + dir[1] * s], normal, hw))
            .collect();
        if reverse {
            pts.reverse();
        }
        samples.extend(pts);
    };
    push_straight(&mut samples, [rc, -straight], [0.0, 1.0], false);
    for k in 1..24 {
        let a = FRAC_PI_2 * k as f64 / 24.0;
        let c = [rc * a.cos(), rc * a.sin()];
        // Travelling counter-clockwise: the left normal points at the centre.
        samples.push((c, [-a.cos(), -a.sin()], pipe));
    }
    // End B: from (0, rc) towards −x; build outward then reverse so the
    // samples continue along the centre line.
    let mut end_b = Vec::new();
    push_straight(&mut end_b, [-straight, rc], [1.0, 0.0], false);
    end_b.reverse();
    for (c, n, hw) in end_b {
        // The stations were built with direction +x (left normal +y); seen
        // travelling towards −x the left normal is −y.
        samples.push((c, [-n[0], -n[1]], hw));
    }
    let left: Vec<P2> = samples
        .iter()
        .map(|(c, n, hw)| [c[0] + n[0] * hw, c[1] + n[1] * hw])
        .collect();
    let right: Vec<P2> = samples
        .iter()
        .rev()
        .map(|(c, n, hw)| [c[0] - n[0] * hw, c[1] - n[1] * hw])
        .collect();
    polygon(left.into_iter().chain(right).collect())
}

fn sleeve() -> Outline {
    Outline::new(ring(0.0, 0.0, 25.0, 160), vec![ring(0.0, 0.0, 17.0, 120)])
        .expect("library outline is valid")
}

fn complex_polygon() -> Outline {
    // An irregular star: radii and angular jitter fixed, so the shape is
    // deterministic and strongly concave in places.
    let radii = [
        44.0, 22.0, 38.0, 30.0, 46.0, 17.0, 34.0, 40.0, 25.0, 43.0, 19.0, 36.0, 45.0, 23.0, 31.0,
        28.0,
    ];
    let jitter = [
        0.0, 0.08, -0.05, 0.1, -0.02, 0.06, -0.09, 0.03, 0.07, -0.04, 0.09, -0.06, 0.02, 0.05,
        -0.08, 0.04,
    ];
    let n = radii.len();
    polygon(
        (0..n)
            .map(|i| {
                let a = (i as f64 + jitter[i]) / n as f64 * TAU;
                [radii[i] * a.cos(), radii[i] * a.sin()]
            })
            .collect(),
    )
}

/// (centre x, centre y, semi-axis a, semi-axis b, rotation); each ellipse
/// contains the origin, so their union is star-shaped about it.
const ELLIPSES: [(f64, f64, f64, f64, f64); 5] = [
    (0.0, 0.0, 30.0, 14.0, 0.3),
    (10.0, 9.0, 22.0, 10.0, 1.4),
    (-13.0, 6.0, 20.0, 9.0, 2.3),
    (6.0, -13.0, 18.0, 11.0, -0.8),
    (-9.0, -9.0, 17.0, 8.0, 0.6),
];

fn merged_ellipses() -> Outline {
    radial(360, |phi| {
        let u = [phi.cos(), phi.sin()];
        ELLIPSES
            .iter()
            .map(|&(cx, cy, a, b, rot)| {
                // Ray from the origin along u, in the ellipse's own frame.
                let (c, s) = (rot.cos(), rot.sin());
                let du = [c * u[0] + s * u[1], -s * u[0] + c * u[1]];
                let o = [-(c * cx + s * cy), s * cx - c * cy];
                let qa = (du[0] / a).powi(2) + (du[1] / b).powi(2);
                let qb = 2.0 * (o[0] * du[0] / (a * a) + o[1] * du[1] / (b * b));
                let qc = (o[0] / a).powi(2) + (o[1] / b).powi(2) - 1.0;
                (-qb + (qb * qb - 4.0 * qa * qc).max(0.0).sqrt()) / (2.0 * qa)
            })
            .fold(0.0f64, f64::max)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_library_part_builds_centred_and_fits_a_10cm_cube() {
        for lp in LibraryPart::ALL {
            let p = lp.part();
            let c = p.outline().centroid();
            assert!(c[0].abs() < 1e-9 && c[1].abs() < 1e-9, "{}", p.name());
            let (w, d) = p.outline().extent();
            assert!(
                w <= 105.0 && d <= 105.0 && p.height() <= 100.0,
                "{}",
                p.name()
            );
            assert!(p.outline().area() > 100.0, "{}", p.name());
        }
    }

    #[test]
    fn ellipses_contain_the_origin() {
        for (cx, cy, a, b, rot) in ELLIPSES {
            let (c, s) = (f64::cos(rot), f64::sin(rot));
            let (x, y) = (-(c * cx + s * cy), s * cx - c * cy);
            assert!((x / a).powi(2) + (y / b).powi(2) < 1.0);
        }
    }

    #[test]
    fn cups_sort_by_compactness_the_way_their_class_says() {
        let good = LibraryPart::GoodCup.part().outline().compactness();
        let oval = LibraryPart::OvalCup.part().outline().compactness();
        let dented = LibraryPart::DentedCup.part().outline().compactness();
        let crushed = LibraryPart::CrushedCup.part().outline().compactness();
        let bad = LibraryPart::BadlyCrushedCup.part().outline().compactness();
        assert!((good - 1.0).abs() < 1e-3);
        assert!(oval < 1.03, "oval {oval}");
        assert!(dented > 1.15, "dented {dented}");
        assert!(crushed > dented && bad > crushed, "{crushed} {bad}");
    }

    #[test]
    fn bad_part_parameters_are_typed_errors() {
        let o = LibraryPart::SquareBlock.part().outline().clone();
        for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Part::new("x", o.clone(), h, 100, PartClass::Workpiece),
                Err(SimError::InvalidPart { .. })
            ));
        }
    }
}
