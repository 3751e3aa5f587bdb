//! Any text as a family file beside the shipped families (so that a base scene such as
//! `../scenes/s018_walk_in.toml` resolves): no panic, a refusal names a place in the text
//! or a setting, and a family that loads builds its first draw under every method.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../benchmarks/fuzz.toml");
    match workcell_study::parse_family(text, &path) {
        Err(errors) => {
            let lines = text.lines().count().max(1);
            for e in &errors.0 {
                assert!(
                    e.setting.is_some() || (e.line >= 1 && e.line <= lines + 1),
                    "{e}"
                );
            }
        }
        Ok(family) => {
            for method in &family.methods {
                assert!(family.scene(0, method).is_ok());
            }
        }
    }
});
