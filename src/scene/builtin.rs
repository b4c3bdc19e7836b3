//! The thesis's scenes (`scenes/thesis/`) carried in the binary, so that `bench thesis`
//! and anything else that needs them works from any folder.

/// Every scene of `scenes/thesis/` by name (the file stem), with its text.
pub const THESIS_SCENES: [(&str, &str); 7] = [
    ("example", include_str!("../../scenes/thesis/example.txt")),
    ("house0", include_str!("../../scenes/thesis/house0.txt")),
    ("house1", include_str!("../../scenes/thesis/house1.txt")),
    ("house2", include_str!("../../scenes/thesis/house2.txt")),
    ("house3", include_str!("../../scenes/thesis/house3.txt")),
    ("test", include_str!("../../scenes/thesis/test.txt")),
    ("time", include_str!("../../scenes/thesis/time.txt")),
];

/// The built-in scene called `name`.
pub fn thesis_scene(name: &str) -> Option<&'static str> {
    THESIS_SCENES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_scenes_are_the_files_and_all_of_them() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/thesis");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "txt"))
            .map(|p| p.file_stem().unwrap().to_str().unwrap().to_owned())
            .collect();
        files.sort();
        let names: Vec<&str> = THESIS_SCENES.iter().map(|(n, _)| *n).collect();
        assert_eq!(files, names, "every file of scenes/thesis is built in");
        for (name, text) in THESIS_SCENES {
            let file = std::fs::read_to_string(format!("{dir}/{name}.txt")).unwrap();
            assert_eq!(file, text, "{name}");
            crate::scene::parse_str(text, name).unwrap();
        }
    }
}
