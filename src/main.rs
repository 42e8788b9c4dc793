use clap::Parser;

fn main() {
    let cli = kanagawa::cli::Cli::parse();
    if let Err(error) = kanagawa::cli::run(cli) {
        eprintln!("error: {error:#}");
        std::process::exit(1);
    }
}
