//! `magswim`: the command-line binary (see `magswim --help` and the README).

fn main() -> std::process::ExitCode {
    magswim::cli::main()
}
