//! Pipelines compiled into the binary, so that `glint` runs with no files at hand. Their text is
//! the files under `pipelines/`.

/// A built-in pipeline.
#[derive(Debug)]
pub struct Builtin {
    /// Name, the file's stem.
    pub name: &'static str,
    /// The RON text.
    pub text: &'static str,
}

/// Every built-in pipeline.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "fig2_cosn",
        text: include_str!("../pipelines/fig2_cosn.ron"),
    },
    Builtin {
        name: "fig5_exp2",
        text: include_str!("../pipelines/fig5_exp2.ron"),
    },
    Builtin {
        name: "fig2_cheb2",
        text: include_str!("../pipelines/fig2_cheb2.ron"),
    },
    Builtin {
        name: "fig2_rangered",
        text: include_str!("../pipelines/fig2_rangered.ron"),
    },
    Builtin {
        name: "fig2_onepct",
        text: include_str!("../pipelines/fig2_onepct.ron"),
    },
    Builtin {
        name: "exp2_cheb2",
        text: include_str!("../pipelines/exp2_cheb2.ron"),
    },
    Builtin {
        name: "exp2_rangered",
        text: include_str!("../pipelines/exp2_rangered.ron"),
    },
    Builtin {
        name: "exp2_cubic",
        text: include_str!("../pipelines/exp2_cubic.ron"),
    },
    Builtin {
        name: "exp2_pwl8",
        text: include_str!("../pipelines/exp2_pwl8.ron"),
    },
    Builtin {
        name: "fig5_paper",
        text: include_str!("../pipelines/fig5_paper.ron"),
    },
    Builtin {
        name: "fig2_paper",
        text: include_str!("../pipelines/fig2_paper.ron"),
    },
    Builtin {
        name: "cosn_visual",
        text: include_str!("../pipelines/cosn_visual.ron"),
    },
    Builtin {
        name: "shade_rsqrt",
        text: include_str!("../pipelines/shade_rsqrt.ron"),
    },
    Builtin {
        name: "shade_blinn",
        text: include_str!("../pipelines/shade_blinn.ron"),
    },
    Builtin {
        name: "shade_phong",
        text: include_str!("../pipelines/shade_phong.ron"),
    },
    Builtin {
        name: "fig2_cosn_gated",
        text: include_str!("../pipelines/fig2_cosn_gated.ron"),
    },
    Builtin {
        name: "shade_blinn_gated",
        text: include_str!("../pipelines/shade_blinn_gated.ron"),
    },
    Builtin {
        name: "shade_phong_gated",
        text: include_str!("../pipelines/shade_phong_gated.ron"),
    },
];

/// The pipeline `glint` runs when none is named: the paper's Fig. 2 cos^n block.
pub const DEFAULT: &str = "fig2_cosn";

/// The built-in named `name`, with or without its `.ron` extension and folder.
pub fn find(name: &str) -> Option<&'static Builtin> {
    let stem = std::path::Path::new(name).file_stem()?.to_str()?;
    BUILTINS.iter().find(|b| b.name == stem)
}

/// How errors name a built-in's text.
pub fn display_name(builtin: &Builtin) -> String {
    format!("<built-in>/{}.ron", builtin.name)
}

/// The built-ins' names, for messages.
pub fn names() -> String {
    BUILTINS
        .iter()
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}
