fn main() -> std::process::ExitCode {
    kagami::cli::main()
}
