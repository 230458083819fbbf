// Used by the subcommands' `--plot FILE.svg` once they are wired in.
#[allow(dead_code)]
mod plot;

fn main() {
    println!("Hello, world!");
}
