//! The cell lattices fixed to the touching points and the boxes of lattice points that
//! become grids ([`super`] docs, "Cells" and "Grids").

use super::field::RailField;
use super::ContactGeometry;
use crate::contact::padded_len;

/// The cell lattice of one problem: centres at ξ = xi0 + m·Δx, y = y0 + k·Δy, the point
/// (m, k) = (0, 0) at the touching point of the rail it belongs to ([`super`] docs, "Cells").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lattice {
    /// [`WING`](crate::geometry::crossing::WING), [`NOSE`](crate::geometry::crossing::NOSE),
    /// or 2 for a lattice shared by both rails.
    pub(super) tag: u8,
    pub(super) xi0: f64,
    pub(super) y0: f64,
}

/// A rectangle of lattice points [m_lo, m_hi] × [k_lo, k_hi] (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LatticeBox {
    pub(super) m_lo: i64,
    pub(super) m_hi: i64,
    pub(super) k_lo: i64,
    pub(super) k_hi: i64,
}

impl LatticeBox {
    fn point(m: i64, k: i64) -> Self {
        Self {
            m_lo: m,
            m_hi: m,
            k_lo: k,
            k_hi: k,
        }
    }
    fn union(&self, o: &Self) -> Self {
        Self {
            m_lo: self.m_lo.min(o.m_lo),
            m_hi: self.m_hi.max(o.m_hi),
            k_lo: self.k_lo.min(o.k_lo),
            k_hi: self.k_hi.max(o.k_hi),
        }
    }
    /// Euclidean distance (m) between the boxes' cell edges; 0 when they touch or overlap.
    fn distance(&self, o: &Self, dx: f64, dy: f64) -> f64 {
        let gap = |a_lo: i64, a_hi: i64, b_lo: i64, b_hi: i64| {
            ((b_lo - a_hi).max(a_lo - b_hi) - 1).max(0) as f64
        };
        let gx = gap(self.m_lo, self.m_hi, o.m_lo, o.m_hi) * dx;
        let gy = gap(self.k_lo, self.k_hi, o.k_lo, o.k_hi) * dy;
        gx.hypot(gy)
    }
    fn overlaps(&self, o: &Self) -> bool {
        self.m_lo <= o.m_hi && o.m_lo <= self.m_hi && self.k_lo <= o.k_hi && o.k_lo <= self.k_hi
    }
    /// Widened, centred, to the largest size with the same FFT length (free cells; fewer
    /// distinct kernels).
    pub(super) fn rounded(&self) -> Self {
        let widen = |lo: i64, hi: i64| {
            let n = (hi - lo + 1) as usize;
            let m = padded_len(n) / 2;
            let extra = (m.max(n) - n) as i64;
            (lo - extra / 2, hi + extra - extra / 2)
        };
        let (m_lo, m_hi) = widen(self.m_lo, self.m_hi);
        let (k_lo, k_hi) = widen(self.k_lo, self.k_hi);
        Self {
            m_lo,
            m_hi,
            k_lo,
            k_hi,
        }
    }
    pub(super) fn nx(&self) -> usize {
        (self.m_hi - self.m_lo + 1) as usize
    }
    pub(super) fn ny(&self) -> usize {
        (self.k_hi - self.k_lo + 1) as usize
    }
    /// The box's cell-edge extent in the track frame relative to the wheel centre:
    /// (ξ_lo, ξ_hi, y_lo, y_hi) (m).
    pub(super) fn extent(&self, l: &Lattice, dx: f64, dy: f64) -> (f64, f64, f64, f64) {
        (
            l.xi0 + (self.m_lo as f64 - 0.5) * dx,
            l.xi0 + (self.m_hi as f64 + 0.5) * dx,
            l.y0 + (self.k_lo as f64 - 0.5) * dy,
            l.y0 + (self.k_hi as f64 + 0.5) * dy,
        )
    }
}

/// Distance (m) between two boxes on different lattices (0 when they overlap).
pub(super) fn physical_distance(a: (f64, f64, f64, f64), b: (f64, f64, f64, f64)) -> f64 {
    let gx = (b.0 - a.1).max(a.0 - b.1).max(0.0);
    let gy = (b.2 - a.3).max(a.2 - b.3).max(0.0);
    gx.hypot(gy)
}

impl ContactGeometry<'_> {
    /// Boxes (lattice indices, not rounded) of the 8-connected regions of {h < δ} on one
    /// field plus one ring, merged when closer than the merge distance or overlapping once
    /// rounded; sorted.
    pub(super) fn field_boxes(&self, f: &RailField, delta: f64) -> Vec<LatticeBox> {
        let (nm, nk) = (f.nm, f.nk);
        let cand: Vec<bool> = f.h.iter().map(|&v| v < delta).collect();
        let mut label = vec![false; cand.len()];
        let mut boxes: Vec<LatticeBox> = Vec::new();
        let mut stack = Vec::new();
        for start in 0..cand.len() {
            if !cand[start] || label[start] {
                continue;
            }
            let (j, k) = ((start % nm) as i64, (start / nm) as i64);
            let mut b = LatticeBox::point(j, k);
            label[start] = true;
            stack.push(start);
            while let Some(i) = stack.pop() {
                let (j, k) = ((i % nm) as i64, (i / nm) as i64);
                b = b.union(&LatticeBox::point(j, k));
                for dk in -1..=1 {
                    for dj in -1..=1 {
                        let (jn, kn) = (j + dj, k + dk);
                        if jn < 0 || kn < 0 || jn >= nm as i64 || kn >= nk as i64 {
                            continue;
                        }
                        let n = kn as usize * nm + jn as usize;
                        if cand[n] && !label[n] {
                            label[n] = true;
                            stack.push(n);
                        }
                    }
                }
            }
            boxes.push(b);
        }
        // To lattice indices, with the ring.
        let mut boxes: Vec<LatticeBox> = boxes
            .into_iter()
            .map(|b| LatticeBox {
                m_lo: b.m_lo + f.m_lo - 1,
                m_hi: b.m_hi + f.m_lo + 1,
                k_lo: b.k_lo + f.k_lo - 1,
                k_hi: b.k_hi + f.k_lo + 1,
            })
            .collect();
        let (dx, dy) = (self.settings.cell_x_m, self.settings.cell_y_m);
        'merge: loop {
            for i in 0..boxes.len() {
                for j in i + 1..boxes.len() {
                    let close = boxes[i].distance(&boxes[j], dx, dy)
                        <= self.settings.merge_distance_m
                        || boxes[i].rounded().overlaps(&boxes[j].rounded());
                    if close {
                        boxes[i] = boxes[i].union(&boxes[j]);
                        boxes.swap_remove(j);
                        continue 'merge;
                    }
                }
            }
            break;
        }
        boxes.sort_by_key(|b| (b.k_lo, b.m_lo));
        boxes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_merge_by_distance_and_round_to_fft_sizes() {
        let a = LatticeBox {
            m_lo: 0,
            m_hi: 9,
            k_lo: 0,
            k_hi: 9,
        };
        let b = LatticeBox {
            m_lo: 0,
            m_hi: 9,
            k_lo: 14,
            k_hi: 20,
        };
        // 4 empty rows between them: 4 cells of 0.5 mm = 2 mm.
        assert!((a.distance(&b, 0.5e-3, 0.5e-3) - 2e-3).abs() < 1e-15);
        assert_eq!(a.distance(&a, 1.0, 1.0), 0.0);
        let r = LatticeBox {
            m_lo: 0,
            m_hi: 36,
            k_lo: 0,
            k_hi: 0,
        }
        .rounded();
        assert!(r.nx() >= 37 && padded_len(r.nx()) == padded_len(37));
        assert!(r.m_lo <= 0 && r.m_hi >= 36);
    }
}
