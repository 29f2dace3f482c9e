//! `hint-radio`: fly the committed intent ẋ = A(x − x*) from each new pose,
//! yield to pushes, and zero the velocity when an input goes stale (the loop
//! is `hint_radio::service`).

mod cli;

use anyhow::Result;
use clap::Parser;
use cli::{Args, Cmd};
use hint_radio::config::RadioConfig;
use hint_radio::estop_latch::EStopLatch;
use tracing::info;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    if let Some(Cmd::FakeCrazyflie { listen }) = &args.command {
        #[cfg(feature = "crazyflie")]
        return hint_radio::crazyflie::fake::serve_and_log(*listen);
        #[cfg(not(feature = "crazyflie"))]
        anyhow::bail!(
            "fake-crazyflie {listen}: this hint-radio was built without the `crazyflie` feature"
        );
    }
    let latch = args.estop_latch.as_deref().map(EStopLatch::new);
    if let Some(Cmd::Estop { reset, reason }) = &args.command {
        // The e-stop needs no config: a broken one must not keep it from stopping.
        let bus = args.service.open_bus("hint-radio")?;
        return hint_radio::estop_latch::send_estop(&bus, *reset, reason, latch.as_ref());
    }
    // Validated before anything opens: a bad value ends here, naming it.
    let file: RadioConfig = args.service.config()?;
    let bus = args.service.open_bus("hint-radio")?;
    info!(link = ?file.link, control = ?file.control, crazyflie = ?file.crazyflie, "hint-radio: configured");
    let link = hint_radio::link::open(&file)?;
    hint_radio::service::run(&bus, file.control, link, latch)
}
