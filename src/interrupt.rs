//! Ctrl-C: the first interrupt asks long runs to stop at their next check, so that they unwind
//! through their errors and every unfinished output file is removed, not left half-written.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Exit status after an interrupt (128 + SIGINT).
pub const EXIT_CODE: u8 = 130;

/// Installs the handler; a second Ctrl-C while stopping ends the process at once.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            std::process::exit(EXIT_CODE as i32);
        }
    });
}

/// Whether an interrupt has been asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// An error if an interrupt has been asked for: long loops call this now and then.
pub fn check() -> Result<()> {
    if requested() {
        Err(Error::new(
            "interrupted: no output file was written or changed",
        ))
    } else {
        Ok(())
    }
}
