//! The model as a session file and back: captures with their hand-edited
//! assignments, roots, "use in solve" and whether they were solved; the
//! rough pose and where it came from; the settings.

use super::{Model, RoughSource};
use crate::geometry::Pose;
use crate::io::session::{Session, SessionCapture, SessionRough, SESSION_VERSION};

use super::capture::AssignmentOrigin;

impl Model {
    /// The whole state as a session.
    pub fn to_session(&self) -> Session {
        let s = &self.state;
        Session {
            version: SESSION_VERSION,
            captures: s
                .captures
                .iter()
                .map(|c| SessionCapture {
                    source: c.source.clone(),
                    assignment: (c.origin == AssignmentOrigin::Manual).then_some(c.draft),
                    forced_root: c.forced_root,
                    excluded: !c.use_in_solve,
                    solved: c.wanted,
                })
                .collect(),
            rough: s.rough.map(|r| SessionRough {
                pose: Pose::from_isometry(&r),
            }),
            rough_file: s.rough_file().cloned(),
            settings: s.settings,
            selected: s
                .selected
                .and_then(|id| s.captures.iter().position(|c| c.id == id)),
            export_frames: (s.export_frames != crate::export::Frames::default()).then(|| {
                crate::io::session::SessionFrames {
                    parent: s.export_frames.parent.clone(),
                    child: s.export_frames.child.clone(),
                }
            }),
        }
    }

    /// Replaces the state with a session's: the captures load again and
    /// the ones that were solved are solved again.
    pub(super) fn restore_session(&mut self, session: Session) {
        let s = &mut self.state;
        s.captures.clear();
        s.selected = None;
        s.rough = session.rough.map(|r| r.pose.to_isometry());
        s.rough_source = match (session.rough_file, s.rough) {
            (Some(path), _) => Some(RoughSource::File { path, found: None }),
            (None, Some(_)) => Some(RoughSource::Session),
            (None, None) => None,
        };
        s.settings = session.settings;
        s.export_frames = session
            .export_frames
            .as_ref()
            .map(|f| crate::export::Frames {
                parent: f.parent.clone(),
                child: f.child.clone(),
            })
            .unwrap_or_default();
        s.unsaved_result = false;
        s.joint = None;
        for c in session.captures {
            let Some(id) = self.load_capture(c.source, c.assignment, c.forced_root) else {
                continue;
            };
            if let Some(entry) = self.state.capture_mut(id) {
                entry.use_in_solve = !c.excluded;
                entry.wanted |= c.solved;
            }
        }
        if let Some(i) = session.selected {
            self.state.selected = self.state.captures.get(i).map(|c| c.id);
        }
    }
}
