//! Where a trajectory is in a ROS bag, as a CLI or a UI names it:
//! `topic:/odom` (a pose topic) or `tf:WORLD_FRAME:POSITIONING_FRAME`.

use std::fmt;
use std::str::FromStr;

use super::tf_chain::normalise_frame;

/// Where in a bag the trajectory is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TrajectorySource {
    /// A pose topic: Odometry, PoseStamped or PoseWithCovarianceStamped.
    Topic { topic: String },
    /// The tf tree: `world_from_positioning` is `world_frame` → … → `positioning_frame`.
    Tf {
        world_frame: String,
        positioning_frame: String,
    },
}

impl TrajectorySource {
    /// Parses `topic:/odom` or `tf:WORLD:POSITIONING` (`tf:map:laser`).
    pub fn parse(text: &str) -> std::result::Result<TrajectorySource, String> {
        let usage = "expected topic:/NAME or tf:WORLD_FRAME:POSITIONING_FRAME";
        let (kind, rest) = text
            .split_once(':')
            .ok_or_else(|| format!("trajectory source '{text}': {usage}"))?;
        match kind.trim() {
            "topic" => {
                let topic = rest.trim();
                if topic.is_empty() {
                    return Err(format!(
                        "trajectory source '{text}': no topic name; {usage}"
                    ));
                }
                Ok(TrajectorySource::Topic {
                    topic: topic.to_string(),
                })
            }
            "tf" => {
                let frames: Vec<&str> =
                    rest.split(':').map(|f| normalise_frame(f.trim())).collect();
                match frames.as_slice() {
                    [world, positioning] if !world.is_empty() && !positioning.is_empty() => {
                        if world == positioning {
                            return Err(format!(
                                "trajectory source '{text}': the world and positioning frames are both '{world}'"
                            ));
                        }
                        Ok(TrajectorySource::Tf {
                            world_frame: world.to_string(),
                            positioning_frame: positioning.to_string(),
                        })
                    }
                    _ => Err(format!(
                        "trajectory source '{text}': tf needs two frame names; {usage}"
                    )),
                }
            }
            other => Err(format!(
                "trajectory source '{text}': unknown kind '{other}'; {usage}"
            )),
        }
    }
}

impl FromStr for TrajectorySource {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        TrajectorySource::parse(s)
    }
}

impl fmt::Display for TrajectorySource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrajectorySource::Topic { topic } => write!(f, "topic:{topic}"),
            TrajectorySource::Tf {
                world_frame,
                positioning_frame,
            } => write!(f, "tf:{world_frame}:{positioning_frame}"),
        }
    }
}
