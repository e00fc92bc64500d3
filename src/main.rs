//! The `firehair` command line.

fn main() {
    println!("{}", firehair::build_info::long_version());
}
