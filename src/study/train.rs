//! `[train]`: the train whose pass-by the noise stage hears (`crate::noise::passby`).
//!
//! The train is a list of axles, given either directly, `axle_positions_m` (m behind the
//! front of the train, with `length_m` the train's length), or as `cars`, each with its
//! length, its bogie centres (m behind the car's front end) and its bogie wheelbase: every
//! bogie has two axles at ± wheelbase/2 about its centre. A bogie at a car's end shared
//! with the next car (a Jacobs bogie of an articulated train) is listed by one of the two
//! cars only.
//!
//! **Default** (neither field given): an articulated four-car passenger train with five
//! Jacobs bogies, i.e. 10 axles (A: the layout of a four-car articulated EMU; car bodies
//! 20.5 + 17 + 17 + 20.5 m, bogie pitch 17 m, the end bogies 3.5 m from the train's ends,
//! wheelbase 2.7 m; 75 m long). Each axle meets the crossing at its own time, at the job's
//! speed; the speed is the job's `vehicle.speed_kmh`, not a field of this table.
//!
//! The default table is left out of the job's canonical parameters (see
//! [`StudyFile`](super::StudyFile)'s `train` field), so adding the table did not change any
//! job id; any other train gives its jobs other ids, since their pass-by results differ.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `[train]`: the axles of the passing train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Axle positions (m behind the front of the train), ascending; instead of `cars`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axle_positions_m: Option<Vec<f64>>,
    /// Train length (m), with `axle_positions_m` only: the pass-by time ℓ/V of L_Aeq.
    /// Default: the last axle position plus the first (equal overhangs at both ends).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub length_m: Option<f64>,
    /// The cars, front to rear; instead of `axle_positions_m`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cars: Option<Vec<CarConfig>>,
}

/// One car of `[train].cars`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CarConfig {
    /// Car length over its ends (m).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub length_m: f64,
    /// Bogie centres (m behind the car's front end), in [0, length_m].
    pub bogie_centres_m: Vec<f64>,
    /// Distance between the two axles of a bogie (m).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub bogie_wheelbase_m: f64,
}

/// A train resolved to its axles.
#[derive(Debug, Clone, PartialEq)]
pub struct Train {
    /// Axle positions (m behind the front of the train), ascending.
    pub axles_m: Vec<f64>,
    /// Train length ℓ (m).
    pub length_m: f64,
}

/// The default train's cars (see the module doc; (A)).
pub fn default_cars() -> Vec<CarConfig> {
    let car = |length_m: f64, bogie_centres_m: Vec<f64>| CarConfig {
        length_m,
        bogie_centres_m,
        bogie_wheelbase_m: 2.7,
    };
    vec![
        car(20.5, vec![3.5, 20.5]),
        car(17.0, vec![17.0]),
        car(17.0, vec![17.0]),
        car(20.5, vec![17.0]),
    ]
}

impl TrainConfig {
    /// Whether this is the default table (neither field written).
    pub fn is_default(&self) -> bool {
        *self == TrainConfig::default()
    }

    /// The axles and the length; errors name `train.…` and the reason (`origin`: the study
    /// file).
    pub fn resolve(&self, origin: &str) -> crate::Result<Train> {
        let bad = |field: &str, reason: String| Err(crate::Error::input(origin, field, reason));
        match (&self.axle_positions_m, &self.cars) {
            (Some(_), Some(_)) => bad(
                "train.cars",
                "give either train.axle_positions_m or train.cars, not both".into(),
            ),
            (Some(axles), None) => {
                if axles.is_empty() {
                    return bad("train.axle_positions_m", "needs at least one axle".into());
                }
                if let Some(x) = axles.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                    return bad(
                        "train.axle_positions_m",
                        format!("positions are metres behind the train's front, ≥ 0; found {x}"),
                    );
                }
                if let Some(w) = axles.windows(2).find(|w| w[1] <= w[0]) {
                    return bad(
                        "train.axle_positions_m",
                        format!("must be strictly ascending, found {} then {}", w[0], w[1]),
                    );
                }
                let last = axles[axles.len() - 1];
                let length = self.length_m.unwrap_or(last + axles[0]);
                if !(length.is_finite() && length > 0.0 && length >= last) {
                    return bad(
                        "train.length_m",
                        format!(
                            "the train's length must be positive and reach its last axle at {last} m, \
                             found {length} m{}",
                            if self.length_m.is_none() { " (the default, last + first axle position)" } else { "" }
                        ),
                    );
                }
                Ok(Train {
                    axles_m: axles.clone(),
                    length_m: length,
                })
            }
            (None, cars) => {
                if self.length_m.is_some() {
                    return bad(
                        "train.length_m",
                        "belongs to train.axle_positions_m; the cars' lengths give the train's"
                            .into(),
                    );
                }
                let default;
                let cars = match cars {
                    Some(c) => c,
                    None => {
                        default = default_cars();
                        &default
                    }
                };
                axles_of_cars(cars)
                    .map_err(|(field, reason)| crate::Error::input(origin, &field, reason))
            }
        }
    }
}

/// The axles of a list of cars (module doc); an error is (field, reason).
fn axles_of_cars(cars: &[CarConfig]) -> std::result::Result<Train, (String, String)> {
    if cars.is_empty() {
        return Err(("train.cars".into(), "needs at least one car".into()));
    }
    let mut axles = Vec::new();
    let mut front = 0.0;
    for (i, car) in cars.iter().enumerate() {
        let field = |name: &str| format!("train.cars[{i}].{name}");
        if !(car.length_m.is_finite() && car.length_m > 0.0) {
            return Err((
                field("length_m"),
                format!("must be positive, found {}", car.length_m),
            ));
        }
        let a = car.bogie_wheelbase_m;
        if !(a.is_finite() && a > 0.0) {
            return Err((
                field("bogie_wheelbase_m"),
                format!("must be positive, found {a}"),
            ));
        }
        if let Some(c) = car
            .bogie_centres_m
            .iter()
            .find(|c| !(c.is_finite() && **c >= 0.0 && **c <= car.length_m))
        {
            return Err((
                field("bogie_centres_m"),
                format!("must lie on the car, in [0, {}] m, found {c}", car.length_m),
            ));
        }
        for c in &car.bogie_centres_m {
            axles.push(front + c - a / 2.0);
            axles.push(front + c + a / 2.0);
        }
        front += car.length_m;
    }
    if axles.is_empty() {
        return Err((
            "train.cars".into(),
            "no car has a bogie: the train has no axle".into(),
        ));
    }
    axles.sort_by(f64::total_cmp);
    if let Some(w) = axles.windows(2).find(|w| w[1] - w[0] < 1e-6) {
        return Err((
            "train.cars".into(),
            format!(
                "two axles coincide at {} m behind the front: a bogie shared by two cars is listed by one of them only",
                w[0]
            ),
        ));
    }
    Ok(Train {
        axles_m: axles,
        length_m: front,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reason(t: &TrainConfig) -> (String, String) {
        match t.resolve("s.toml") {
            Err(crate::Error::Input { field, reason, .. }) => (field, reason),
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn the_default_train_has_four_cars_and_ten_axles() {
        let t = TrainConfig::default().resolve("s.toml").unwrap();
        assert_eq!(t.axles_m.len(), 10);
        assert_eq!(t.length_m, 75.0);
        // Five bogies, 17 m apart, the first 3.5 m behind the front; 2.7 m wheelbase.
        for (b, pair) in t.axles_m.chunks(2).enumerate() {
            let centre = 3.5 + 17.0 * b as f64;
            assert!((pair[0] - (centre - 1.35)).abs() < 1e-12, "{pair:?}");
            assert!((pair[1] - (centre + 1.35)).abs() < 1e-12, "{pair:?}");
        }
        assert!(TrainConfig::default().is_default());
    }

    #[test]
    fn axle_positions_and_their_errors() {
        let t = TrainConfig {
            axle_positions_m: Some(vec![2.0, 4.5]),
            ..TrainConfig::default()
        };
        assert_eq!(t.resolve("s").unwrap().length_m, 6.5);
        let mut bad = t.clone();
        bad.axle_positions_m = Some(vec![4.5, 2.0]);
        let (f, r) = reason(&bad);
        assert_eq!(f, "train.axle_positions_m");
        assert!(r.contains("ascending"), "{r}");
        bad.axle_positions_m = Some(vec![]);
        assert_eq!(reason(&bad).0, "train.axle_positions_m");
        bad.axle_positions_m = Some(vec![0.0]);
        let (f, r) = reason(&bad);
        assert_eq!(f, "train.length_m");
        assert!(r.contains("default"), "{r}");
        bad.length_m = Some(1.0);
        assert_eq!(bad.resolve("s").unwrap().length_m, 1.0);
        bad.cars = Some(default_cars());
        assert!(reason(&bad).1.contains("not both"));
    }

    #[test]
    fn cars_and_their_errors() {
        let mut cars = default_cars();
        cars[1].bogie_centres_m = vec![0.0];
        let t = TrainConfig {
            cars: Some(cars.clone()),
            ..TrainConfig::default()
        };
        let (f, r) = reason(&t);
        assert_eq!(f, "train.cars");
        assert!(r.contains("coincide"), "{r}");
        cars[1].bogie_centres_m = vec![18.0];
        let t = TrainConfig {
            cars: Some(cars.clone()),
            ..TrainConfig::default()
        };
        assert_eq!(reason(&t).0, "train.cars[1].bogie_centres_m");
        cars[1].bogie_centres_m = vec![17.0];
        cars[2].bogie_wheelbase_m = 0.0;
        let t = TrainConfig {
            cars: Some(cars),
            ..TrainConfig::default()
        };
        assert_eq!(reason(&t).0, "train.cars[2].bogie_wheelbase_m");
    }
}
