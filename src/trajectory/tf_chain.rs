//! The tf tree of a bag as far as a trajectory needs it: the edges
//! (parent → child, with message counts, static or not), the chain of links
//! from one frame to another (each link used forwards or inverted), and the
//! chain's poses composed at the stamps of its busiest dynamic link.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::fmt;

use nalgebra::Isometry3;

use super::Trajectory;

/// A frame id as tf2 spells it: ROS 1's leading `/` dropped.
pub fn normalise_frame(id: &str) -> &str {
    id.trim_start_matches('/')
}

/// Whether a tf topic carries static transforms (`/tf_static`, latched).
pub fn is_static_topic(topic: &str) -> bool {
    topic.ends_with("tf_static")
}

/// One parent → child edge of the bag's tf tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TfEdge {
    pub parent: String,
    pub child: String,
    /// Transforms of this edge in the bag (all tf topics).
    pub messages: u64,
    /// Constant: only on `/tf_static`, or sent once on `/tf` (latched).
    pub is_static: bool,
}

impl fmt::Display for TfEdge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_static {
            write!(f, "{}→{} (static)", self.parent, self.child)
        } else {
            write!(f, "{}→{} ({})", self.parent, self.child, self.messages)
        }
    }
}

/// The edges as a list for an error message: "odom→base_link (1200), base_link→laser (static)".
pub fn describe_edges(edges: &[TfEdge]) -> String {
    if edges.is_empty() {
        return "none".into();
    }
    edges
        .iter()
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Counts edges as a pass over the tf topics goes.
#[derive(Debug, Default)]
pub struct EdgeTally {
    /// (parent, child) → (messages on dynamic topics, on static topics).
    counts: BTreeMap<(String, String), (u64, u64)>,
}

impl EdgeTally {
    pub fn add(&mut self, parent: &str, child: &str, from_static_topic: bool) {
        let key = (
            normalise_frame(parent).to_string(),
            normalise_frame(child).to_string(),
        );
        let c = self.counts.entry(key).or_insert((0, 0));
        if from_static_topic {
            c.1 += 1;
        } else {
            c.0 += 1;
        }
    }

    /// The edges, sorted by parent then child.
    pub fn edges(&self) -> Vec<TfEdge> {
        self.counts
            .iter()
            .map(|((parent, child), &(dynamic, fixed))| TfEdge {
                parent: parent.clone(),
                child: child.clone(),
                messages: dynamic + fixed,
                is_static: dynamic <= 1,
            })
            .collect()
    }
}

/// One link of a chain, from the frame nearer the world (`a`) to the next (`b`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Link {
    pub parent: String,
    pub child: String,
    /// The chain walks this edge child → parent, so `a_from_b` is `child_from_parent`.
    pub inverted: bool,
    pub is_static: bool,
    pub messages: u64,
}

/// The shortest chain of edges (either direction) from `from` to `to`: the
/// frames passed, `from` first, and the links between them.
pub fn find_chain(edges: &[TfEdge], from: &str, to: &str) -> Option<(Vec<String>, Vec<Link>)> {
    let mut adjacent: HashMap<&str, Vec<(usize, bool)>> = HashMap::new();
    for (k, e) in edges.iter().enumerate() {
        adjacent.entry(&e.parent).or_default().push((k, false));
        adjacent.entry(&e.child).or_default().push((k, true));
    }
    // Breadth first from `from`; `came` maps a frame to the edge that reached it.
    let mut came: HashMap<&str, Option<(usize, bool)>> = HashMap::new();
    came.insert(from, None);
    let mut queue = VecDeque::from([from]);
    while let Some(frame) = queue.pop_front() {
        if frame == to {
            break;
        }
        for &(k, inverted) in adjacent.get(frame).map(Vec::as_slice).unwrap_or(&[]) {
            let e = &edges[k];
            let next = if inverted {
                e.parent.as_str()
            } else {
                e.child.as_str()
            };
            if !came.contains_key(next) {
                came.insert(next, Some((k, inverted)));
                queue.push_back(next);
            }
        }
    }
    came.get(to)?;
    let mut frames = vec![to.to_string()];
    let mut links = Vec::new();
    let mut at = to;
    while let Some(&Some((k, inverted))) = came.get(at) {
        let e = &edges[k];
        links.push(Link {
            parent: e.parent.clone(),
            child: e.child.clone(),
            inverted,
            is_static: e.is_static,
            messages: e.messages,
        });
        at = if inverted {
            e.child.as_str()
        } else {
            e.parent.as_str()
        };
        frames.push(at.to_string());
    }
    frames.reverse();
    links.reverse();
    Some((frames, links))
}

/// What was read for one link: the constant (static) or the series (dynamic),
/// as `parent_from_child`.
#[derive(Debug, Clone)]
pub enum LinkPoses {
    Static(Option<(f64, Isometry3<f64>)>),
    Dynamic(Trajectory),
}

/// `a_from_b` of a link from its `parent_from_child`.
fn oriented(link: &Link, parent_from_child: Isometry3<f64>) -> Isometry3<f64> {
    if link.inverted {
        parent_from_child.inverse()
    } else {
        parent_from_child
    }
}

/// A chain's poses over time: stamps (s), the chain's first frame from its
/// last at each, and how many stamps were left out.
pub type Composed = (Vec<f64>, Vec<Isometry3<f64>>, usize);

/// The chain composed: stamps and `from_to` poses at the stamps of the
/// dynamic link with the most poses, each other dynamic link interpolated
/// there; stamps outside another link's span are left out (counted in the
/// third value). All static: the one pose, at the latest static stamp.
pub fn compose(links: &[Link], poses: &[LinkPoses]) -> Result<Composed, String> {
    let reference = poses
        .iter()
        .enumerate()
        .filter_map(|(k, p)| match p {
            LinkPoses::Dynamic(t) => Some((k, t.len())),
            LinkPoses::Static(_) => None,
        })
        .max_by_key(|&(k, n)| (n, std::cmp::Reverse(k)))
        .map(|(k, _)| k);
    let constant = |t: f64| -> Result<Option<Isometry3<f64>>, String> {
        let mut pose = Isometry3::identity();
        for (link, p) in links.iter().zip(poses) {
            let parent_from_child = match p {
                LinkPoses::Static(Some((_, iso))) => *iso,
                LinkPoses::Static(None) => {
                    return Err(format!(
                        "no transform read for {}→{}",
                        link.parent, link.child
                    ))
                }
                LinkPoses::Dynamic(series) => match series.world_from_positioning_at(t) {
                    Some(iso) => iso,
                    None => return Ok(None),
                },
            };
            pose *= oriented(link, parent_from_child);
        }
        Ok(Some(pose))
    };
    let stamps: Vec<f64> = match reference.map(|k| &poses[k]) {
        Some(LinkPoses::Dynamic(t)) => t.stamps_s().to_vec(),
        _ => {
            let latest = poses
                .iter()
                .filter_map(|p| match p {
                    LinkPoses::Static(Some((t, _))) => Some(*t),
                    _ => None,
                })
                .fold(f64::NEG_INFINITY, f64::max);
            vec![if latest.is_finite() { latest } else { 0.0 }]
        }
    };
    let mut out_stamps = Vec::with_capacity(stamps.len());
    let mut out_poses = Vec::with_capacity(stamps.len());
    let mut left_out = 0;
    for t in stamps {
        match constant(t)? {
            Some(p) => {
                out_stamps.push(t);
                out_poses.push(p);
            }
            None => left_out += 1,
        }
    }
    Ok((out_stamps, out_poses, left_out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn edge(parent: &str, child: &str, messages: u64) -> TfEdge {
        TfEdge {
            parent: parent.into(),
            child: child.into(),
            messages,
            is_static: messages <= 1,
        }
    }

    #[test]
    fn chains_walk_edges_either_way() {
        let edges = vec![
            edge("map", "odom", 10),
            edge("odom", "base_link", 500),
            edge("base_link", "laser", 1),
            edge("base_link", "imu", 1),
        ];
        let (frames, links) = find_chain(&edges, "map", "laser").unwrap();
        assert_eq!(frames, ["map", "odom", "base_link", "laser"]);
        assert!(links.iter().all(|l| !l.inverted));
        let (frames, links) = find_chain(&edges, "laser", "odom").unwrap();
        assert_eq!(frames, ["laser", "base_link", "odom"]);
        assert!(links.iter().all(|l| l.inverted));
        let (frames, links) = find_chain(&edges, "imu", "laser").unwrap();
        assert_eq!(frames, ["imu", "base_link", "laser"]);
        assert_eq!(
            links.iter().map(|l| l.inverted).collect::<Vec<_>>(),
            [true, false]
        );
        assert!(find_chain(&edges, "map", "camera").is_none());
        assert!(find_chain(&edges, "world", "laser").is_none());
    }

    #[test]
    fn tally_marks_static_edges_and_strips_slashes() {
        let mut t = EdgeTally::default();
        t.add("/odom", "/base_link", false);
        t.add("odom", "base_link", false);
        t.add("base_link", "laser", true);
        t.add("base_link", "laser", true);
        t.add("map", "odom", false);
        let e = t.edges();
        assert_eq!(
            describe_edges(&e),
            "base_link→laser (static), map→odom (static), odom→base_link (2)"
        );
        assert_eq!(describe_edges(&[]), "none");
    }

    #[test]
    fn composition_interpolates_the_sparser_link_and_drops_stamps_outside_it() {
        let links = vec![
            Link {
                parent: "odom".into(),
                child: "base".into(),
                inverted: false,
                is_static: false,
                messages: 5,
            },
            Link {
                parent: "laser".into(),
                child: "base".into(),
                inverted: true,
                is_static: false,
                messages: 2,
            },
        ];
        let shift = |x: f64| Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::zeros());
        let dense = Trajectory::new(
            vec![0.0, 1.0, 2.0, 3.0, 4.0],
            (0..5).map(|k| shift(k as f64)).collect(),
        )
        .unwrap();
        let sparse = Trajectory::new(vec![1.0, 3.0], vec![shift(-1.0), shift(-3.0)]).unwrap();
        let (stamps, poses, left_out) = compose(
            &links,
            &[LinkPoses::Dynamic(dense), LinkPoses::Dynamic(sparse)],
        )
        .unwrap();
        assert_eq!(stamps, [1.0, 2.0, 3.0]);
        assert_eq!(left_out, 2);
        // odom_from_base · (laser_from_base)^-1 = x + (-(-x)) = 2x at t = x.
        for (t, p) in stamps.iter().zip(&poses) {
            assert!((p.translation.x - 2.0 * t).abs() < 1e-12, "{t}: {p}");
        }
        let fixed = [
            LinkPoses::Static(Some((7.0, shift(0.5)))),
            LinkPoses::Static(Some((2.0, shift(0.25)))),
        ];
        let (stamps, poses, _) = compose(&links, &fixed).unwrap();
        assert_eq!(stamps, [7.0]);
        assert!((poses[0].translation.x - 0.25).abs() < 1e-12);
        assert!(compose(&links, &[LinkPoses::Static(None), LinkPoses::Static(None)]).is_err());
    }
}
