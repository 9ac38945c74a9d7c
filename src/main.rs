use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = glint::cli::Cli::parse();
    glint::interrupt::install();
    match glint::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            if glint::interrupt::requested() {
                std::process::ExitCode::from(glint::interrupt::EXIT_CODE)
            } else {
                std::process::ExitCode::FAILURE
            }
        }
    }
}
