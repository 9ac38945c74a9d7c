//! `glint specialize --scene`: the constraints a scene's quantised pixels put on a shading
//! pipeline (constants where every pixel gives a port the same code, else the range of codes),
//! the specialised pipeline rendering every pixel of its scene as the general one does (each
//! through its own render binding), the targets on the one-material scenes, and the written file
//! accepted by `check`, `report --compare`, `export verilog`, `render`, Icarus bit for bit.

mod common;

use common::{glint, ok, temp_dir};
use glint::kernel::Program;
use glint::netlist::Netlist;
use glint::render::{self, Binding};
use glint::scene;
use glint::specialize::scene::constraints;
use glint::specialize::{specialize, verify, Bound};

/// Each pipeline's own binding over the scene: quantised, simulated, the output codes.
fn render_codes(net: &Netlist, scene: &scene::Scene, frame: &scene::Frame) -> Vec<u64> {
    let binding = Binding::new(net).unwrap();
    let rows = render::quantise(net, &binding, scene, frame).unwrap();
    render::simulate(&Program::new(net), &rows, &mut |_| {})
        .unwrap()
        .outputs
}

fn bound<'a>(c: &'a glint::specialize::Constraints, port: &str) -> &'a Bound {
    &c.ports.iter().find(|(p, _)| p == port).unwrap().1
}

#[test]
fn every_shipped_scene_renders_the_same_through_its_specialised_pipeline() {
    let general = glint::specialize::load_general("shade_blinn").unwrap();
    for name in ["teapot", "torus", "spheres", "backlit"] {
        let scene = scene::load(name).unwrap();
        let over = constraints(&general, &scene).unwrap();
        let s = specialize(&general, &over.constraints).unwrap();
        // Every pixel, on the general pipeline's rows.
        let check = verify::check_pixels(&general, &s.netlist, &over.rows).unwrap();
        assert_eq!(check.mismatches, 0, "{name}: {:?}", check.first_mismatch);
        assert_eq!(check.pixels, over.rows.len());
        // Rendered through each pipeline's own binding (the specialised one's narrowed ports).
        let frame = scene::front_end(&scene);
        assert_eq!(
            render_codes(&general, &scene, &frame),
            render_codes(&s.netlist, &scene, &frame),
            "{name}"
        );
        // The box the file declares is checked too.
        let e = verify::check(&general, &s.netlist, 4000, 3, verify::Backend::Kernel).unwrap();
        assert_eq!(e.mismatches, 0, "{name}: {:?}", e.first_mismatch);
        // Per-pixel vectors stay ranges; the light's direction and intensity are constants.
        for port in ["nx", "ny", "nz", "vx", "vy", "vz"] {
            assert!(
                matches!(bound(&over.constraints, port), Bound::Range(..)),
                "{name} {port}"
            );
        }
        for port in ["lx", "ly", "lz", "il_r", "ia_g"] {
            assert!(
                matches!(bound(&over.constraints, port), Bound::Const(_)),
                "{name} {port}"
            );
        }
        let (before, after) = (
            glint::report::report(&general, 1.0),
            glint::report::report(&s.netlist, 1.0),
        );
        assert!(after.gates < before.gates, "{name}");
        if over.materials.len() == 1 {
            // One material: n, ka, kd, ks are constants, and the targets hold.
            for port in ["n", "ka_r", "kd_g", "ks_b"] {
                assert!(
                    matches!(bound(&over.constraints, port), Bound::Const(_)),
                    "{name} {port}"
                );
            }
            assert!(
                2 * after.rom_bits <= before.rom_bits,
                "{name}: {} of {} ROM bits",
                after.rom_bits,
                before.rom_bits
            );
            assert!(s.ron.contains("is absorbed before any output"), "{name}");
        } else {
            // Several materials: what they share is constant, n keeps the range they span.
            assert!(
                matches!(bound(&over.constraints, "n"), Bound::Range(..)),
                "{name}"
            );
        }
        assert!(s.ron.contains(&format!("Constraints from scene `{name}`")));
    }
}

#[test]
fn a_scene_that_drives_no_port_or_covers_nothing_is_an_error() {
    let scene = scene::load("teapot").unwrap();
    let err = constraints(
        &glint::specialize::load_general("fig2_cosn").unwrap(),
        &scene,
    )
    .unwrap_err();
    assert!(err.to_string().contains("input `cos`"), "{err}");
}

#[test]
fn the_command_writes_a_scene_pipeline_every_command_accepts() {
    let dir = temp_dir("specialize-scene-cli");
    let out = ok(&glint(
        &dir,
        &[
            "specialize",
            "shade_blinn",
            "--scene",
            "torus",
            "-o",
            "t.ron",
            "--check-rows",
            "3000",
            "--json",
        ],
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(json["scene"]["scene"], "torus");
    assert_eq!(json["scene"]["pixel_check"]["mismatches"], 0);
    assert!(json["scene"]["pixels"].as_u64().unwrap() > 10_000);
    assert!(
        json["after"]["rom_bits"].as_u64().unwrap() * 2
            <= json["before"]["rom_bits"].as_u64().unwrap()
    );
    let text = std::fs::read_to_string(dir.join("t.ron")).unwrap();
    assert!(text.contains("//   - n = 60 (code 60, u10.0)"), "{text}");
    assert!(
        text.contains("(name: \"nx\", format: \"s2.14\", min: "),
        "{text}"
    );
    ok(&glint(&dir, &["check", "t.ron"]));
    let report = ok(&glint(
        &dir,
        &[
            "report",
            "--no-yosys",
            "--compare",
            "shade_blinn",
            "t.ron",
            "--json",
        ],
    ));
    let report: serde_json::Value = serde_json::from_str(&report).unwrap();
    let v = report["variants"].as_array().unwrap();
    assert_eq!(v[1]["pipeline"], "shade_blinn_specialized");
    assert_eq!(v[0]["rom_bits"], json["before"]["rom_bits"]);
    assert_eq!(v[1]["rom_bits"], json["after"]["rom_bits"]);
    let verilog = ok(&glint(&dir, &["export", "verilog", "t.ron"]));
    assert!(verilog.contains("module shade_blinn_specialized"));
    // Rendering the scene through both gives the same image, byte for byte.
    ok(&glint(&dir, &["render", "torus", "-o", "general.png"]));
    ok(&glint(
        &dir,
        &[
            "render",
            "torus",
            "--pipeline",
            "t.ron",
            "-o",
            "special.png",
        ],
    ));
    assert_eq!(
        std::fs::read(dir.join("general.png")).unwrap(),
        std::fs::read(dir.join("special.png")).unwrap()
    );
    // A stimulus outside the declared ranges is refused, naming its row and column.
    let header: Vec<String> = json["scene"]["ports"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["port"].as_str().unwrap().to_string())
        .collect();
    let values: Vec<String> = json["scene"]["ports"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            if p["port"] == "vz" {
                "-1".to_string()
            } else {
                p["min"].to_string()
            }
        })
        .collect();
    std::fs::write(
        dir.join("out.csv"),
        format!("{}\n{}\n", header.join(","), values.join(",")),
    )
    .unwrap();
    let refused = glint(&dir, &["sim", "t.ron", "--stimulus", "out.csv", "--no-vcd"]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("row 1 column `vz`"), "{err}");
    assert!(err.contains("outside the port's range"), "{err}");
    // --scene with --const, an unknown scene: errors, nothing written.
    for (args, says) in [
        (
            vec!["--scene", "torus", "--const", "n=3"],
            "cannot be used with",
        ),
        (vec!["--scene", "nosuch"], "nosuch"),
    ] {
        let mut a = vec!["specialize", "shade_blinn", "-o", "bad.ron"];
        a.extend(args);
        let r = glint(&dir, &a);
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(says), "{err}");
        assert!(!dir.join("bad.ron").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_specialised_pipeline_matches_icarus_bit_for_bit() {
    let Some(iverilog) = common::hdl::tool("iverilog") else {
        return;
    };
    let general = glint::specialize::load_general("shade_blinn").unwrap();
    let over = constraints(&general, &scene::load("teapot").unwrap()).unwrap();
    let s = specialize(&general, &over.constraints).unwrap();
    let net = &s.netlist;
    let dir = common::hdl::scratch("specialize-scene-iverilog");
    let stimulus = common::Stimuli::new(600, 11).edges_first().build(net);
    let file = common::hdl::export(net, &dir, &Default::default());
    common::hdl::check_results(net, &stimulus, &dir, &iverilog, &[file]);
    std::fs::remove_dir_all(&dir).unwrap();
}
