//! hint-gesture: a camera (or a video) → MediaPipe hand landmarks → a held
//! pointing gesture → a directional hint on the bus (the loop is
//! `hint_gesture::service`). `--detect` runs images offline and prints JSON
//! lines (`hint_gesture::offline`).

use anyhow::Result;
use clap::Parser;
use hint_gesture::cli::Args;
use tracing::info;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    // Validated before anything opens: a bad value ends here, naming it.
    let cfg = args.config()?;
    if !args.detect.is_empty() {
        return hint_gesture::offline::detect(&cfg, &args.detect);
    }
    info!(config = %serde_json::to_string(&cfg)?, "hint-gesture starting");
    // Before any thread starts (ONNX Runtime's, the bus's).
    hint_gesture::capture::prepare_fifo_options(&hint_gesture::capture::SourceSpec::parse(
        &cfg.source,
    ));
    let bus = args.bus_args(&cfg).open_bus("hint-gesture")?;
    hint_gesture::service::run(&bus, cfg, args.run_options())
}
