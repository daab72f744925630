fn main() {
    std::process::exit(xytable::cli::main());
}
