use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = glint::cli::Cli::parse();
    match glint::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
