//! Background work: every file read or write, segmentation and solving run
//! on their own threads; their replies come back over one channel that the
//! app polls each frame (each reply wakes the UI with `request_repaint`).

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

use nalgebra::{Isometry3, Point2, Point3};

use super::command::{CaptureId, DialogPurpose};
use crate::assign::{auto_assign, AssignParams, Assignment, AutoAssignment};
use crate::io::capture_dir::LoadedCapture;
use crate::io::session::{load_capture_source, read_role_file, CaptureSource, Session};
use crate::pipeline::{solve_capture, PipelineSettings, PlacementAnalysis, SensorView};
use crate::scan::{Capture, SensorRole};
use crate::segment::{segment_scan, SegmentParams};
use crate::solve::{
    face_residuals, points_in_positioning, FaceResiduals, IdealFaces, PlacementSolution,
};

/// Both lidars' averaged, segmented scans.
#[derive(Debug, Clone, PartialEq)]
pub struct Views {
    pub positioning: SensorView,
    pub acquisition: SensorView,
}

impl Views {
    pub fn get(&self, sensor: SensorRole) -> &SensorView {
        match sensor {
            SensorRole::Positioning => &self.positioning,
            SensorRole::Acquisition => &self.acquisition,
        }
    }
}

/// The acquisition points in the positioning frame under one pose, their
/// residuals and the ideal faces: one column of the before/after views.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    pub points: [Vec<Point3<f64>>; 3],
    pub residuals: FaceResiduals,
    pub ideal: IdealFaces,
    /// Outline size of each face (m).
    pub sizes: [f64; 3],
}

impl Projection {
    fn new(
        faces: [&[Point2<f64>]; 3],
        transform: &Isometry3<f64>,
        solution: &PlacementSolution,
    ) -> Self {
        let target = &solution.positioning_target;
        let vertex = &solution.vertex_in_acquisition;
        let points = points_in_positioning(faces, transform);
        let ideal = IdealFaces::new(transform, target, vertex);
        let sizes = [0, 1, 2].map(|i| ideal.extent_m(i, &points[i]).max(0.1));
        Projection {
            residuals: face_residuals(faces, transform, target, vertex),
            points,
            ideal,
            sizes,
        }
    }
}

/// A solved capture with what the judge views draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    pub analysis: PlacementAnalysis,
    pub solution: PlacementSolution,
    /// Under the rough pose.
    pub before: Projection,
    /// Under the calibrated pose.
    pub after: Projection,
}

/// A reply from a background job.
#[derive(Debug)]
pub enum Reply {
    Progress {
        id: CaptureId,
        text: String,
    },
    Loaded {
        id: CaptureId,
        result: Result<Arc<LoadedCapture>, String>,
    },
    Analysed {
        id: CaptureId,
        generation: u64,
        views: Arc<Views>,
        auto: Result<AutoAssignment, String>,
    },
    Solved {
        id: CaptureId,
        generation: u64,
        result: Result<Arc<Solved>, String>,
    },
    /// The joint refinement over the used captures.
    Refined {
        generation: u64,
        mode: crate::refine::RefineMode,
        inputs: Vec<(CaptureId, u64)>,
        excluded: Vec<usize>,
        settings: Box<crate::calibrate::CalibrationSettings>,
        result: Result<Arc<super::state::JointResult>, String>,
    },
    Rough {
        path: PathBuf,
        result: Result<Isometry3<f64>, String>,
    },
    Session {
        path: PathBuf,
        result: Result<Session, String>,
    },
    /// A file was written (or not): what, where.
    Wrote {
        what: &'static str,
        path: PathBuf,
        result: Result<(), String>,
    },
    Dialog {
        purpose: DialogPurpose,
        path: Option<PathBuf>,
    },
}

impl Reply {
    /// The last reply of its job (everything but progress).
    fn is_final(&self) -> bool {
        !matches!(self, Reply::Progress { .. })
    }
}

/// Runs jobs on threads and collects their replies.
pub struct Worker {
    tx: Sender<Reply>,
    rx: Receiver<Reply>,
    started: usize,
    finished: usize,
    ctx: egui::Context,
}

impl Worker {
    pub fn new(ctx: &egui::Context) -> Self {
        let (tx, rx) = channel();
        Worker {
            tx,
            rx,
            started: 0,
            finished: 0,
            ctx: ctx.clone(),
        }
    }

    /// Runs `job` on a new thread; it may send progress through the sender
    /// it is given and returns its final reply.
    pub fn run(&mut self, job: impl FnOnce(&dyn Fn(Reply)) -> Reply + Send + 'static) {
        let tx = self.tx.clone();
        let ctx = self.ctx.clone();
        let spawned = std::thread::Builder::new()
            .name("calib-worker".into())
            .spawn(move || {
                let send = |reply: Reply| {
                    let _ = tx.send(reply);
                    ctx.request_repaint();
                };
                let reply = job(&send);
                send(reply);
            });
        if spawned.is_ok() {
            self.started += 1;
        }
    }

    /// Every reply that has arrived.
    pub fn poll(&mut self) -> Vec<Reply> {
        let replies: Vec<Reply> = self.rx.try_iter().collect();
        self.finished += replies.iter().filter(|r| r.is_final()).count();
        replies
    }

    /// Jobs whose final reply has not been handled yet.
    pub fn busy(&self) -> usize {
        self.started.saturating_sub(self.finished)
    }
}

/// Loads a capture, reporting each file (or directory) as it is read.
pub fn load(id: CaptureId, source: &CaptureSource, progress: &dyn Fn(Reply)) -> Reply {
    let result = match source {
        CaptureSource::Dir { dir } => {
            progress(Reply::Progress {
                id,
                text: format!("reading {}", dir.display()),
            });
            load_capture_source(source)
        }
        CaptureSource::Files {
            positioning,
            acquisition,
        } => {
            progress(Reply::Progress {
                id,
                text: format!("reading {} (1 of 2)", positioning.display()),
            });
            read_role_file(positioning, SensorRole::Positioning).and_then(|p| {
                progress(Reply::Progress {
                    id,
                    text: format!("reading {} (2 of 2)", acquisition.display()),
                });
                let a = read_role_file(acquisition, SensorRole::Acquisition)?;
                Ok(LoadedCapture {
                    dir: positioning
                        .parent()
                        .map(|d| d.to_path_buf())
                        .unwrap_or_default(),
                    capture: Capture {
                        positioning: p,
                        acquisition: a,
                    },
                    assignment: None,
                })
            })
        }
    };
    Reply::Loaded {
        id,
        result: result.map(Arc::new).map_err(|e| e.to_string()),
    }
}

/// Segments both scans (re-using the averaged beams of `previous` when
/// given) and asks for the automatic assignment.
pub fn analyse(
    capture: &Capture,
    previous: Option<&Views>,
    params: &SegmentParams,
    rough: Option<&Isometry3<f64>>,
    assign: &AssignParams,
) -> (Views, Result<AutoAssignment, String>) {
    let view = |scan, old: Option<&SensorView>| match old {
        Some(old) => SensorView {
            averaged: old.averaged.clone(),
            points: old.points.clone(),
            segments: segment_scan(&old.points, params),
        },
        None => SensorView::new(scan, params),
    };
    let views = Views {
        positioning: view(&capture.positioning, previous.map(|v| &v.positioning)),
        acquisition: view(&capture.acquisition, previous.map(|v| &v.acquisition)),
    };
    let auto = match rough {
        None => Err("no rough pose yet: give one for the automatic assignment".to_string()),
        Some(rough) => auto_assign(
            &views.positioning.points,
            &views.positioning.segments,
            &views.acquisition.points,
            &views.acquisition.segments,
            rough,
            assign,
        )
        .map_err(|e| e.to_string()),
    };
    (views, auto)
}

/// Solves a capture with the given assignment and prepares the judge views.
pub fn solve(
    capture: &Capture,
    assignment: &Assignment,
    rough: &Isometry3<f64>,
    settings: &PipelineSettings,
) -> Result<Solved, String> {
    let (analysis, solution) =
        solve_capture(capture, Some(assignment), rough, settings).map_err(|e| e.to_string())?;
    let f = &analysis.face_points;
    let faces: [&[Point2<f64>]; 3] = [&f.l_a, &f.l_b, &f.l_c];
    let before = Projection::new(faces, &solution.rough, &solution);
    let after = Projection::new(faces, &solution.positioning_from_acquisition, &solution);
    Ok(Solved {
        analysis,
        solution,
        before,
        after,
    })
}
