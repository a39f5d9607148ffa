//! Green's functions of the track (docs/model.md §3): the stationary set (inverse FFT of the
//! receptances; speed independent, cached on disk) and the moving Green's function sampled
//! from it along the wheel's path for one speed and direction.

mod codec;
pub mod moving;
pub mod stationary;

pub use moving::{MovingGreen, Sampling};
pub use stationary::{GreenInfo, GreenSettings, StationaryGreen, GREEN_FORMAT_VERSION};

use crate::cache::{Cache, CacheKey, Outcome};
use crate::study::{TrackConfig, TrackKind};
use crate::track::TrackModel;
use crate::{Error, Result};
use std::path::Path;
use std::sync::Arc;

/// Cache kind of the stationary sets.
pub const CACHE_KIND: &str = "green";

/// The inputs that determine a stationary set, as the cache key's readable JSON: the track
/// parameters that the chosen track kind uses (the contents' hash, not the path, of a
/// section table) and the Green's settings.
pub fn cache_inputs(
    track: &TrackConfig,
    settings: &GreenSettings,
    study_dir: &Path,
) -> Result<serde_json::Value> {
    let mut t = serde_json::to_value(track).expect("track config serialises");
    let obj = t.as_object_mut().expect("track config is a table");
    match track.kind {
        TrackKind::Lumped => obj.retain(|k, _| k == "kind" || k.starts_with("lumped_")),
        TrackKind::Fe => {
            obj.retain(|k, _| !k.starts_with("lumped_"));
            if let Some(p) = &track.section_table {
                let path = study_dir.join(p);
                let bytes = std::fs::read(&path).map_err(|e| {
                    Error::input(
                        "",
                        "track.section_table",
                        format!("cannot read {}: {e}", path.display()),
                    )
                })?;
                obj.insert(
                    "section_table".into(),
                    blake3::hash(&bytes).to_hex().to_string().into(),
                );
            }
        }
    }
    let mut g = serde_json::to_value(settings).expect("settings serialise");
    if track.kind == TrackKind::Lumped {
        // Position-independent: the excitation range does not matter.
        let o = g.as_object_mut().unwrap();
        o.remove("x_min");
        o.remove("x_max");
        o.remove("max_speed");
    }
    Ok(serde_json::json!({ "track": t, "green": g }))
}

/// The stationary set of a track, from the cache or computed (and then stored).
pub fn load_or_build(
    cache: &Cache,
    track_cfg: &TrackConfig,
    settings: &GreenSettings,
    study_dir: &Path,
    origin: &str,
) -> Result<(Arc<StationaryGreen>, Outcome)> {
    let key = CacheKey::new(
        CACHE_KIND,
        GREEN_FORMAT_VERSION,
        cache_inputs(track_cfg, settings, study_dir)?,
    );
    let (bytes, outcome) = cache.get_or_build(&key, || {
        let track = TrackModel::from_config(track_cfg, study_dir, origin)?;
        Ok(StationaryGreen::compute(&track, settings)?.to_bytes())
    })?;
    Ok((Arc::new(StationaryGreen::from_bytes(&bytes)?), outcome))
}
