//! airframes/plane.toml with its `[aero]` in the function form of
//! tests/data/airframes/plane_functions_aero.toml: the plane written both ways (shared by
//! tests/aero_functions.rs and the benches).

/// The text of the function-form plane airframe.
pub fn plane_functions_text() -> String {
    let read = |rel: &str| {
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel))
            .unwrap_or_else(|e| panic!("{rel}: {e}"))
    };
    let mut plane: toml::Table = toml::from_str(&read("airframes/plane.toml")).expect("toml");
    let aero: toml::Table =
        toml::from_str(&read("tests/data/airframes/plane_functions_aero.toml")).expect("toml");
    plane.insert("aero".to_string(), aero["aero"].clone());
    toml::to_string(&plane).expect("serialises")
}
