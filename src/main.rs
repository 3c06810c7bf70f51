//! `magswim`: the command-line binary (see `magswim --help` and docs/manual.md).

fn main() -> std::process::ExitCode {
    magswim::numerics::allocator::keep_large_blocks_on_heap();
    magswim::cli::main()
}
