//! `glint export rom`: the hex files read back by Icarus Verilog's `$readmemh` hold every ROM
//! word of every shipped pipeline, and the binary images unpack to the same words.

mod common;

use common::{have_tool, temp_dir};
use glint::component::Primitive;
use std::process::Command;

#[test]
fn readmemh_and_the_packed_image_hold_every_word() {
    let dir = temp_dir("rom-images");
    let use_iverilog = have_tool("iverilog");
    let mut roms = 0;
    for builtin in glint::builtin::BUILTINS {
        let net = glint::netlist::load(builtin.name).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_glint"))
            .args(["export", "rom", builtin.name, "-o"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        for node in &net.nodes {
            let Primitive::Rom(rom) = &node.kind else {
                continue;
            };
            roms += 1;
            let stem = node.name.replace('.', "__");
            let width = rom.format.width as usize;
            let bytes = std::fs::read(dir.join(format!("{stem}.bin"))).unwrap();
            let unpacked: Vec<u64> = (0..rom.words.len())
                .map(|i| {
                    (0..width).fold(0, |acc, b| {
                        let bit = i * width + b;
                        acc | (((bytes[bit / 8] >> (bit % 8)) & 1) as u64) << b
                    })
                })
                .collect();
            assert_eq!(unpacked, rom.words, "{}: binary image", node.name);
            if !use_iverilog {
                continue;
            }
            let tb = format!(
                "module tb;\n  reg [{}:0] mem [0:{}];\n  integer i;\n  initial begin\n    $readmemh(\"{stem}.hex\", mem);\n    for (i = 0; i < {}; i = i + 1) $display(\"%h\", mem[i]);\n    $finish;\n  end\nendmodule\n",
                width - 1,
                rom.words.len() - 1,
                rom.words.len()
            );
            std::fs::write(dir.join("tb.v"), tb).unwrap();
            let built = Command::new("iverilog")
                .args(["-o", "tb.vvp", "tb.v"])
                .current_dir(&dir)
                .status()
                .unwrap();
            assert!(built.success());
            let run = Command::new("vvp")
                .args(["-n", "tb.vvp"])
                .current_dir(&dir)
                .output()
                .unwrap();
            let words: Vec<u64> = String::from_utf8_lossy(&run.stdout)
                .lines()
                .filter(|l| !l.is_empty() && !l.contains("$finish"))
                .map(|l| {
                    u64::from_str_radix(l.trim(), 16)
                        .unwrap_or_else(|_| panic!("{}: `{l}`", node.name))
                })
                .collect();
            assert_eq!(words, rom.words, "{}: $readmemh", node.name);
        }
    }
    assert!(roms >= 3, "the shipped pipelines have ROMs to check");
    std::fs::remove_dir_all(&dir).unwrap();
}
