//! Counts in English: "1 track", "2 tracks".

/// `n` and the noun in the number `n` takes: `counted(1, "track", "tracks")` is "1 track".
pub fn counted(n: usize, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(counted(1, "track", "tracks"), "1 track");
        assert_eq!(counted(0, "track", "tracks"), "0 tracks");
        assert_eq!(counted(2, "class", "classes"), "2 classes");
    }
}
