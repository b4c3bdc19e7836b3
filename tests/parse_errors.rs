//! Every malformed input gets an error naming file, line and column, what was found and
//! what was expected; none panics.

use paprsek::scene::{parse_str, Diagnostic};

mod common;

/// A valid scene; the tests below break one thing in it at a time.
const VALID: &str = "\
scene file version 1.0
Number of lights: 1
Number of objects: 2
Number of materials: 1

<Camera>
  position: 0, 0, 10
  direction: 0, 0, -1
  up direction: 0, 1, 0
  right direction: 1, 0, 0
  zoom: 100
<end>

<Sphere>
  position: 0, 0, 0
  radius: 1
  color: 0.5, 0.5, 0.5
  material: 1
<end>

<Triangle>
  vertices: -5, -1, -5; -5, -1, 5; 5, -1, 5
  color: 0.2, 0.3, 0.4
  material: 1
<end>

<Light>
  position: 5, 5, 5
  color: 1, 1, 1
<end>

<Material>
  shininess: 10
  specular: 50
  reflection: 0.5
  refraction: 1.5
  transparency: 0
<end>
";

fn error_of(text: &str) -> Diagnostic {
    common::record_seed("scene", text.as_bytes());
    match parse_str(text, "bad.txt") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            let d = e.diagnostic().clone();
            assert_eq!(d.file, "bad.txt");
            let hint = if d.hint.is_empty() {
                String::new()
            } else {
                format!("; {}", d.hint)
            };
            // The first mistake is the message's first line; any others follow it.
            assert_eq!(
                e.to_string().lines().next().unwrap(),
                format!(
                    "bad.txt:{}:{}: expected {}, found {}{hint}",
                    d.line, d.column, d.expected, d.found
                )
            );
            d
        }
    }
}

/// Replaces the one occurrence of `from` in the valid scene.
fn with(from: &str, to: &str) -> String {
    assert_eq!(VALID.matches(from).count(), 1, "{from:?} must occur once");
    VALID.replacen(from, to, 1)
}

#[track_caller]
fn expect(text: &str, line: usize, column: usize, expected: &str, found: &str) {
    let d = error_of(text);
    assert_eq!((d.line, d.column), (line, column), "{d}");
    assert!(
        d.expected.contains(expected),
        "expected part {expected:?} not in: {d}"
    );
    assert!(d.found.contains(found), "found part {found:?} not in: {d}");
}

#[test]
fn the_valid_scene_parses() {
    let parsed = parse_str(VALID, "ok.txt").unwrap();
    assert!(parsed.warnings.is_empty());
    assert_eq!(parsed.scene.object_count(), 2);
}

#[test]
fn header_lines() {
    expect("", 1, 1, "scene file version", "end of file");
    expect(
        &with("scene file version 1.0", "scene version 1.0"),
        1,
        1,
        "scene file version",
        "scene version",
    );
    expect(
        &with("scene file version 1.0", "scene file version 2.0"),
        1,
        20,
        "version 1.0",
        "version 2.0",
    );
    expect(
        &with("scene file version 1.0", "scene file version one"),
        1,
        20,
        "version number",
        "one",
    );
    expect(
        &with("Number of lights: 1", "Number of light: 1"),
        2,
        1,
        "Number of lights",
        "Number of light",
    );
    expect(
        &with("Number of lights: 1", "Number of lights 1"),
        2,
        18,
        "`:`",
        "1",
    );
    expect(
        &with("Number of objects: 2", "Number of objects: two"),
        3,
        20,
        "whole number of objects",
        "two",
    );
    expect(
        &with("Number of objects: 2", "Number of objects: -2"),
        3,
        20,
        "not negative",
        "-2",
    );
    expect(
        &with(
            "Number of objects: 2",
            "Number of objects: 99999999999999999999999",
        ),
        3,
        20,
        "below 2^64",
        "9999",
    );
    // The header is exactly four lines.
    let missing = VALID.replacen("Number of materials: 1\n", "", 1);
    expect(&missing, 5, 1, "Number of materials", "<Camera>");
}

#[test]
fn spaces_are_free_but_structure_is_not() {
    let spaced = VALID
        .replace("Number of lights: 1", "  Number   of lights  :   1  ")
        .replace("up direction: 0, 1, 0", "\tup   direction :0,1 ,  0")
        .replace("<end>", " <  end >\r");
    let parsed = parse_str(&spaced, "spaced.txt").unwrap();
    assert_eq!(parsed.scene.lights.len(), 1);
    let commented = VALID.replace("\n\n", "\n# a comment\n\n   # another\n");
    assert!(parse_str(&commented, "c.txt").is_ok());
}

#[test]
fn header_counts_must_agree_with_the_blocks() {
    expect(
        &with("Number of objects: 2", "Number of objects: 3"),
        3,
        20,
        "3 objects, as the header says",
        "2 objects",
    );
    expect(
        &with("Number of lights: 1", "Number of lights: 0"),
        2,
        19,
        "0 lights",
        "1 lights",
    );
    expect(
        &with("Number of materials: 1", "Number of materials: 2"),
        4,
        22,
        "2 materials",
        "1 materials",
    );
}

#[test]
fn a_huge_header_count_allocates_nothing_and_is_reported() {
    expect(
        &with("Number of objects: 2", "Number of objects: 4000000000"),
        3,
        20,
        "4000000000 objects",
        "2 objects",
    );
    expect(
        &with(
            "Number of lights: 1",
            "Number of lights: 18446744073709551615",
        ),
        2,
        19,
        "18446744073709551615 lights",
        "1 lights",
    );
}

#[test]
fn unknown_blocks_and_properties() {
    expect(
        &with("<Light>", "<Lamp>"),
        27,
        1,
        "<Light>, <Sphere>",
        "<Lamp>",
    );
    expect(
        &with("  radius: 1", "  radus: 1"),
        16,
        3,
        "one of `position`, `radius`",
        "`radus`",
    );
    expect(
        &with("  radius: 1", "  zoom: 1"),
        16,
        3,
        "<Sphere> property",
        "belongs in a <Camera> block",
    );
    expect(
        &with("  radius: 1", "  radius 1"),
        16,
        3,
        "`name: value`",
        "radius 1",
    );
    expect(
        &with("<Light>", "position: 1, 2, 3\n<Light>"),
        27,
        1,
        "a block start",
        "position",
    );
}

#[test]
fn duplicate_and_missing_properties() {
    expect(
        &with("  radius: 1\n", "  radius: 1\n  radius: 2\n"),
        17,
        3,
        "each property once",
        "first at line 16",
    );
    expect(
        &with("  radius: 1\n", ""),
        18,
        1,
        "property `radius` in the sphere that starts at line 14",
        "<end>",
    );
    expect(
        &with("  zoom: 100\n", ""),
        11,
        1,
        "property `zoom`",
        "<end>",
    );
}

#[test]
fn blocks_must_end() {
    let unterminated = VALID.trim_end().strip_suffix("<end>").unwrap().to_owned();
    let lines = unterminated.lines().count();
    let d = error_of(&unterminated);
    assert!(
        d.expected
            .contains("<end> closing the <Material> block opened at line 32"),
        "{d}"
    );
    assert_eq!(d.found, "end of file");
    assert_eq!(d.line, lines + 1);
    expect(
        &with(
            "  material: 1\n<end>\n\n<Triangle>",
            "  material: 1\n\n<Triangle>",
        ),
        20,
        1,
        "<next> or <end> closing the <Sphere> block",
        "<Triangle>",
    );
    expect(
        &with("  zoom: 100\n", "  zoom: 100\n<next>\n"),
        12,
        1,
        "a scene has one camera",
        "<next>",
    );
    expect(
        &with("<Light>", "<end>\n<Light>"),
        27,
        1,
        "a block start",
        "<end>",
    );
}

#[test]
fn numbers_must_be_finite_numbers() {
    expect(
        &with("  radius: 1", "  radius: one"),
        16,
        11,
        "a number",
        "one",
    );
    expect(
        &with("  radius: 1", "  radius: NaN"),
        16,
        11,
        "finite",
        "NaN",
    );
    expect(
        &with("  radius: 1", "  radius: inf"),
        16,
        11,
        "finite",
        "inf",
    );
    expect(
        &with("  radius: 1", "  radius: -infinity"),
        16,
        11,
        "finite",
        "-infinity",
    );
    expect(
        &with("  radius: 1", "  radius: 1e999"),
        16,
        11,
        "magnitude",
        "1e999",
    );
    expect(
        &with("  radius: 1", "  radius: 1e31"),
        16,
        11,
        "magnitude",
        "1e31",
    );
    expect(
        &with("  radius: 1", "  radius: "),
        16,
        11,
        "a value for `radius`",
        "nothing",
    );
    expect(
        &with("  color: 0.5, 0.5, 0.5", "  color: 0.5, 0.5x, 0.5"),
        17,
        15,
        "a number",
        "0.5x",
    );
    expect(
        &with("  shininess: 10", "  shininess: 10.5"),
        33,
        14,
        "whole number",
        "10.5",
    );
}

#[test]
fn arity() {
    expect(
        &with("  color: 0.5, 0.5, 0.5", "  color: 0.5, 0.5"),
        17,
        10,
        "3 numbers",
        "2 item(s)",
    );
    expect(
        &with("  color: 0.5, 0.5, 0.5", "  color: 0.5, 0.5, 0.5, 0.5"),
        17,
        10,
        "3 numbers",
        "4 item(s)",
    );
    expect(
        &with(
            "  vertices: -5, -1, -5; -5, -1, 5; 5, -1, 5",
            "  vertices: -5, -1, -5; -5, -1, 5",
        ),
        22,
        13,
        "3 vertices",
        "2 group(s)",
    );
    expect(
        &with(
            "  vertices: -5, -1, -5; -5, -1, 5; 5, -1, 5",
            "  vertices: -5, -1, -5; -5, -1; 5, -1, 5",
        ),
        22,
        25,
        "3 numbers",
        "2 item(s)",
    );
}

#[test]
fn material_numbers() {
    expect(
        &with(
            "  color: 0.5, 0.5, 0.5\n  material: 1",
            "  color: 0.5, 0.5, 0.5\n  material: 0",
        ),
        18,
        13,
        "from 1 to 1",
        "material 0",
    );
    expect(
        &with(
            "  color: 0.2, 0.3, 0.4\n  material: 1",
            "  color: 0.2, 0.3, 0.4\n  material: 2",
        ),
        24,
        13,
        "from 1 to 1",
        "material 2",
    );
}

#[test]
fn value_ranges() {
    expect(
        &with("  radius: 1", "  radius: 0"),
        16,
        11,
        "greater than 0",
        "radius 0",
    );
    expect(
        &with("  radius: 1", "  radius: -2"),
        16,
        11,
        "greater than 0",
        "radius -2",
    );
    expect(
        &with("  color: 0.5, 0.5, 0.5", "  color: 0.5, 1.5, 0.5"),
        17,
        15,
        "from 0 to 1",
        "1.5",
    );
    expect(
        &with("  color: 1, 1, 1", "  color: 1, -1, 1"),
        29,
        13,
        "at least 0",
        "-1",
    );
    expect(
        &with("  reflection: 0.5", "  reflection: 1.5"),
        35,
        15,
        "from 0 to 1",
        "1.5",
    );
    expect(
        &with("  transparency: 0", "  transparency: -0.1"),
        37,
        17,
        "from 0 to 1",
        "-0.1",
    );
    expect(
        &with("  refraction: 1.5", "  refraction: 0"),
        36,
        15,
        "greater than 0",
        "0",
    );
    expect(
        &with("  specular: 50", "  specular: 101"),
        34,
        13,
        "from 0 to 100",
        "101",
    );
    expect(
        &with("  zoom: 100", "  zoom: -1"),
        11,
        9,
        "greater than 0",
        "zoom -1",
    );
}

#[test]
fn camera_vectors() {
    expect(
        &with("  direction: 0, 0, -1", "  direction: 0, 0, 0"),
        8,
        14,
        "non-zero `direction`",
        "zero vector",
    );
    expect(
        &with("  up direction: 0, 1, 0", "  up direction: 0, 1, -0.1"),
        9,
        17,
        "perpendicular to `direction`",
        "degrees",
    );
    expect(
        &with("  right direction: 1, 0, 0", "  right direction: 1, 1, 0"),
        10,
        20,
        "`right direction` perpendicular to `up direction`",
        "45.000 degrees",
    );
    // Off by a rounding error is fine.
    assert!(parse_str(
        &with("  up direction: 0, 1, 0", "  up direction: 0, 1, 0.0005"),
        "x"
    )
    .is_ok());
}

#[test]
fn the_camera_is_required_and_single() {
    let start = VALID.find("<Camera>").unwrap();
    let end = VALID.find("<Sphere>").unwrap();
    let without = format!("{}{}", &VALID[..start], &VALID[end..]);
    let d = error_of(&without);
    assert!(d.expected.contains("a <Camera> block"), "{d}");
    let camera = &VALID[start..end];
    expect(
        &format!("{VALID}{camera}"),
        39,
        1,
        "one <Camera> block (the first starts at line 6)",
        "a second <Camera>",
    );
}

#[test]
fn screen_block() {
    let screen = "<Screen>\n  width: 64\n  height: 48\n  depth: 2\n<end>\n";
    let parsed = parse_str(&format!("{VALID}{screen}"), "s").unwrap();
    let s = parsed.scene.screen.unwrap();
    assert_eq!((s.width, s.height, s.depth), (64, 48, 2));
    expect(
        &format!("{VALID}{}", screen.replace("width: 64", "width: 0")),
        40,
        10,
        "`width` from 1 to 16384",
        "width 0",
    );
    expect(
        &format!("{VALID}{}", screen.replace("depth: 2", "depth: 65")),
        42,
        10,
        "`depth` from 0 to 64",
        "depth 65",
    );
    expect(
        &format!(
            "{VALID}{}",
            screen.replace("width: 64\n  height: 48", "width: 16384\n  height: 16384")
        ),
        41,
        11,
        "pixels",
        "268435456",
    );
    expect(
        &format!("{VALID}{screen}{screen}"),
        44,
        1,
        "one <Screen> block",
        "second",
    );
}

#[test]
fn a_zero_area_triangle_is_a_warning() {
    let text = with(
        "-5, -1, -5; -5, -1, 5; 5, -1, 5",
        "0, 0, 0; 1, 1, 1; 2, 2, 2",
    );
    let parsed = parse_str(&text, "w.txt").unwrap();
    assert_eq!(parsed.warnings.len(), 1);
    let w = &parsed.warnings[0];
    assert_eq!((w.line, w.column), (22, 13));
    assert!(w.found.contains("zero area"), "{w}");
}

#[test]
fn columns_count_characters_not_bytes() {
    expect(
        &with("  radius: 1", "  radius: ž1"),
        16,
        11,
        "a number",
        "ž1",
    );
    expect(
        &with("  radius: 1", "  ž: 1"),
        16,
        3,
        "<Sphere> property",
        "`ž`",
    );
}

#[test]
fn no_input_panics() {
    // Every prefix of the valid file, and every single-byte deletion, is an error or a
    // scene: never a panic.
    for cut in 0..VALID.len() {
        let _ = parse_str(&VALID[..cut], "p");
        let mut s = VALID.to_owned();
        s.remove(cut);
        let _ = parse_str(&s, "p");
    }
}

#[test]
fn misspellings_get_a_did_you_mean() {
    for (from, to, hint) in [
        ("  radius: 1", "  raduis: 1", "did you mean `radius`?"),
        (
            "  color: 1, 1, 1",
            "  colour: 1, 1, 1",
            "did you mean `color`?",
        ),
        ("<Sphere>", "<sphere>", "did you mean <Sphere>?"),
        ("<Light>", "<Lihgt>", "did you mean <Light>?"),
        // Other tools' names, too far for the edit distance.
        ("  zoom: 100", "  fov: 50", "did you mean `field of view`?"),
        (
            "  radius: 1",
            "  center: 1, 2, 3",
            "did you mean `position`?",
        ),
    ] {
        let d = error_of(&with(from, to));
        assert_eq!(d.hint, hint, "{d}");
        assert!(d.to_string().ends_with(&format!("; {hint}")), "{d}");
    }
    // A closing tag, inside a list block.
    let text = VALID.replacen("<end>\n\n<Triangle>", "<edn>\n\n<Triangle>", 1);
    assert_eq!(error_of(&text).hint, "did you mean <end>?");
    // Nothing close: no guess.
    assert_eq!(error_of(&with("  radius: 1", "  wobble: 1")).hint, "");
    assert_eq!(error_of(&with("<Sphere>", "<Cube>")).hint, "");
}

#[test]
fn trailing_comments_are_ignored() {
    let commented = VALID
        .replacen("  radius: 1", "  radius: 1   # one unit", 1)
        .replacen("Number of lights: 1", "Number of lights: 1 # the sun", 1)
        .replacen("<Sphere>", "<Sphere>  # the ball", 1)
        .replacen("<end>", "<end> # camera done", 1);
    assert_eq!(
        parse_str(&commented, "c.txt").unwrap(),
        parse_str(VALID, "c.txt").unwrap()
    );
    // Columns still point into the line as written.
    expect(
        &with("  radius: 1", "  radius: x # why"),
        16,
        11,
        "number",
        "`x`",
    );
}

#[test]
fn a_skewed_camera_gets_the_corrected_vector() {
    for (from, to, hint) in [
        (
            "  up direction: 0, 1, 0",
            "  up direction: 0, 1, -0.1",
            "for example `up direction: 0, 1.004988, 0`",
        ),
        (
            "  right direction: 1, 0, 0",
            "  right direction: 1, 1, 0",
            "for example `right direction: 1.414214, 0, 0`",
        ),
    ] {
        let d = error_of(&with(from, to));
        assert_eq!(d.hint, hint, "{d}");
        // The suggestion, pasted in, is accepted.
        let fixed = hint
            .trim_start_matches("for example `")
            .trim_end_matches('`');
        assert!(
            parse_str(&with(from, &format!("  {fixed}")), "x").is_ok(),
            "{fixed}"
        );
    }
}

/// The thesis camera of VALID in the look-at form: at (0, 0, 10) looking at the origin,
/// up +y, and the field of view its zoom of 100 gives on the default 800-pixel Screen.
fn look_at_camera(extra: &str) -> String {
    let fov = 2.0 * (400.0f64 / 100.0).atan().to_degrees();
    let start = VALID.find("<Camera>").unwrap();
    let end = VALID.find("<Sphere>").unwrap();
    format!(
        "{}<Camera>\n  position: 0, 0, 10\n  look at: 0, 0, 0\n  up: 0, 2, 0\n  field of view: {fov}\n{extra}<end>\n\n{}",
        &VALID[..start],
        &VALID[end..]
    )
}

#[test]
fn the_look_at_camera_is_the_thesis_camera_it_names() {
    let thesis = parse_str(VALID, "t.txt").unwrap().scene;
    let look = parse_str(&look_at_camera(""), "l.txt").unwrap().scene;
    let (a, b) = (thesis.camera, look.camera);
    assert_eq!(a.position, b.position);
    for (x, y) in [(a.direction, b.direction), (a.up, b.up), (a.right, b.right)] {
        assert!((x - y).length() < 1e-12, "{x} and {y}");
    }
    assert!((a.zoom - b.zoom).abs() < 1e-9, "{} and {}", a.zoom, b.zoom);
    // Written back, it is in the thesis's form, and reads back the same.
    let written = paprsek::scene::write_scene(&look);
    assert!(written.contains("right direction:") && !written.contains("look at"));
    assert_eq!(parse_str(&written, "w.txt").unwrap().scene, look);
}

#[test]
fn the_two_camera_forms_do_not_mix_and_are_checked() {
    let d = error_of(&look_at_camera("  zoom: 100\n"));
    assert!(d.found.contains("`zoom`, the thesis form's"), "{d}");
    assert!(
        d.expected.contains("`look at`, `up`, `field of view`"),
        "{d}"
    );
    let d = error_of(&look_at_camera("").replace("  up: 0, 2, 0\n", ""));
    assert!(d.expected.contains("property `up`"), "{d}");
    let d = error_of(&look_at_camera("").replace("up: 0, 2, 0", "up: 0, 0, -3"));
    assert!(d.expected.contains("not along the line"), "{d}");
    let d = error_of(&look_at_camera("").replace("look at: 0, 0, 0", "look at: 0, 0, 10"));
    assert!(d.expected.contains("other than `position`"), "{d}");
    let fov = look_at_camera("");
    let at = fov.find("field of view: ").unwrap() + "field of view: ".len();
    let end = at + fov[at..].find('\n').unwrap();
    let d = error_of(&format!("{}180{}", &fov[..at], &fov[end..]));
    assert!(d.expected.contains("between 0 and 180 degrees"), "{d}");
}

#[test]
fn every_mistake_is_named_at_once_up_to_a_limit() {
    // Three mistakes: two in the sphere (a misspelt and a bad value), one in the light.
    let text = with("  radius: 1", "  raduis: 1\n  color: red").replacen(
        "  color: 1, 1, 1",
        "  color: 1, 1",
        1,
    );
    common::record_seed("scene", text.as_bytes());
    let e = parse_str(&text, "bad.txt").unwrap_err();
    let lines: Vec<(usize, usize)> = e.all().map(|d| (d.line, d.column)).collect();
    assert_eq!(lines, [(16, 3), (17, 10), (30, 10)], "{e}");
    let said = e.to_string();
    assert_eq!(said.lines().count(), 3, "{said}");
    assert!(
        said.lines()
            .skip(1)
            .all(|l| l.starts_with("error: bad.txt:")),
        "{said}"
    );
    // No echo of them: the counts (2 objects, 1 light) are not checked once one is wrong.
    assert!(!said.contains("as the header says"), "{said}");
    // A line that opens no block is one mistake; the blocks after it are still read.
    let stray = VALID
        .replacen("<Sphere>", "radius: 1\n<Sphere>", 1)
        .replacen("  shininess: 10", "  shininess: ten", 1);
    let e = parse_str(&stray, "bad.txt").unwrap_err();
    assert_eq!(e.all().count(), 2, "{e}");
    // At most MAX_SCENE_ERRORS.
    let many = VALID.replacen(
        "  zoom: 100",
        &"  zoom: x\n".repeat(paprsek::diagnostic::MAX_SCENE_ERRORS + 5),
        1,
    );
    let e = parse_str(&many, "bad.txt").unwrap_err();
    assert_eq!(
        e.all().count(),
        paprsek::diagnostic::MAX_SCENE_ERRORS,
        "{e}"
    );
}
