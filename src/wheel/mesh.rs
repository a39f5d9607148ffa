//! Quadratic (8-node serendipity) quadrilateral meshes of the cross-section.
//!
//! Element node order: corners 0–3 counter-clockwise in the (r, z) plane, then the
//! mid-side nodes 4 (edge 0–1), 5 (1–2), 6 (2–3), 7 (3–0). Mid-side nodes sit at the
//! parametric middle of straight edges, so every element is a bilinear (straight-sided)
//! map and the section area and ∫ r dA are integrated exactly.
//!
//! The generic wheel is meshed block by block, each block a structured grid (rim, flange,
//! web, hub) whose divisions along shared edges are the same, so that nodes on the shared
//! edges coincide and are merged; the rim has a grid line on the tread centre line z = 0,
//! so the nominal contact (r₀, 0) is a node. Divisions: each interval between break
//! points is cut into ⌈length / h⌉ equal parts, h the mesh size.

use std::collections::HashMap;

use super::section::WheelSection;
use crate::study::WheelGeometry;
use crate::Result;

/// A mesh of 8-node quadrilaterals in the r–z half-plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Node coordinates (r, z) in metres.
    pub nodes: Vec<[f64; 2]>,
    /// Elements: 4 corners (counter-clockwise), then 4 mid-side nodes.
    pub elements: Vec<[usize; 8]>,
    /// Nodes whose three displacements are held (the bore).
    pub fixed: Vec<bool>,
    /// The contact node (rim tread at the nominal rolling radius, z = 0).
    pub contact: Option<usize>,
}

impl Mesh {
    /// The mesh of a wheel section with mesh size `h` (m): blocks for the generic wheel,
    /// a triangulation split into quadrilaterals for an outline. The bore (nodes at the
    /// smallest radius) is held.
    pub fn of_section(section: &WheelSection, h: f64, file: &str) -> Result<Mesh> {
        let mut m = match section {
            WheelSection::Generic(g) => Self::generic(g, h, file)?,
            WheelSection::Outline(o) => super::outline_mesh::mesh_outline(o, h)?,
        };
        m.fix_bore();
        Ok(m)
    }

    /// Structured block mesh of the generic wheel.
    pub fn generic(g: &WheelGeometry, h: f64, file: &str) -> Result<Mesh> {
        let l = g.validate(file)?;
        let t = g.web_thickness_m;
        let (w0, w1) = (l.z_web_rim - 0.5 * t, l.z_web_rim + 0.5 * t);
        let flange = g.flange_height_m > 0.0;
        let zf = l.z_back + g.flange_width_m;
        let mut breaks = vec![l.z_back, 0.0, w0, w1, l.z_front];
        if flange {
            breaks.push(zf);
        }
        let zr = divide(&breaks, h);
        let rr = divide(&[l.r_rim, l.r_tread], h);
        let mut b = Builder::default();
        b.block(&zr, &rr, |z, r| [r, z]);
        if flange {
            let zfl: Vec<f64> = zr.iter().copied().filter(|&z| z <= zf + 1e-12).collect();
            b.block(
                &zfl,
                &divide(&[l.r_tread, l.r_tread + g.flange_height_m], h),
                |z, r| [r, z],
            );
        }
        // Web: across-thickness fractions from the rim's grid, the same at both ends.
        let s: Vec<f64> = zr
            .iter()
            .filter(|&&z| z >= w0 - 1e-12 && z <= w1 + 1e-12)
            .map(|&z| (z - w0) / t)
            .collect();
        let web_len = (l.r_rim - l.r_hub).hypot(l.z_web_rim - l.z_web_hub);
        let along: Vec<f64> = divide(&[0.0, web_len], h)
            .iter()
            .map(|v| v / web_len)
            .collect();
        let (zh, zrim) = (l.z_web_hub - 0.5 * t, w0);
        b.block(&s, &along, |a, c| {
            [
                l.r_hub + c * (l.r_rim - l.r_hub),
                (1.0 - c) * zh + c * zrim + a * t,
            ]
        });
        // Hub: its top edge takes the web's fractions at the web's hub end.
        let mut zhub = divide(&[l.z_hub0, zh], h);
        zhub.extend(s.iter().skip(1).map(|&a| zh + a * t));
        let tail = divide(&[zh + t, l.z_hub1], h);
        zhub.extend(tail.iter().skip(1));
        b.block(&zhub, &divide(&[l.r_bore, l.r_hub], h), |z, r| [r, z]);
        let mut m = b.finish();
        m.contact = m.find_node([l.r_tread, 0.0], 1e-9);
        Ok(m)
    }

    /// A structured mesh of the rectangle r0 ≤ r ≤ r1, z0 ≤ z ≤ z1 with nr × nz elements
    /// (for tests and simple shapes); nothing is held, no contact node.
    pub fn rectangle(r: [f64; 2], z: [f64; 2], nr: usize, nz: usize) -> Mesh {
        let lin = |a: f64, b: f64, n: usize| {
            (0..=n)
                .map(|i| a + (b - a) * i as f64 / n as f64)
                .collect::<Vec<_>>()
        };
        let mut b = Builder::default();
        b.block(&lin(r[0], r[1], nr), &lin(z[0], z[1], nz), |r, z| [r, z]);
        b.finish()
    }

    /// Every element split into four at its centre and mid-sides. For these straight-sided
    /// elements the refined space contains the coarse one (nested meshes), so every
    /// eigenvalue decreases or stays. Held nodes are re-derived (the bore), the contact kept.
    pub fn refined(&self) -> Mesh {
        let mut b = Builder::default();
        for e in &self.elements {
            let p: [[f64; 2]; 8] = std::array::from_fn(|k| self.nodes[e[k]]);
            let c = [
                0.25 * (p[0][0] + p[1][0] + p[2][0] + p[3][0]),
                0.25 * (p[0][1] + p[1][1] + p[2][1] + p[3][1]),
            ];
            b.quad([p[0], p[4], c, p[7]]);
            b.quad([p[4], p[1], p[5], c]);
            b.quad([c, p[5], p[2], p[6]]);
            b.quad([p[7], c, p[6], p[3]]);
        }
        let mut m = b.finish();
        if self.fixed.iter().any(|&f| f) {
            m.fix_bore();
        }
        m.contact = self.contact.and_then(|c| m.find_node(self.nodes[c], 1e-9));
        m
    }

    /// Holds every node at the smallest radius (the bore).
    pub fn fix_bore(&mut self) {
        let r_min = self
            .nodes
            .iter()
            .map(|p| p[0])
            .fold(f64::INFINITY, f64::min);
        let tol = 1e-9 * r_min.max(1.0);
        self.fixed = self.nodes.iter().map(|p| p[0] <= r_min + tol).collect();
    }

    /// The node within `tol` of `p`, if any.
    pub fn find_node(&self, p: [f64; 2], tol: f64) -> Option<usize> {
        self.nodes
            .iter()
            .position(|q| (q[0] - p[0]).abs() <= tol && (q[1] - p[1]).abs() <= tol)
    }

    /// ∫ r dA over the section (m³/rad), exactly for straight-sided elements.
    pub fn first_moment(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| {
                let c: Vec<[f64; 2]> = (0..4).map(|k| self.nodes[e[k]]).collect();
                // Split the (possibly non-convex-free) quadrilateral into two triangles.
                tri_moment(c[0], c[1], c[2]) + tri_moment(c[0], c[2], c[3])
            })
            .sum()
    }
}

fn tri_moment(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
    area * (a[0] + b[0] + c[0]) / 3.0
}

/// Element edge coordinates: every interval between the sorted, de-duplicated `breaks`
/// cut into ⌈length/h⌉ equal parts.
pub fn divide(breaks: &[f64], h: f64) -> Vec<f64> {
    let mut b: Vec<f64> = breaks.to_vec();
    b.sort_by(f64::total_cmp);
    let span = (b[b.len() - 1] - b[0]).abs().max(1e-30);
    b.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * span);
    let mut out = vec![b[0]];
    for w in b.windows(2) {
        let n = ((w[1] - w[0]) / h - 1e-9).ceil().max(1.0) as usize;
        out.extend((1..=n).map(|i| w[0] + (w[1] - w[0]) * i as f64 / n as f64));
    }
    out
}

/// Collects structured blocks and merges coincident nodes.
#[derive(Default)]
pub(crate) struct Builder {
    nodes: Vec<[f64; 2]>,
    elements: Vec<[usize; 8]>,
    index: HashMap<(i64, i64), usize>,
}

/// Merge tolerance for coincident nodes (m).
const MERGE_TOL: f64 = 1e-9;

impl Builder {
    /// Adds (or finds) the node at p.
    pub(crate) fn node(&mut self, p: [f64; 2]) -> usize {
        let key = (
            (p[0] / MERGE_TOL).round() as i64,
            (p[1] / MERGE_TOL).round() as i64,
        );
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(&i) = self.index.get(&(key.0 + dx, key.1 + dy)) {
                    let q = self.nodes[i];
                    if (q[0] - p[0]).abs() <= MERGE_TOL && (q[1] - p[1]).abs() <= MERGE_TOL {
                        return i;
                    }
                }
            }
        }
        self.nodes.push(p);
        self.index.insert(key, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// Adds an element from its 4 corners (any orientation; made counter-clockwise) with
    /// straight edges.
    pub(crate) fn quad(&mut self, mut c: [[f64; 2]; 4]) {
        let area2: f64 = (0..4)
            .map(|i| c[i][0] * c[(i + 1) % 4][1] - c[(i + 1) % 4][0] * c[i][1])
            .sum();
        if area2 < 0.0 {
            c.swap(1, 3);
        }
        let mid = |a: [f64; 2], b: [f64; 2]| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let e = [
            self.node(c[0]),
            self.node(c[1]),
            self.node(c[2]),
            self.node(c[3]),
            self.node(mid(c[0], c[1])),
            self.node(mid(c[1], c[2])),
            self.node(mid(c[2], c[3])),
            self.node(mid(c[3], c[0])),
        ];
        self.elements.push(e);
    }

    /// A structured block: grid lines `a` × `b` in parameter space, mapped by `map`
    /// (affine per element, so mid-side nodes are at the parametric middles).
    pub(crate) fn block(&mut self, a: &[f64], b: &[f64], map: impl Fn(f64, f64) -> [f64; 2]) {
        for i in 0..a.len() - 1 {
            for j in 0..b.len() - 1 {
                self.quad([
                    map(a[i], b[j]),
                    map(a[i + 1], b[j]),
                    map(a[i + 1], b[j + 1]),
                    map(a[i], b[j + 1]),
                ]);
            }
        }
    }

    pub(crate) fn finish(self) -> Mesh {
        let n = self.nodes.len();
        Mesh {
            nodes: self.nodes,
            elements: self.elements,
            fixed: vec![false; n],
            contact: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wheel::section::revolved_volume;

    #[test]
    fn generic_mesh_covers_the_outline_and_has_the_contact_node() {
        let straight = WheelGeometry {
            web_offset_m: 0.0,
            flange_height_m: 0.0,
            ..Default::default()
        };
        for (g, h) in [
            (WheelGeometry::default(), 0.03),
            (WheelGeometry::default(), 0.015),
            (WheelGeometry::default(), 0.008),
            (straight, 0.02),
        ] {
            let m = Mesh::generic(&g, h, "t").unwrap();
            let v = 2.0 * std::f64::consts::PI * m.first_moment();
            assert!((v / revolved_volume(&g.outline()) - 1.0).abs() < 1e-12);
            let c = m.contact.expect("contact node");
            assert_eq!(m.nodes[c], [0.46, 0.0]);
            // Conformity: every element edge is shared by two elements or lies on the
            // boundary, whose length equals the outline's perimeter.
            let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
            for e in &m.elements {
                for k in 0..4 {
                    let (a, b) = (e[k], e[(k + 1) % 4]);
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            let perimeter: f64 = edges
                .iter()
                .filter(|(_, &c)| c == 1)
                .map(|(&(a, b), _)| {
                    let (p, q) = (m.nodes[a], m.nodes[b]);
                    (p[0] - q[0]).hypot(p[1] - q[1])
                })
                .sum();
            let o = g.outline();
            let exact: f64 = (0..o.len())
                .map(|i| {
                    let (p, q) = (o[i], o[(i + 1) % o.len()]);
                    (p[0] - q[0]).hypot(p[1] - q[1])
                })
                .sum();
            assert!(
                (perimeter / exact - 1.0).abs() < 1e-12,
                "h {h}: {perimeter} vs {exact}"
            );
            assert!(edges.values().all(|&c| c <= 2));
        }
    }

    #[test]
    fn divide_respects_breaks_and_size() {
        let d = divide(&[0.0, 0.1, 0.035], 0.02);
        assert_eq!(d.len(), 2 + 1 + 4);
        assert!(d.contains(&0.035));
        assert!(d
            .windows(2)
            .all(|w| w[1] - w[0] <= 0.02 + 1e-12 && w[1] > w[0]));
    }
}
