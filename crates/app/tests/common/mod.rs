//! Running the `workcell` binary as a user does.

#![allow(dead_code)]

use std::process::Command;

use arrow_array::RecordBatch;
use arrow_array::cast::AsArray;
use arrow_schema::DataType;

/// Runs `workcell` with `args`; returns (exit code, stdout, stderr).
pub fn workcell(args: &[&str]) -> (i32, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args(args)
        .output()
        .expect("run workcell");
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// Writes `text` as the scene file `<name>.toml` in a folder of this test process.
pub fn scene_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The cells of a table's rows as text (floats as their bits, so that equal means the same
/// to the last digit), the wall-clock columns left out.
pub fn cells(batch: &RecordBatch) -> Vec<Vec<String>> {
    let schema = batch.schema();
    (0..batch.num_rows())
        .map(|i| {
            schema
                .fields()
                .iter()
                .zip(batch.columns())
                .filter(|(f, _)| !matches!(f.name().as_str(), "wall_time_s" | "real_time_factor"))
                .map(|(field, column)| {
                    if column.is_null(i) {
                        return format!("{}=null", field.name());
                    }
                    let text = match field.data_type() {
                        DataType::UInt64 => column
                            .as_primitive::<arrow_array::types::UInt64Type>()
                            .value(i)
                            .to_string(),
                        DataType::Int64 => column
                            .as_primitive::<arrow_array::types::Int64Type>()
                            .value(i)
                            .to_string(),
                        // Bits, so that equal means the same to the last digit.
                        DataType::Float64 => column
                            .as_primitive::<arrow_array::types::Float64Type>()
                            .value(i)
                            .to_bits()
                            .to_string(),
                        DataType::Boolean => column.as_boolean().value(i).to_string(),
                        DataType::Utf8 => column.as_string::<i32>().value(i).to_string(),
                        other => panic!("unexpected column type {other}"),
                    };
                    format!("{}={text}", field.name())
                })
                .collect()
        })
        .collect()
}

/// Runs the scene file `scene` headless, its metrics to `metrics`; returns the run's
/// smallest robot–object distance.
pub fn rerun_min_distance(scene: &std::path::Path, metrics: &std::path::Path) -> f64 {
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--no-record",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{stdout}{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(metrics).unwrap()).unwrap();
    json["min_distance_m"]["overall"]
        .as_f64()
        .expect("a distance")
}

/// The number of messages of the `.rrd` file at `path`; panics when one does not decode.
pub fn decode_rrd(path: &std::path::Path) -> usize {
    use re_sdk::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd file");
    let mut count = 0;
    for message in decoder {
        let _decoded = message.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        count += 1;
    }
    count
}
