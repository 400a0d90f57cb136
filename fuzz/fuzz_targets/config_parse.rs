//! Arbitrary bytes as a task file (and as an override value): parsing must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skimmer::TaskConfig;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = TaskConfig::from_toml_str(text, &toml::Table::new());
        // The same text as the value of an override of the built-in task.
        if let Ok(v) = format!("v = {text}").parse::<toml::Table>() {
            if let Some(val) = v.get("v") {
                let mut t = toml::Table::new();
                t.insert("q_max".into(), val.clone());
                let _ = TaskConfig::builtin("takeoff", &t);
            }
        }
    }
});
