//! The benches' own options after `--`: `--NAME N`.

/// The whole number after `name` on the command line, or `default`.
#[allow(dead_code)] // used by some benches only
pub fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name} {v}: a whole number"))
        })
}

/// The word after `name` on the command line, if given.
#[allow(dead_code)] // used by some benches only
pub fn word(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    let i = args.iter().position(|a| a == name)?;
    args.get(i + 1).cloned()
}
