use clap::Parser;

fn main() {
    // Printing into a closed pipe (`kanagawa params | head`) ends the
    // program quietly, as command-line tools do, instead of panicking.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = kanagawa::cli::Cli::parse();
    if let Err(error) = kanagawa::cli::run(cli) {
        eprintln!("error: {error:#}");
        std::process::exit(1);
    }
}
