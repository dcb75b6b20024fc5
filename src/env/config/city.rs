//! The procedural-city argument (`city`): a dict of the generator's parameters.

use crate::env::arguments::*;
use crate::env::value::{Value, number_of};
use crate::error::{Result, config_err};
use crate::world::CityParams;

/// Procedural-city parameters from a `city` dict (unnamed keys keep their defaults), checked.
pub fn city_params(v: &Value) -> Result<CityParams> {
    let mut p = CityParams::default();
    let names = || {
        CITY_KEYS
            .iter()
            .map(|k| k.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Value::Dict(d) = v else {
        return Err(config_err(format!(
            "city must be a dict of {}; got {v}",
            names()
        )));
    };
    for (k, x) in d {
        let what = format!("city[{k:?}]");
        let n = number_of(&what, x)?;
        let Some(f) = city_field(&mut p, k) else {
            return Err(config_err(format!(
                "unknown city key {k:?}; allowed: {}",
                names()
            )));
        };
        *f = n;
    }
    p.validate().map_err(|e| config_err(format!("city: {e}")))?;
    Ok(p)
}

/// The field of `p` behind city key `key` (a row of [`CITY_KEYS`]).
pub(crate) fn city_field<'a>(p: &'a mut CityParams, key: &str) -> Option<&'a mut f64> {
    Some(match key {
        "size_x" => &mut p.size_x_m,
        "size_y" => &mut p.size_y_m,
        "block_min" => &mut p.block_min_m,
        "block_max" => &mut p.block_max_m,
        "street_min" => &mut p.street_min_m,
        "street_max" => &mut p.street_max_m,
        "density" => &mut p.density,
        "height_min" => &mut p.height_min_m,
        "height_max" => &mut p.height_max_m,
        "ceiling" => &mut p.ceiling_m,
        "cruise_altitude" => &mut p.cruise_altitude_m,
        "setback" => &mut p.setback_max_m,
        "walls" => &mut p.walls,
        "turn" => &mut p.turn_deg,
        "shapes" => &mut p.shapes,
        _ => return None,
    })
}
