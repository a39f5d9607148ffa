//! Track responses computed once per run: the noise stage of every group needs the
//! track's receptance and decay at four positions ([`super::job`]: the transition, and
//! three positions of a bay of the nominal track for the rolling-noise transfer). The
//! three nominal ones are the same for every group of a study, and the transition's is
//! the same for groups that differ only in the wheel (rigid and flexible), so a run keeps
//! them here instead of solving the track ~100 times per position again (each response is
//! one banded solve per frequency of the band grid).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use super::decay::TrackResponse;
use crate::spectral::ThirdOctave;
use crate::track::FeTrack;
use crate::Result;

/// What a response depends on: the track's fingerprint ([`FeTrack::fingerprint`]), the
/// position (bits), the band grid.
type Key = (String, u64, Vec<i32>, usize);

/// Responses by track, position and band grid; shared by the groups of a run.
#[derive(Default)]
pub struct ResponseMemo(Mutex<HashMap<Key, Arc<TrackResponse>>>);

impl ResponseMemo {
    /// [`TrackResponse::for_bands`]`(track, x0, bands, per_band)`, computed on the first
    /// call for these inputs and shared after (the same values: the computation is
    /// deterministic). Two groups asking at once both compute it; the first kept wins.
    pub fn for_bands(
        &self,
        track: &FeTrack,
        fingerprint: &str,
        x0: f64,
        bands: &[ThirdOctave],
        per_band: usize,
    ) -> Result<Arc<TrackResponse>> {
        let key: Key = (
            fingerprint.to_owned(),
            x0.to_bits(),
            bands.iter().map(|b| b.index).collect(),
            per_band,
        );
        if let Some(r) = self.lock().get(&key) {
            return Ok(Arc::clone(r));
        }
        let r = Arc::new(TrackResponse::for_bands(track, x0, bands, per_band)?);
        Ok(Arc::clone(self.lock().entry(key).or_insert(r)))
    }

    /// Responses kept.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Key, Arc<TrackResponse>>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::TrackConfig;
    use crate::track::SectionShape;

    /// A short nominal track (quick to solve) with pad stiffness `kp` (kN/mm).
    fn track(kp: f64) -> FeTrack {
        let cfg = TrackConfig {
            crossing_panel: false,
            bays: 20,
            tcp_sleeper: 10,
            elements_per_bay: 4,
            pad_stiffness_kn_per_mm: kp,
            ..TrackConfig::default()
        };
        FeTrack::build(&cfg, &SectionShape::uniform()).unwrap()
    }

    fn receptances(r: &TrackResponse) -> Vec<(u64, u64)> {
        r.points
            .iter()
            .map(|p| (p.receptance.re.to_bits(), p.receptance.im.to_bits()))
            .collect()
    }

    #[test]
    fn a_response_is_computed_once_per_track_position_and_grid_and_equals_the_direct_one() {
        let bands: Vec<ThirdOctave> = [100.0, 1000.0]
            .iter()
            .map(|&f| ThirdOctave::from_nominal_hz(f))
            .collect();
        let (a, b) = (track(60.0), track(120.0));
        let (pa, pb) = (a.fingerprint(), b.fingerprint());
        assert_eq!(pa, track(60.0).fingerprint(), "equal tracks, equal prints");
        assert_ne!(pa, pb, "another pad stiffness, another print");
        let memo = ResponseMemo::default();
        let first = memo.for_bands(&a, &pa, 0.3, &bands, 3).unwrap();
        let again = memo.for_bands(&a, &pa, 0.3, &bands, 3).unwrap();
        assert!(Arc::ptr_eq(&first, &again), "kept, not computed again");
        let direct = TrackResponse::for_bands(&a, 0.3, &bands, 3).unwrap();
        assert_eq!(receptances(&first), receptances(&direct), "the same bits");
        // Another position, grid or track is another response.
        let moved = memo.for_bands(&a, &pa, 0.45, &bands, 3).unwrap();
        let finer = memo.for_bands(&a, &pa, 0.3, &bands, 4).unwrap();
        let stiffer = memo.for_bands(&b, &pb, 0.3, &bands, 3).unwrap();
        assert_eq!(memo.len(), 4);
        assert_ne!(receptances(&moved), receptances(&first));
        assert_ne!(finer.points.len(), first.points.len());
        assert_ne!(receptances(&stiffer), receptances(&first));
        assert_eq!(
            receptances(&stiffer),
            receptances(&TrackResponse::for_bands(&b, 0.3, &bands, 3).unwrap())
        );
    }
}
