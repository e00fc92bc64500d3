//! The README's parameter reference is generated from the parameter
//! declarations; this test keeps the two in step. Run with
//! `FIREHAIR_BLESS=1 cargo test --test readme` to rewrite the section.

use firehair::scene::reference;

const START: &str = "<!-- parameter-reference -->\n";
const END: &str = "<!-- /parameter-reference -->";

#[test]
fn readme_parameter_reference_matches_the_code() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let a = readme.find(START).expect("README has the start marker") + START.len();
    let b = readme.find(END).expect("README has the end marker");
    let generated = reference::markdown();
    if readme[a..b] != generated {
        if std::env::var_os("FIREHAIR_BLESS").is_some() {
            let updated = format!("{}{}{}", &readme[..a], generated, &readme[b..]);
            std::fs::write(path, updated).unwrap();
        } else {
            panic!(
                "README.md's parameter reference is out of date: run \
                 `FIREHAIR_BLESS=1 cargo test --test readme` and commit README.md"
            );
        }
    }
}

#[test]
fn ci_runs_the_readme_test_command() {
    let ci = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/.ci/run")).unwrap();
    assert!(
        ci.contains("test-command"),
        ".ci/run reads the README's test command"
    );
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for marker in ["<!-- run-command -->", "<!-- test-command -->"] {
        assert!(readme.contains(marker), "README lacks {marker}");
    }
}
