//! The choice of waveform format by the file's extension, and the trace that writes it.

use super::fst::FstTrace;
use super::scope::WaveOptions;
use super::vcd::VcdTrace;
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use crate::sim::Trace;
use std::io::{Seek, Write};
use std::path::Path;

/// A waveform file format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaveFormat {
    /// Value change dump (IEEE 1364 §18), text: `.vcd`.
    Vcd,
    /// GTKWave's Fast Signal Trace, compressed binary: `.fst`.
    Fst,
}

impl WaveFormat {
    /// The format of a waveform path: `.vcd` or `.fst` (in any case); any other extension is an
    /// error naming the path.
    pub fn of_path(path: &Path) -> Result<WaveFormat> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("vcd") => Ok(WaveFormat::Vcd),
            Some("fst") => Ok(WaveFormat::Fst),
            other => Err(Error::new(format!(
                "a waveform file ends in .vcd (text) or .fst (compressed), not {}",
                match other {
                    Some(e) => format!("`.{e}`"),
                    None => "no extension".to_string(),
                }
            ))
            .in_file(path.display().to_string())),
        }
    }

    /// The file extension of this format, without its dot.
    pub fn extension(self) -> &'static str {
        match self {
            WaveFormat::Vcd => "vcd",
            WaveFormat::Fst => "fst",
        }
    }

    /// Writes the header of `netlist`'s waveform in this format to `out` and returns the trace
    /// that writes its value changes (which may run on a thread of its own, see
    /// [`super::offload`]); `name` labels errors.
    pub fn trace<'a, W: Write + Seek + Send + 'a>(
        self,
        out: W,
        netlist: &Netlist,
        name: &str,
        options: &WaveOptions,
    ) -> Result<Box<dyn Trace + Send + 'a>> {
        Ok(match self {
            WaveFormat::Vcd => Box::new(VcdTrace::with_options(out, netlist, name, options)?),
            WaveFormat::Fst => Box::new(FstTrace::with_options(out, netlist, name, options)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(
            WaveFormat::of_path(Path::new("a/b.vcd")).unwrap(),
            WaveFormat::Vcd
        );
        assert_eq!(
            WaveFormat::of_path(Path::new("b.FST")).unwrap(),
            WaveFormat::Fst
        );
        let bad = WaveFormat::of_path(Path::new("w.ghw"))
            .unwrap_err()
            .to_string();
        assert!(bad.contains("w.ghw") && bad.contains("`.ghw`"), "{bad}");
        for format in [WaveFormat::Vcd, WaveFormat::Fst] {
            let path = Path::new("w").with_extension(format.extension());
            assert_eq!(WaveFormat::of_path(&path).unwrap(), format);
        }
        let none = WaveFormat::of_path(Path::new("wave"))
            .unwrap_err()
            .to_string();
        assert!(none.contains("no extension"), "{none}");
    }
}
