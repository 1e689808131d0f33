//! The positioning lidar's trajectory read from a ROS bag: from a pose topic
//! (`nav_msgs/Odometry`, `geometry_msgs/PoseStamped`,
//! `geometry_msgs/PoseWithCovarianceStamped`: the pose of the child in the
//! header's frame) or from the tf tree (`/tf` and `/tf_static` composed along
//! the chain from the world frame to the positioning lidar's frame; see
//! `tf_chain.rs`). Stamps are the header stamps (the log time when a
//! header's stamp is zero); repeated stamps are dropped and out-of-order ones
//! sorted, each counted in the warnings. Memory: the chain's poses, nothing
//! of the rest of the bag beyond one chunk.

use std::path::Path;

use nalgebra::Isometry3;

pub use super::source::TrajectorySource;
use super::tf_chain::{
    compose, describe_edges, find_chain, is_static_topic, normalise_frame, EdgeTally, LinkPoses,
    TfEdge,
};
use super::Trajectory;
use crate::bag::control::read_with;
pub use crate::bag::control::Control;
use crate::bag::pose_msgs::{decode_stamped_pose, PoseMsgKind, TfMessage};
use crate::bag::{open_bag, BagReader, ReadFilter, TopicInfo};
use crate::{Error, Result};

/// A trajectory read from a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagTrajectory {
    pub trajectory: Trajectory,
    /// The frames from the world to the positioning lidar (tf: the chain;
    /// a topic: its header frame and child frame when it names one).
    pub frames_chain: Vec<String>,
    /// Messages read (on the topic, or on the tf topics in the collecting pass).
    pub messages: usize,
    /// Stamps dropped, sorted or left out, frame changes: for the user.
    pub warnings: Vec<String>,
}

/// A topic that can carry a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTopic {
    pub name: String,
    pub kind: PoseMsgKind,
    pub message_count: Option<u64>,
}

/// What a bag offers as a trajectory source.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSources {
    /// Pose topics (Odometry, PoseStamped, PoseWithCovarianceStamped) and tf topics.
    pub topics: Vec<PoseTopic>,
    /// The tf tree's edges, sorted by parent then child.
    pub tf_edges: Vec<TfEdge>,
}

fn pose_topics(bag: &dyn BagReader) -> Vec<PoseTopic> {
    bag.topics()
        .iter()
        .filter_map(|t| {
            PoseMsgKind::from_type_name(&t.message_type).map(|kind| PoseTopic {
                name: t.name.clone(),
                kind,
                message_count: t.message_count,
            })
        })
        .collect()
}

fn tf_topics(bag: &dyn BagReader) -> Vec<TopicInfo> {
    bag.topics()
        .iter()
        .filter(|t| PoseMsgKind::from_type_name(&t.message_type) == Some(PoseMsgKind::Tf))
        .cloned()
        .collect()
}

fn decode_tf(bag_path: &Path, topic: &TopicInfo, data: &[u8], log_ns: u64) -> Result<TfMessage> {
    TfMessage::decode(data, topic.encoding).map_err(|e| {
        Error::format(
            bag_path,
            format!("{}: message at {log_ns} ns: {e}", topic.name),
        )
    })
}

/// A pass over the tf topics counting the edges.
fn tally_edges(bag: &mut dyn BagReader, control: &mut Control<'_>) -> Result<Vec<TfEdge>> {
    let tf = tf_topics(bag);
    if tf.is_empty() {
        return Ok(Vec::new());
    }
    let path = bag.path().to_path_buf();
    let filter = ReadFilter {
        topics: tf.iter().map(|t| t.name.clone()).collect(),
        window_ns: None,
    };
    let mut tally = EdgeTally::default();
    read_with(bag, &filter, control, &mut |m| {
        let Some(info) = tf.iter().find(|t| t.name == m.topic) else {
            return Ok(());
        };
        let msg = decode_tf(&path, info, m.data, m.log_time_ns)?;
        for t in &msg.transforms {
            tally.add(
                &t.header.frame_id,
                &t.child_frame_id,
                is_static_topic(m.topic),
            );
        }
        Ok(())
    })?;
    Ok(tally.edges())
}

/// The bag's candidate sources: its pose and tf topics (from the index) and
/// the tf tree's edges (one pass over the tf topics).
pub fn pose_sources(bag: &mut dyn BagReader, control: &mut Control<'_>) -> Result<PoseSources> {
    let topics = pose_topics(bag);
    let tf_edges = tally_edges(bag, control)?;
    Ok(PoseSources { topics, tf_edges })
}

/// Reads the trajectory `source` names from the bag at `path`.
pub fn trajectory_from_bag(
    path: &Path,
    source: &TrajectorySource,
    control: &mut Control<'_>,
) -> Result<BagTrajectory> {
    let mut bag = open_bag(path)?;
    trajectory_from_reader(bag.as_mut(), source, control)
}

/// [`trajectory_from_bag`] on a bag already open.
pub fn trajectory_from_reader(
    bag: &mut dyn BagReader,
    source: &TrajectorySource,
    control: &mut Control<'_>,
) -> Result<BagTrajectory> {
    match source {
        TrajectorySource::Topic { topic } => from_topic(bag, topic, control),
        TrajectorySource::Tf {
            world_frame,
            positioning_frame,
        } => from_tf(
            bag,
            normalise_frame(world_frame),
            normalise_frame(positioning_frame),
            control,
        ),
    }
}

/// Seconds since the epoch of a stamp in ns, or of the log time when it is zero.
pub fn stamp_s(stamp_ns: i128, log_time_ns: u64) -> f64 {
    let ns = if stamp_ns != 0 {
        stamp_ns
    } else {
        i128::from(log_time_ns)
    };
    ns.div_euclid(1_000_000_000) as f64 + ns.rem_euclid(1_000_000_000) as f64 * 1e-9
}

/// Sorts `series` by stamp and drops repeated stamps (the later ones kept
/// out), each counted in `warnings` under `what`.
pub fn clean_series(
    what: &str,
    mut series: Vec<(f64, Isometry3<f64>)>,
    warnings: &mut Vec<String>,
) -> Vec<(f64, Isometry3<f64>)> {
    let out_of_order = series.windows(2).filter(|w| w[1].0 < w[0].0).count();
    if out_of_order > 0 {
        series.sort_by(|a, b| a.0.total_cmp(&b.0)); // stable: first of equals stays first
        warnings.push(format!(
            "{what}: {out_of_order} stamps earlier than the one before; sorted"
        ));
    }
    let before = series.len();
    series.dedup_by(|later, earlier| later.0 == earlier.0);
    let repeated = before - series.len();
    if repeated > 0 {
        warnings.push(format!(
            "{what}: {repeated} messages repeat an earlier stamp; the later ones dropped"
        ));
    }
    series
}

fn into_trajectory(path: &Path, series: Vec<(f64, Isometry3<f64>)>) -> Result<Trajectory> {
    let (stamps, poses): (Vec<f64>, Vec<Isometry3<f64>>) = series.into_iter().unzip();
    Trajectory::new(stamps, poses).map_err(|e| Error::format(path, e))
}

fn from_topic(
    bag: &mut dyn BagReader,
    topic: &str,
    control: &mut Control<'_>,
) -> Result<BagTrajectory> {
    let path = bag.path().to_path_buf();
    let Some(info) = bag.topics().iter().find(|t| t.name == topic).cloned() else {
        let list = |kinds: &[PoseMsgKind]| {
            let names: Vec<String> = pose_topics(bag)
                .into_iter()
                .filter(|t| kinds.contains(&t.kind))
                .map(|t| format!("{} ({})", t.name, t.kind.name()))
                .collect();
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        };
        return Err(Error::format(
            &path,
            format!(
                "no topic {topic} in the bag; pose topics: {}; tf topics: {} (use tf:WORLD:FRAME)",
                list(&PoseMsgKind::ALL[1..]),
                list(&[PoseMsgKind::Tf])
            ),
        ));
    };
    let kind = match PoseMsgKind::from_type_name(&info.message_type) {
        Some(PoseMsgKind::Tf) => {
            return Err(Error::format(
                &path,
                format!("{topic} is a tf topic: give tf:WORLD_FRAME:POSITIONING_FRAME instead"),
            ))
        }
        Some(kind) => kind,
        None => {
            return Err(Error::format(
                &path,
                format!(
                "topic {topic} carries {}, not Odometry, PoseStamped or PoseWithCovarianceStamped",
                info.message_type
            ),
            ))
        }
    };
    let filter = ReadFilter {
        topics: vec![topic.to_string()],
        window_ns: None,
    };
    let mut series = Vec::new();
    let mut frames: Option<(String, String)> = None;
    let mut frame_changes = 0usize;
    let mut bad_poses = 0usize;
    let mut messages = 0usize;
    read_with(bag, &filter, control, &mut |m| {
        messages += 1;
        let msg = decode_stamped_pose(kind, m.data, info.encoding).map_err(|e| {
            Error::format(
                &path,
                format!("{topic}: message at {} ns: {e}", m.log_time_ns),
            )
        })?;
        let these = (
            normalise_frame(&msg.header.frame_id).to_string(),
            normalise_frame(&msg.child_frame_id).to_string(),
        );
        match &frames {
            None => frames = Some(these),
            Some(f) if *f != these => frame_changes += 1,
            Some(_) => {}
        }
        match msg.pose.isometry() {
            Ok(iso) => series.push((stamp_s(msg.header.stamp_ns, m.log_time_ns), iso)),
            Err(_) => bad_poses += 1,
        }
        Ok(())
    })?;
    let mut warnings = Vec::new();
    if frame_changes > 0 {
        warnings.push(format!(
            "{topic}: {frame_changes} messages name other frames than the first one; used as they are"
        ));
    }
    if bad_poses > 0 {
        warnings.push(format!(
            "{topic}: {bad_poses} messages with a non-finite pose or a quaternion far from unit length left out"
        ));
    }
    if series.is_empty() {
        return Err(Error::format(
            &path,
            format!("{topic}: no usable pose in {messages} messages"),
        ));
    }
    let series = clean_series(topic, series, &mut warnings);
    let frames_chain = match frames {
        Some((parent, child)) if child.is_empty() => vec![parent],
        Some((parent, child)) => vec![parent, child],
        None => Vec::new(),
    };
    Ok(BagTrajectory {
        trajectory: into_trajectory(&path, series)?,
        frames_chain,
        messages,
        warnings,
    })
}

/// A sub-control covering `[offset, offset + 0.5]` of the outer progress.
fn half<'a>(control: &'a mut Control<'_>, offset: f64) -> Control<'a> {
    let cancel = control.cancel;
    let progress = &mut control.progress;
    Control::new(move |f| progress(offset + 0.5 * f), cancel)
}

fn from_tf(
    bag: &mut dyn BagReader,
    world: &str,
    positioning: &str,
    control: &mut Control<'_>,
) -> Result<BagTrajectory> {
    let path = bag.path().to_path_buf();
    if world == positioning {
        return Err(Error::format(
            &path,
            format!("the world and positioning frames are both '{world}'"),
        ));
    }
    let edges = tally_edges(bag, &mut half(control, 0.0))?;
    let Some((frames_chain, links)) = find_chain(&edges, world, positioning) else {
        let tf_note = if tf_topics(bag).is_empty() {
            " (no tf2_msgs/TFMessage topic)"
        } else {
            ""
        };
        return Err(Error::format(
            &path,
            format!(
                "no tf chain from '{world}' to '{positioning}'; frames in the bag: {}{tf_note}",
                describe_edges(&edges)
            ),
        ));
    };
    // Second pass: only the chain's links are kept.
    let tf = tf_topics(bag);
    let filter = ReadFilter {
        topics: tf.iter().map(|t| t.name.clone()).collect(),
        window_ns: None,
    };
    let mut fixed: Vec<Option<(f64, Isometry3<f64>)>> = vec![None; links.len()];
    let mut series: Vec<Vec<(f64, Isometry3<f64>)>> = links
        .iter()
        .map(|l| Vec::with_capacity(if l.is_static { 0 } else { l.messages as usize }))
        .collect();
    let mut bad_poses = 0usize;
    let mut messages = 0usize;
    read_with(bag, &filter, &mut half(control, 0.5), &mut |m| {
        let Some(info) = tf.iter().find(|t| t.name == m.topic) else {
            return Ok(());
        };
        messages += 1;
        let from_static = is_static_topic(m.topic);
        let msg = decode_tf(&path, info, m.data, m.log_time_ns)?;
        for t in &msg.transforms {
            let (parent, child) = (
                normalise_frame(&t.header.frame_id),
                normalise_frame(&t.child_frame_id),
            );
            let Some(k) = links
                .iter()
                .position(|l| l.parent == parent && l.child == child)
            else {
                continue;
            };
            let Ok(iso) = t.transform.isometry() else {
                bad_poses += 1;
                continue;
            };
            let stamp = stamp_s(t.header.stamp_ns, m.log_time_ns);
            if links[k].is_static {
                fixed[k] = Some((stamp, iso)); // the latest one holds
            } else if !from_static {
                series[k].push((stamp, iso));
            }
        }
        Ok(())
    })?;
    let mut warnings = Vec::new();
    if bad_poses > 0 {
        warnings.push(format!(
            "{bad_poses} transforms with a non-finite value or a quaternion far from unit length left out"
        ));
    }
    let mut poses = Vec::with_capacity(links.len());
    for ((link, fixed), series) in links.iter().zip(fixed).zip(series) {
        if link.is_static {
            poses.push(LinkPoses::Static(fixed));
            continue;
        }
        let what = format!("tf {}→{}", link.parent, link.child);
        if series.is_empty() {
            return Err(Error::format(&path, format!("{what}: no usable transform")));
        }
        let series = clean_series(&what, series, &mut warnings);
        poses.push(LinkPoses::Dynamic(into_trajectory(&path, series)?));
    }
    let (stamps, chain_poses, left_out) =
        compose(&links, &poses).map_err(|e| Error::format(&path, e))?;
    if links.iter().all(|l| l.is_static) {
        warnings.push(format!(
            "every link from '{world}' to '{positioning}' is static: the trajectory is one pose"
        ));
    }
    if left_out > 0 {
        warnings.push(format!(
            "{left_out} stamps outside another dynamic link's span left out (no extrapolation)"
        ));
    }
    if stamps.is_empty() {
        return Err(Error::format(
            &path,
            format!("the dynamic links from '{world}' to '{positioning}' never overlap in time"),
        ));
    }
    let trajectory = Trajectory::new(stamps, chain_poses).map_err(|e| Error::format(&path, e))?;
    Ok(BagTrajectory {
        trajectory,
        frames_chain,
        messages,
        warnings,
    })
}

#[cfg(test)]
#[path = "bag_tests.rs"]
mod tests;
