//! The nearest known name to a misspelt one, for "did you mean …?" in
//! scene errors, as cargo and clap suggest: the candidate with the fewest
//! edits (insertions, deletions, substitutions and swaps of two neighbouring
//! characters, the optimal-string-alignment distance), if it takes at most a
//! third of the word's length (and at least one edit); the first such
//! candidate in declaration order on a tie.
//!
//! ```ignore
//! // (private module: used by the scene's error messages)
//! assert_eq!(nearest("voxel_sise", ["dissipation", "voxel_size"]), Some("voxel_size"));
//! assert_eq!(nearest("colour", ["voxel_size"]), None);
//! ```

/// Optimal-string-alignment edit distance between `a` and `b`, by
/// characters.
fn distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a.is_empty() {
        return b.len();
    }
    let w = b.len() + 1;
    // Three rows of the table: i − 2, i − 1 and i.
    let mut rows = vec![vec![0usize; w]; 3];
    rows[1] = (0..w).collect();
    for i in 1..=a.len() {
        let (cur, prev, prev2) = (i % 3, (i + 2) % 3, (i + 1) % 3);
        rows[cur][0] = i;
        for j in 1..w {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (rows[prev][j] + 1)
                .min(rows[cur][j - 1] + 1)
                .min(rows[prev][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(rows[prev2][j - 2] + 1);
            }
            rows[cur][j] = d;
        }
    }
    rows[a.len() % 3][b.len()]
}

/// The candidate nearest to `word` within a third of its length in edits,
/// if any (see the module doc).
pub(super) fn nearest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = distance(word, c);
        if d <= limit && best.map_or(true, |(b, _)| d < b) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_count_each_kind_of_edit_once() {
        assert_eq!(distance("voxel_sise", "voxel_size"), 1); // substitution
        assert_eq!(distance("shreding", "shredding"), 1); // insertion
        assert_eq!(distance("dissipattion", "dissipation"), 1); // deletion
        assert_eq!(distance("dissiaption", "dissipation"), 1); // swap
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("abc", ""), 3);
        assert_eq!(distance("same", "same"), 0);
        assert_eq!(distance("kitten", "sitting"), 3);
    }

    #[test]
    fn the_nearest_close_candidate_is_suggested_and_a_far_one_is_not() {
        let keys = ["dissipation", "voxel_size", "vorticity", "shredding"];
        assert_eq!(nearest("voxel_sise", keys), Some("voxel_size"));
        assert_eq!(nearest("shreding", keys), Some("shredding"));
        assert_eq!(nearest("VOXEL_SIZE", keys), None); // ten edits
        assert_eq!(nearest("colour", keys), None);
        // Short words get one edit.
        assert_eq!(nearest("pyr", ["pyro", "hair"]), Some("pyro"));
        assert_eq!(nearest("px", ["pyro"]), None);
        // A tie goes to the first declared.
        assert_eq!(nearest("abd", ["abc", "abe"]), Some("abc"));
    }
}
