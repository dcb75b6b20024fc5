#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| drone_buildings::fuzz_targets::geojson(data));
