//! The table's cache payload: little endian, f64, versioned ([`TABLE_FORMAT_VERSION`]),
//! written and read with the shared codec of [`crate::cache::codec`].

use super::{ContactTable, RailNodes, TableInfo, TableSettings, TABLE_FORMAT_VERSION};
use crate::cache::codec::{Reader, Writer};
use crate::geometry::touch::RigidTouch;
use crate::Result;

impl ContactTable {
    /// Serialises the table (little endian, [`super`] docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.u32(TABLE_FORMAT_VERSION);
        w.json(&self.settings);
        w.sized_bytes(self.surface.as_bytes());
        w.f64(self.x0);
        w.f64(self.spacing);
        w.usize(self.positions());
        for rail in &self.rails {
            for node in rail {
                match node {
                    None => w.u8(0),
                    Some(n) => {
                        w.u8(1);
                        w.u32(n.force_n.len() as u32);
                        w.f64s(&[n.touch.height_m, n.touch.y_m, n.touch.xi_m]);
                        for col in [
                            &n.delta_m,
                            &n.force_n,
                            &n.area_m2,
                            &n.x_m,
                            &n.y_m,
                            &n.p_max_pa,
                        ] {
                            w.f64s(col);
                        }
                    }
                }
            }
        }
        w.json(&self.info);
        w.into_bytes()
    }

    /// Reads a table written by [`Self::to_bytes`]; every length is checked.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let mut r = Reader::new(bytes, "contact table");
        r.version(TABLE_FORMAT_VERSION)?;
        let settings: TableSettings = r.json()?;
        let surface = String::from_utf8(r.sized_bytes()?.to_vec())
            .map_err(|_| r.error("surface name is not UTF-8"))?;
        let (x0, spacing) = (r.f64()?, r.f64()?);
        // Each position takes at least its presence byte on each rail.
        let n = r.count(2)?;
        let mut rails: [Vec<Option<RailNodes>>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for rail in rails.iter_mut() {
            for _ in 0..n {
                if r.u8()? == 0 {
                    rail.push(None);
                    continue;
                }
                let m = r.u32()? as usize;
                if !(2..=r.remaining() / 48).contains(&m) {
                    return Err(r.error(format_args!("bad node count {m}")));
                }
                let touch = RigidTouch {
                    height_m: r.f64()?,
                    y_m: r.f64()?,
                    xi_m: r.f64()?,
                };
                let mut cols: [Vec<f64>; 6] = Default::default();
                for c in cols.iter_mut() {
                    *c = r.f64s(m)?;
                }
                if !cols[0].windows(2).all(|w| w[1] > w[0]) {
                    return Err(r.error("approaches not increasing"));
                }
                rail.push(Some(RailNodes::new(touch, cols)));
            }
        }
        let info: TableInfo = r.json()?;
        r.finish()?;
        Ok(Self {
            settings,
            surface,
            x0,
            spacing,
            rails,
            info,
        })
    }
}
