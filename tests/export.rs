//! `export` on a solved sample through the CLI: every pose format parsed
//! back with a real parser (roxmltree, yaml-rust2, a shell-word split) gives
//! the result's transform to 1e-9, on the sample's pose and on one with
//! clearly different roll, pitch and yaw. Clouds, the report and errors are
//! in `tests/export_files.rs`.

mod export_common;

use export_common::*;

#[test]
fn urdf_round_trips_the_pose() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "urdf", dir.path());
        let doc = roxmltree::Document::parse(&text).unwrap();
        let robot = doc.root_element();
        assert_eq!(robot.tag_name().name(), "robot");
        let links: Vec<&str> = robot
            .children()
            .filter(|n| n.has_tag_name("link"))
            .filter_map(|n| n.attribute("name"))
            .collect();
        assert_eq!(links, ["laser_positioning", "laser_acquisition"]);
        let joint = robot.children().find(|n| n.has_tag_name("joint")).unwrap();
        assert_eq!(joint.attribute("type"), Some("fixed"));
        assert_eq!(
            joint.attribute("name"),
            Some("laser_positioning_to_laser_acquisition")
        );
        let child = |tag: &str| joint.children().find(|n| n.has_tag_name(tag)).unwrap();
        assert_eq!(child("parent").attribute("link"), Some("laser_positioning"));
        assert_eq!(child("child").attribute("link"), Some("laser_acquisition"));
        let origin = child("origin");
        let xyz = floats(origin.attribute("xyz").unwrap());
        let rpy = floats(origin.attribute("rpy").unwrap());
        assert_is_result(&result, three(&xyz), three(&rpy), "urdf");
        assert!(text.contains("maps child-frame points into the parent frame"));
        assert!(text.contains(&result.created));
    }
}

#[test]
fn xacro_round_trips_through_its_properties() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "xacro", dir.path());
        let doc = roxmltree::Document::parse(&text).unwrap();
        let xacro_ns = "http://www.ros.org/wiki/xacro";
        let properties: std::collections::HashMap<String, String> = doc
            .descendants()
            .filter(|n| {
                n.tag_name().name() == "property" && n.tag_name().namespace() == Some(xacro_ns)
            })
            .map(|n| {
                (
                    n.attribute("name").unwrap().to_string(),
                    n.attribute("value").unwrap().to_string(),
                )
            })
            .collect();
        assert_eq!(properties.len(), 6);
        let substitute = |attr: &str| -> Vec<f64> {
            attr.split_whitespace()
                .map(|word| {
                    let name = word
                        .strip_prefix("${")
                        .and_then(|w| w.strip_suffix('}'))
                        .unwrap_or_else(|| panic!("{word} is not a property"));
                    properties[name].parse().unwrap()
                })
                .collect()
        };
        let origin = doc
            .descendants()
            .find(|n| n.has_tag_name("origin"))
            .unwrap();
        let xyz = substitute(origin.attribute("xyz").unwrap());
        let rpy = substitute(origin.attribute("rpy").unwrap());
        assert_is_result(&result, three(&xyz), three(&rpy), "xacro");
    }
}

/// POSIX-ish shell words: whitespace-separated, with '…', "…" and \ escapes.
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    word.push(q);
                }
            }
            '"' => {
                in_word = true;
                while let Some(q) = chars.next() {
                    match q {
                        '"' => break,
                        '\\' => word.extend(chars.next()),
                        q => word.push(q),
                    }
                }
            }
            '\\' => {
                in_word = true;
                word.extend(chars.next());
            }
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The value after `--flag` in ROS 2 words.
fn flag<'a>(words: &'a [String], name: &str) -> &'a str {
    let i = words.iter().position(|w| w == name).unwrap();
    &words[i + 1]
}

fn ros2_pose(words: &[String]) -> ([f64; 3], [f64; 3]) {
    let f = |n: &str| flag(words, n).parse::<f64>().unwrap();
    (
        [f("--x"), f("--y"), f("--z")],
        [f("--roll"), f("--pitch"), f("--yaw")],
    )
}

#[test]
fn tf2_ros2_command_and_launch_snippet_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "tf2-ros2", dir.path());
        let commands: Vec<&str> = text
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .collect();
        assert_eq!(
            commands.len(),
            1,
            "one command outside comments: {commands:?}"
        );
        let words = shell_words(commands[0]);
        assert_eq!(
            &words[..4],
            ["ros2", "run", "tf2_ros", "static_transform_publisher"]
        );
        assert_eq!(flag(&words, "--frame-id"), "laser_positioning");
        assert_eq!(flag(&words, "--child-frame-id"), "laser_acquisition");
        let (xyz, rpy) = ros2_pose(&words);
        assert_is_result(&result, xyz, rpy, "ros2 command");
        // The launch snippet: the Python list of arguments, commented.
        let launch = text
            .lines()
            .find(|l| l.contains("arguments=["))
            .expect("launch snippet");
        assert!(launch.starts_with('#'));
        assert!(
            text.contains("package='tf2_ros'")
                && text.contains("executable='static_transform_publisher'")
        );
        let list = launch
            .split_once("arguments=[")
            .and_then(|(_, rest)| rest.rsplit_once(']'))
            .unwrap()
            .0;
        let launch_words = shell_words(&list.replace(',', " "));
        assert_eq!(launch_words, words[4..]);
    }
}

#[test]
fn tf_ros1_positional_order_is_yaw_pitch_roll() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "tf-ros1", dir.path());
        assert!(text.contains("YAW PITCH ROLL"), "{text}");
        let line = text
            .lines()
            .find(|l| l.starts_with("rosrun "))
            .expect("rosrun line");
        let words = shell_words(line);
        assert_eq!(
            &words[..3],
            ["rosrun", "tf2_ros", "static_transform_publisher"]
        );
        let args = &words[3..];
        assert_eq!(args.len(), 8, "{args:?}");
        let v: Vec<f64> = args[..6].iter().map(|a| a.parse().unwrap()).collect();
        // Positional 4, 5, 6 (1-based) are yaw, pitch, roll.
        let (xyz, rpy) = ([v[0], v[1], v[2]], [v[5], v[4], v[3]]);
        assert_is_result(&result, xyz, rpy, "ros1 rosrun");
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(v[3], result.rpy[2]), "4th is yaw");
        assert!(close(v[4], result.rpy[1]), "5th is pitch");
        assert!(close(v[5], result.rpy[0]), "6th is roll");
        assert_eq!(&args[6..], ["laser_positioning", "laser_acquisition"]);
        // The roslaunch line (commented) has the same arguments.
        let node_line = text
            .lines()
            .find(|l| l.contains("<node pkg=\"tf2_ros\""))
            .expect("roslaunch line");
        let xml = node_line.trim_start_matches('#').trim();
        let doc = roxmltree::Document::parse(xml).unwrap();
        let node = doc.root_element();
        assert_eq!(node.attribute("type"), Some("static_transform_publisher"));
        assert_eq!(shell_words(node.attribute("args").unwrap()), args);
    }
    // The tilted pose really tells the orders apart.
    let [roll, pitch, yaw] = tilted_pose().rpy_rad;
    assert!((roll - yaw).abs() > 0.1 && (roll - pitch).abs() > 0.1 && (pitch - yaw).abs() > 0.1);
}

#[test]
fn autoware_yaml_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    for (path, result) in results(dir.path()) {
        let text = export_file(&path, "autoware-yaml", dir.path());
        assert!(text.starts_with('#'));
        let docs = yaml_rust2::YamlLoader::load_from_str(&text).unwrap();
        let entry = &docs[0]["laser_positioning"]["laser_acquisition"];
        let get = |k: &str| {
            entry[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{k} is not a float: {:?}", entry[k]))
        };
        let xyz = [get("x"), get("y"), get("z")];
        let rpy = [get("roll"), get("pitch"), get("yaw")];
        assert_is_result(&result, xyz, rpy, "autoware yaml");
    }
}
