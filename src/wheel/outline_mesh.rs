//! Quadrilateral mesh of an arbitrary outline (closed polygon in the r–z plane).
//!
//! 1. The nominal contact is put on the outline: the outermost crossing of the boundary
//!    with the tread centre line z = 0 becomes a vertex.
//! 2. Triangles of size H = 2h: boundary edges are cut into segments ≤ H, interior points
//!    are a triangular lattice of spacing H at least 0.55 H from the boundary, and the
//!    points are triangulated (Delaunay, Bowyer–Watson). Triangles whose centroid lies
//!    outside the polygon are dropped; a boundary segment missing from the triangulation is
//!    split and the triangulation redone (a segment whose diametral circle holds no other
//!    point is always a Delaunay edge).
//! 3. Each triangle is split into three quadrilaterals (vertex, two edge midpoints,
//!    centroid), of size ≈ h, and made 8-node elements with straight edges.
//!
//! The result is checked: the quadrilaterals' area equals the polygon's.

use super::mesh::{Builder, Mesh};
use super::outline::Outline;
use super::section::signed_area;
use crate::{Error, Result};

/// Meshes `o` with element size ≈ `h` (m).
pub(crate) fn mesh_outline(o: &Outline, h: f64) -> Result<Mesh> {
    let fail = |why: String| Error::input(&o.source, "", why);
    if !(h.is_finite() && h > 0.0) {
        return Err(fail(format!("mesh size must be positive, found {h}")));
    }
    let (poly, contact) = with_contact_vertex(&o.points).ok_or_else(|| {
        fail(
            "the outline does not cross z = 0 (the tread centre line, where the contact is)".into(),
        )
    })?;
    let big_h = 2.0 * h;
    // Boundary points, cyclic.
    let mut boundary: Vec<[f64; 2]> = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let n = ((a[0] - b[0]).hypot(a[1] - b[1]) / big_h - 1e-9)
            .ceil()
            .max(1.0) as usize;
        boundary.extend((0..n).map(|k| lerp(a, b, k as f64 / n as f64)));
    }
    // Interior lattice.
    let (lo, hi) = bbox(&poly);
    let mut interior = Vec::new();
    let dy = big_h * 3f64.sqrt() / 2.0;
    let mut row = 0;
    let mut y = lo[1] + 0.5 * dy;
    while y < hi[1] {
        let mut x = lo[0] + if row % 2 == 0 { 0.25 } else { 0.75 } * big_h;
        while x < hi[0] {
            let p = [x, y];
            if inside(&poly, p) && boundary_distance(&poly, p) >= 0.55 * big_h {
                interior.push(p);
            }
            x += big_h;
        }
        y += dy;
        row += 1;
    }
    for _round in 0..40 {
        let mut pts = boundary.clone();
        pts.extend(&interior);
        let tris: Vec<[usize; 3]> = delaunay(&pts)
            .map_err(|e| fail(format!("outline mesher: {e}")))?
            .into_iter()
            .filter(|t| inside(&poly, centroid(&pts, t)))
            .collect();
        let mut edges = std::collections::HashSet::new();
        for t in &tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        let nb = boundary.len();
        let missing: Vec<usize> = (0..nb)
            .filter(|&i| !edges.contains(&(i.min((i + 1) % nb), i.max((i + 1) % nb))))
            .collect();
        if !missing.is_empty() {
            for &i in missing.iter().rev() {
                let m = lerp(boundary[i], boundary[(i + 1) % nb], 0.5);
                boundary.insert(i + 1, m);
            }
            continue;
        }
        let area: f64 = tris
            .iter()
            .map(|t| tri_area(pts[t[0]], pts[t[1]], pts[t[2]]))
            .sum();
        let exact = signed_area(&poly);
        if (area / exact - 1.0).abs() > 1e-9
            || tris
                .iter()
                .any(|t| tri_area(pts[t[0]], pts[t[1]], pts[t[2]]) <= 0.0)
        {
            return Err(fail(format!(
                "outline mesher: the triangles cover {area} m², the outline {exact} m²"
            )));
        }
        let mut b = Builder::default();
        for t in &tris {
            let (p, q, r) = (pts[t[0]], pts[t[1]], pts[t[2]]);
            let g = centroid(&pts, t);
            let (pq, qr, rp) = (lerp(p, q, 0.5), lerp(q, r, 0.5), lerp(r, p, 0.5));
            b.quad([p, pq, g, rp]);
            b.quad([q, qr, g, pq]);
            b.quad([r, rp, g, qr]);
        }
        let mut m = b.finish();
        m.contact = m.find_node(contact, 1e-9);
        return Ok(m);
    }
    Err(fail("outline mesher: boundary segments could not be recovered (an angle of the outline is too sharp?)".into()))
}

/// The polygon with its outermost crossing of z = 0 as a vertex, and that point.
fn with_contact_vertex(p: &[[f64; 2]]) -> Option<(Vec<[f64; 2]>, [f64; 2])> {
    let n = p.len();
    let mut best: Option<(f64, usize, bool)> = None; // (r, edge, is an existing vertex)
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        if a[1] == 0.0 {
            if best.is_none_or(|(r, _, _)| a[0] > r) {
                best = Some((a[0], i, true));
            }
        } else if (a[1] < 0.0) != (b[1] < 0.0) && b[1] != 0.0 {
            let r = a[0] + (b[0] - a[0]) * (0.0 - a[1]) / (b[1] - a[1]);
            if best.is_none_or(|(rb, _, _)| r > rb) {
                best = Some((r, i, false));
            }
        }
    }
    let (r, i, existing) = best?;
    let mut out = p.to_vec();
    if !existing {
        out.insert(i + 1, [r, 0.0]);
    }
    Some((out, [r, 0.0]))
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

fn bbox(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for q in p {
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    (lo, hi)
}

fn tri_area(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
}

fn centroid(pts: &[[f64; 2]], t: &[usize; 3]) -> [f64; 2] {
    let s = |k: usize| (pts[t[0]][k] + pts[t[1]][k] + pts[t[2]][k]) / 3.0;
    [s(0), s(1)]
}

/// Point in polygon (crossing number).
fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = poly.len();
    let mut c = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

fn boundary_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
                .clamp(0.0, 1.0);
            (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
        })
        .fold(f64::INFINITY, f64::min)
}

/// Delaunay triangulation (Bowyer–Watson) of distinct points; counter-clockwise triangles.
fn delaunay(pts: &[[f64; 2]]) -> std::result::Result<Vec<[usize; 3]>, String> {
    struct Tri {
        v: [usize; 3],
        c: [f64; 2],
        r2: f64,
    }
    let circ = |p: &[[f64; 2]], v: [usize; 3]| -> Tri {
        let (a, b, c) = (p[v[0]], p[v[1]], p[v[2]]);
        let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
        let (a2, b2, c2) = (
            a[0] * a[0] + a[1] * a[1],
            b[0] * b[0] + b[1] * b[1],
            c[0] * c[0] + c[1] * c[1],
        );
        let ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d;
        let uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d;
        Tri {
            v,
            c: [ux, uy],
            r2: (a[0] - ux).powi(2) + (a[1] - uy).powi(2),
        }
    };
    let n = pts.len();
    let (lo, hi) = bbox(pts);
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-12);
    let mid = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let mut p = pts.to_vec();
    p.push([mid[0] - 20.0 * size, mid[1] - 10.0 * size]);
    p.push([mid[0] + 20.0 * size, mid[1] - 10.0 * size]);
    p.push([mid[0], mid[1] + 20.0 * size]);
    let mut tris = vec![circ(&p, [n, n + 1, n + 2])];
    for i in 0..n {
        let q = p[i];
        let (bad, keep): (Vec<Tri>, Vec<Tri>) = tris.into_iter().partition(|t| {
            (q[0] - t.c[0]).powi(2) + (q[1] - t.c[1]).powi(2) < t.r2 * (1.0 - 1e-12)
        });
        tris = keep;
        let mut count = std::collections::HashMap::new();
        for t in &bad {
            for k in 0..3 {
                let (a, b) = (t.v[k], t.v[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        for t in &bad {
            for k in 0..3 {
                let (a, b) = (t.v[k], t.v[(k + 1) % 3]);
                if count[&(a.min(b), a.max(b))] == 1 {
                    if tri_area(p[a], p[b], q) <= 0.0 {
                        return Err(format!(
                            "degenerate insertion at ({:.6}, {:.6})",
                            q[0], q[1]
                        ));
                    }
                    tris.push(circ(&p, [a, b, i]));
                }
            }
        }
    }
    Ok(tris
        .into_iter()
        .filter(|t| t.v.iter().all(|&v| v < n))
        .map(|t| t.v)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::WheelGeometry;
    use crate::wheel::section::revolved_volume;

    #[test]
    fn outline_of_the_generic_wheel_meshes_with_exact_volume_and_contact() {
        let g = WheelGeometry::default();
        let o = Outline::new(g.outline(), "generic", &[]).unwrap();
        for h in [0.02, 0.01] {
            let m = mesh_outline(&o, h).unwrap();
            let v = 2.0 * std::f64::consts::PI * m.first_moment();
            assert!(
                (v / revolved_volume(&g.outline()) - 1.0).abs() < 1e-10,
                "{v}"
            );
            assert_eq!(m.nodes[m.contact.unwrap()], [0.46, 0.0]);
        }
    }

    #[test]
    fn contact_vertex_is_inserted_on_the_outermost_crossing() {
        let sq = [[0.1, -0.05], [0.4, -0.05], [0.4, 0.05], [0.1, 0.05]];
        let (p, c) = with_contact_vertex(&sq).unwrap();
        assert_eq!(c, [0.4, 0.0]);
        assert_eq!(p.len(), 5);
        assert!(with_contact_vertex(&[[0.1, 0.01], [0.2, 0.01], [0.2, 0.1]]).is_none());
    }
}
