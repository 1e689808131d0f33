//! The drive check window: a drive's files (the acquisition scans, the
//! trajectory from a SLAM tool's TUM file or the built-in scan matcher on
//! the positioning scans, the calibration's result), Reconstruct (progress,
//! Cancel), then the cloud from above with the rough and the calibrated
//! extrinsic side by side or one at a time, coloured by local thickness;
//! a section across the path with the width between its walls; the
//! crispness of both; the planes found; the perturbation curves; notes.

use egui::{Color32, RichText};
use egui_plot::{Legend, Plot, Points};

use super::context::ViewContext;
use crate::bag::import::TopicPair;
use crate::gui::command::{CommandSink, DialogPurpose, DriveCommand, ModelCommand, UiCommand};
use crate::gui::model::{DriveJobKind, DriveState};
use crate::gui::plot::{decimate, polyline};
use crate::gui::widgets::path_field;
use crate::reconstruct::drive::{CandidateReport, DriveSettings, SectionRequest};
use crate::reconstruct::export::{thickness_colour, THICKNESS_SCALE_M};
use crate::reconstruct::files::{DriveFiles, DriveOutcome};
use crate::reconstruct::planes::most_separated;
use crate::reconstruct::sweep::SweepSteps;
use crate::trajectory::spec::{looks_like_bag, TrajectorySpec};

pub const DRIVE_WINDOW_TITLE: &str = "Drive check";
pub const RECONSTRUCT_LABEL: &str = "Reconstruct";
pub const CUT_LABEL: &str = "Cut here";
pub const EXPORT_CLOUD_LABEL: &str = "Export calibrated cloud";

/// At most this many points per top view (drawing only).
const MAX_DRAWN: usize = 40_000;
/// Colour bins of the thickness scale (plus one for "no local plane").
const BINS: usize = 10;

/// Which reconstructions the views show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveView {
    SideBySide,
    Rough,
    Calibrated,
}

/// The points of one top view, binned by colour (built once per outcome).
#[derive(Debug, Clone, Default)]
struct TopView {
    bins: Vec<(Color32, Vec<[f64; 2]>)>,
}

fn top_view(c: &CandidateReport) -> TopView {
    let mut bins: Vec<Vec<[f64; 2]>> = vec![Vec::new(); BINS + 1];
    // Lowest first, so walls and the cube's top are drawn over the floor.
    let mut pts: Vec<_> = c.cloud.iter().collect();
    pts.sort_by(|a, b| a.position_m[2].total_cmp(&b.position_m[2]));
    for p in decimate(&pts, MAX_DRAWN) {
        let t = f64::from(p.thickness_m);
        let b = if t.is_finite() {
            ((t / THICKNESS_SCALE_M * BINS as f64) as usize).min(BINS - 1)
        } else {
            BINS
        };
        bins[b].push([p.position_m[0], p.position_m[1]]);
    }
    TopView {
        bins: bins
            .into_iter()
            .enumerate()
            .map(|(b, v)| {
                let t = if b == BINS {
                    f32::NAN
                } else {
                    ((b as f64 + 0.5) / BINS as f64 * THICKNESS_SCALE_M) as f32
                };
                let [r, g, bl] = thickness_colour(t);
                (Color32::from_rgb(r, g, bl), v)
            })
            .collect(),
    }
}

/// The window's own state.
#[derive(Debug)]
pub struct DrivePanel {
    pub open: bool,
    pub acquisition: String,
    pub positioning: String,
    pub trajectory: String,
    pub use_scan_matcher: bool,
    pub calibration: String,
    pub estimate_time_offset: bool,
    pub curves: bool,
    pub section_m: f64,
    pub view: DriveView,
    pub cloud_path: String,
    /// With a bag as the trajectory: `tf:WORLD:FRAME` or `topic:/odom`.
    pub pose_source: String,
    /// With a bag as the acquisition scans: both lidars' LaserScan topics.
    pub positioning_topic: String,
    pub acquisition_topic: String,
    /// What the form lacks, when Reconstruct was clicked without it.
    pub form_error: Option<String>,
    /// The outcome the cached views were built from, and the views.
    cached: Option<(usize, Vec<TopView>)>,
}

impl Default for DrivePanel {
    fn default() -> Self {
        DrivePanel {
            open: false,
            acquisition: String::new(),
            positioning: String::new(),
            trajectory: String::new(),
            use_scan_matcher: false,
            calibration: String::new(),
            estimate_time_offset: true,
            curves: false,
            section_m: 5.0,
            view: DriveView::SideBySide,
            cloud_path: "cloud.ply".into(),
            pose_source: "tf:map:laser".into(),
            positioning_topic: String::new(),
            acquisition_topic: String::new(),
            form_error: None,
            cached: None,
        }
    }
}

impl DrivePanel {
    /// Opens the window with the form filled from `files`.
    pub fn open_with(&mut self, files: &DriveFiles) {
        self.open = true;
        self.acquisition = files.acquisition.display().to_string();
        self.positioning = files
            .positioning
            .as_ref()
            .map_or(String::new(), |p| p.display().to_string());
        self.calibration = files.calibration.display().to_string();
        match &files.trajectory {
            TrajectorySpec::Tum(p) => {
                self.trajectory = p.display().to_string();
                self.use_scan_matcher = false;
            }
            TrajectorySpec::Icp => self.use_scan_matcher = true,
            TrajectorySpec::Bag { path, source } => {
                self.trajectory = path.display().to_string();
                self.pose_source = source.to_string();
                self.use_scan_matcher = false;
            }
        }
    }

    /// The files and settings the form describes, or what is missing.
    pub fn request(&self) -> Result<(DriveFiles, DriveSettings), String> {
        let need = |text: &str, what: &str| {
            let t = text.trim();
            if t.is_empty() {
                Err(format!("give {what}"))
            } else {
                Ok(std::path::PathBuf::from(t))
            }
        };
        let acquisition = need(&self.acquisition, "the acquisition scans")?;
        let calibration = need(&self.calibration, "the calibration's result file")?;
        let positioning = (!self.positioning.trim().is_empty())
            .then(|| std::path::PathBuf::from(self.positioning.trim()));
        let bag_topics = looks_like_bag(&acquisition).then(|| TopicPair {
            positioning: self.positioning_topic.trim().to_string(),
            acquisition: self.acquisition_topic.trim().to_string(),
        });
        if bag_topics
            .as_ref()
            .is_some_and(|t| t.positioning.is_empty() || t.acquisition.is_empty())
        {
            return Err(
                "the acquisition scans are a bag: give both lidars' LaserScan topics".into(),
            );
        }
        let trajectory = if self.use_scan_matcher {
            if positioning.is_none() && bag_topics.is_none() {
                return Err("the scan matcher needs the positioning scans".into());
            }
            TrajectorySpec::Icp
        } else {
            let path = need(&self.trajectory, "the trajectory (TUM file or bag)")?;
            let source = self.pose_source.trim();
            TrajectorySpec::parse(
                &path.display().to_string(),
                (looks_like_bag(&path) && !source.is_empty()).then_some(source),
            )?
        };
        let settings = DriveSettings {
            time_offset_range_s: self.estimate_time_offset.then_some(0.05),
            curves: self.curves.then(SweepSteps::default),
            sweep_stride: 2,
            section: Some(SectionRequest {
                distance_m: self.section_m,
                half_width_m: 0.25,
            }),
            ..DriveSettings::default()
        };
        Ok((
            DriveFiles {
                acquisition,
                positioning,
                trajectory,
                calibration,
                bag_topics,
            },
            settings,
        ))
    }

    pub fn ui(&mut self, ctx: &egui::Context, cx: &ViewContext, out: &mut CommandSink) {
        if !self.open {
            return;
        }
        let mut open = self.open;
        egui::Window::new(DRIVE_WINDOW_TITLE)
            .open(&mut open)
            .default_size([
                (ctx.content_rect().width() - 40.0).clamp(600.0, 1500.0),
                (ctx.content_rect().height() - 60.0).clamp(400.0, 1000.0),
            ])
            .resizable(true)
            .show(ctx, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.contents(ui, cx, out));
            });
        self.open = open;
    }

    fn contents(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        let drive = &cx.state.drive;
        self.form(ui, drive, out);
        ui.separator();
        let Some(outcome) = &drive.outcome else {
            ui.label("Reconstruct a drive to see it with the rough and the calibrated extrinsic.");
            return;
        };
        let key = std::sync::Arc::as_ptr(outcome) as usize;
        if self.cached.as_ref().is_none_or(|(k, _)| *k != key) {
            let views = outcome.report.candidates.iter().map(top_view).collect();
            self.cached = Some((key, views));
        }
        self.results(ui, cx, outcome, out);
    }

    fn form(&mut self, ui: &mut egui::Ui, drive: &DriveState, out: &mut CommandSink) {
        let browse = |ui: &mut egui::Ui, purpose: DialogPurpose, out: &mut CommandSink| {
            if ui.button("Browse…").clicked() {
                out.push(UiCommand::Dialog(purpose));
            }
        };
        let width = (ui.available_width() - 260.0).clamp(200.0, 700.0);
        let rows: [(&str, DialogPurpose, &str); 4] = [
            (
                "Acquisition scans",
                DialogPurpose::DriveAcquisition,
                "acquisition.json",
            ),
            (
                "Positioning scans",
                DialogPurpose::DrivePositioning,
                "for the scan matcher",
            ),
            (
                "Trajectory (TUM)",
                DialogPurpose::DriveTrajectory,
                "trajectory.tum",
            ),
            (
                "Calibration result",
                DialogPurpose::DriveCalibration,
                "calibration.json",
            ),
        ];
        for (k, (label, purpose, hint)) in rows.into_iter().enumerate() {
            ui.horizontal(|ui| {
                let l = ui.add_sized([130.0, 18.0], egui::Label::new(label));
                let enabled = !(k == 2 && self.use_scan_matcher);
                let text = match k {
                    0 => &mut self.acquisition,
                    1 => &mut self.positioning,
                    2 => &mut self.trajectory,
                    _ => &mut self.calibration,
                };
                ui.add_enabled(
                    enabled,
                    egui::TextEdit::singleline(text)
                        .hint_text(hint)
                        .desired_width(width),
                )
                .labelled_by(l.id);
                browse(ui, purpose, out);
            });
        }
        if looks_like_bag(std::path::Path::new(self.acquisition.trim())) {
            ui.horizontal(|ui| {
                ui.label("The scans are a ROS bag:");
                let l = ui.label("Positioning topic");
                ui.add(
                    egui::TextEdit::singleline(&mut self.positioning_topic).desired_width(160.0),
                )
                .labelled_by(l.id);
                let l = ui.label("Acquisition topic");
                ui.add(
                    egui::TextEdit::singleline(&mut self.acquisition_topic).desired_width(160.0),
                )
                .labelled_by(l.id);
            });
        }
        if !self.use_scan_matcher && looks_like_bag(std::path::Path::new(self.trajectory.trim())) {
            ui.horizontal(|ui| {
                let l = ui.label("Pose source");
                ui.add(egui::TextEdit::singleline(&mut self.pose_source).desired_width(220.0))
                    .labelled_by(l.id)
                    .on_hover_text("tf:WORLD_FRAME:LIDAR_FRAME (the tf chain) or topic:/odom (Odometry, PoseStamped, PoseWithCovarianceStamped)");
            });
        }
        ui.horizontal(|ui| {
            ui.checkbox(
                &mut self.use_scan_matcher,
                "Trajectory from the built-in scan matcher",
            )
            .on_hover_text(
                "Point-to-line ICP on the positioning scans: good enough for a short indoor \
                     drive. A real SLAM trajectory (TUM file) is better when you have one.",
            );
            ui.checkbox(
                &mut self.estimate_time_offset,
                "Estimate the clock offset (±50 ms)",
            );
            ui.checkbox(&mut self.curves, "Perturbation curves (slower)");
        });
        if self.use_scan_matcher {
            ui.label(
                RichText::new(
                    "The scan matcher drifts over long drives; a SLAM trajectory is better when available.",
                )
                .color(ui.visuals().warn_fg_color),
            );
        }
        ui.horizontal(|ui| {
            let running = drive.running();
            if ui
                .add_enabled(!running, egui::Button::new(RECONSTRUCT_LABEL))
                .clicked()
            {
                self.form_error = None;
                match self.request() {
                    Ok((files, settings)) => out.push(ModelCommand::Drive(DriveCommand::Run {
                        files: Box::new(files),
                        settings: Box::new(settings),
                    })),
                    Err(e) => self.form_error = Some(e),
                }
            }
            if let Some(job) = &drive.job {
                ui.add(
                    egui::ProgressBar::new(job.fraction as f32)
                        .desired_width(260.0)
                        .text(format!("{} {:.0} %", job.stage, job.fraction * 100.0)),
                );
                if job.kind == DriveJobKind::Run && ui.button("Cancel").clicked() {
                    out.push(ModelCommand::Drive(DriveCommand::Cancel));
                }
            }
        });
        if let Some(e) = self.form_error.as_ref().or(drive.error.as_ref()) {
            ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
        }
        if let Some(m) = &drive.message {
            ui.label(m);
        }
    }

    fn results(
        &mut self,
        ui: &mut egui::Ui,
        cx: &ViewContext,
        outcome: &DriveOutcome,
        out: &mut CommandSink,
    ) {
        let report = &outcome.report;
        ui.horizontal(|ui| {
            ui.label(format!(
                "{} scans, trajectory {}; clock offset {:+.1} ms",
                outcome.data.acquisition.frames.len(),
                outcome.data.trajectory_source,
                report.time_offset_s * 1e3
            ));
            ui.separator();
            ui.selectable_value(&mut self.view, DriveView::SideBySide, "Side by side");
            ui.selectable_value(&mut self.view, DriveView::Rough, "Rough");
            ui.selectable_value(&mut self.view, DriveView::Calibrated, "Calibrated");
        });
        let shown: Vec<usize> = match self.view {
            DriveView::SideBySide => (0..report.candidates.len()).collect(),
            DriveView::Rough => vec![0],
            DriveView::Calibrated => vec![report.candidates.len().saturating_sub(1)],
        };
        let width = ui.available_width();
        let each = (width / shown.len().max(1) as f32 - 8.0).max(200.0);
        ui.horizontal(|ui| {
            for &k in &shown {
                let Some(c) = report.candidates.get(k) else {
                    continue;
                };
                ui.vertical(|ui| {
                    let median = c.crispness.map_or("-".into(), |q| {
                        format!("{:.1} mm", q.median_thickness_m * 1e3)
                    });
                    ui.strong(format!(
                        "{} extrinsic: from above (median local thickness {median})",
                        c.candidate.label
                    ));
                    self.top_plot(ui, k, each, c);
                });
            }
        });
        legend_bar(ui);
        ui.separator();
        ui.columns(2, |cols| {
            self.section(&mut cols[0], cx, report, &shown, out);
            quality_table(&mut cols[1], report);
        });
        if report
            .candidates
            .last()
            .is_some_and(|c| !c.curves.is_empty())
        {
            ui.separator();
            curves_plot(ui, report.candidates.last());
        }
        if !report.notes.is_empty() || !outcome.trajectory_warnings.is_empty() {
            ui.separator();
            for n in outcome.trajectory_warnings.iter().chain(&report.notes) {
                ui.label(RichText::new(format!("note: {n}")).color(ui.visuals().warn_fg_color));
            }
        }
        ui.separator();
        ui.horizontal(|ui| {
            path_field(
                ui,
                "Cloud file",
                &mut self.cloud_path,
                "cloud.ply or cloud.pcd",
            );
            if ui.button("Browse…").clicked() {
                out.push(UiCommand::Dialog(DialogPurpose::DriveCloud));
            }
            if ui.button(EXPORT_CLOUD_LABEL).clicked() {
                out.push(ModelCommand::Drive(DriveCommand::ExportCloud {
                    index: report.candidates.len().saturating_sub(1),
                    path: self.cloud_path.trim().into(),
                }));
            }
        });
    }

    fn top_plot(&self, ui: &mut egui::Ui, k: usize, width: f32, c: &CandidateReport) {
        let Some((_, views)) = &self.cached else {
            return;
        };
        let Some(view) = views.get(k) else { return };
        Plot::new(("drive_top", k))
            .data_aspect(1.0)
            .width(width)
            .height((ui.ctx().content_rect().height() * 0.36).clamp(220.0, 420.0))
            .x_axis_label("x (m)")
            .y_axis_label("y (m)")
            .show(ui, |plot_ui| {
                for (colour, pts) in &view.bins {
                    if !pts.is_empty() {
                        plot_ui.points(
                            Points::new("", pts.clone())
                                .radius(1.2)
                                .color(*colour)
                                .allow_hover(false),
                        );
                    }
                }
                if let Some(s) = &c.section {
                    let o = s.cut.origin_m;
                    let a = s.cut.across();
                    let ends = vec![
                        [o[0] - 3.0 * a.x, o[1] - 3.0 * a.y],
                        [o[0] + 3.0 * a.x, o[1] + 3.0 * a.y],
                    ];
                    plot_ui.line(polyline(
                        "section",
                        ends,
                        Color32::from_rgb(200, 0, 200),
                        2.0,
                    ));
                }
            });
    }

    fn section(
        &mut self,
        ui: &mut egui::Ui,
        cx: &ViewContext,
        report: &crate::reconstruct::drive::DriveReport,
        shown: &[usize],
        out: &mut CommandSink,
    ) {
        ui.strong("Section across the path");
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.section_m, 0.0..=60.0)
                    .text("m along the path")
                    .step_by(0.1),
            );
            let busy = cx.state.drive.running();
            if ui
                .add_enabled(!busy, egui::Button::new(CUT_LABEL))
                .clicked()
            {
                out.push(ModelCommand::Drive(DriveCommand::Cut {
                    distance_m: self.section_m,
                    half_width_m: 0.25,
                }));
            }
        });
        for &k in shown {
            let Some(c) = report.candidates.get(k) else {
                continue;
            };
            let Some(s) = &c.section else { continue };
            let text = format!("{}: {}", c.candidate.label, s.describe());
            ui.label(text);
        }
        let colours = [
            Color32::from_rgb(230, 120, 30),
            Color32::from_rgb(40, 110, 230),
        ];
        Plot::new("drive_section")
            .data_aspect(1.0)
            .height((ui.ctx().content_rect().height() * 0.24).clamp(160.0, 300.0))
            .legend(Legend::default())
            .x_axis_label("across (m, left +)")
            .y_axis_label("z (m)")
            .show(ui, |plot_ui| {
                for &k in shown {
                    let Some(c) = report.candidates.get(k) else {
                        continue;
                    };
                    let Some(s) = &c.section else { continue };
                    let pts: Vec<[f64; 2]> = s.points.iter().map(|p| [p.across_m, p.z_m]).collect();
                    plot_ui.points(
                        Points::new(c.candidate.label.clone(), decimate(&pts, 8000))
                            .radius(1.5)
                            .color(colours[k.min(1)]),
                    );
                    if let Ok(w) = &s.width {
                        for x in [w.left_m, w.right_m] {
                            plot_ui.line(polyline(
                                "",
                                vec![[x, 0.0], [x, 2.5]],
                                colours[k.min(1)].gamma_multiply(0.6),
                                1.0,
                            ));
                        }
                    }
                }
            });
    }
}

/// The thickness colour scale, in words and colours.
fn legend_bar(ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.label("local thickness:");
        for b in 0..=BINS {
            let t = if b == BINS {
                f32::NAN
            } else {
                (b as f64 / BINS as f64 * THICKNESS_SCALE_M) as f32
            };
            let [r, g, bl] = thickness_colour(t);
            let text = if b == BINS {
                "no plane".to_string()
            } else if b % 2 == 0 {
                format!("{:.0}", f64::from(t) * 1e3)
            } else {
                "  ".into()
            };
            ui.label(
                RichText::new(text)
                    .background_color(Color32::from_rgb(r, g, bl))
                    .color(Color32::BLACK),
            );
        }
        ui.label(format!("mm (≥ {:.0} mm red)", THICKNESS_SCALE_M * 1e3));
    });
}

fn quality_table(ui: &mut egui::Ui, report: &crate::reconstruct::drive::DriveReport) {
    ui.strong("How crisp");
    egui::Grid::new("drive_quality")
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            for c in &report.candidates {
                ui.strong(&c.candidate.label);
            }
            ui.end_row();
            let row = |ui: &mut egui::Ui, name: &str, f: &dyn Fn(&CandidateReport) -> String| {
                ui.label(name);
                for c in &report.candidates {
                    ui.label(f(c));
                }
                ui.end_row();
            };
            row(ui, "scans placed", &|c| c.scans_placed.to_string());
            row(ui, "mean plane variance (mm²)", &|c| {
                c.crispness.map_or("-".into(), |q| {
                    format!("{:.2}", q.mean_plane_variance_m2 * 1e6)
                })
            });
            row(ui, "median local thickness (mm)", &|c| {
                c.crispness
                    .map_or("-".into(), |q| format!("{:.2}", q.median_thickness_m * 1e3))
            });
            row(ui, "largest planes: thickness (mm)", &|c| {
                c.planes
                    .iter()
                    .take(4)
                    .map(|p| format!("{:.1}", p.thickness_m * 1e3))
                    .collect::<Vec<_>>()
                    .join(", ")
            });
            row(ui, "most doubled plane: passes apart (mm)", &|c| {
                most_separated(&c.planes, 0.3).map_or("-".into(), |(p, s)| {
                    format!(
                        "{:.1} (noise {:.1}; {:.1} m²)",
                        s.median_m * 1e3,
                        s.noise_median_m * 1e3,
                        p.area_m2
                    )
                })
            });
            row(ui, "largest planes: passes apart (mm)", &|c| {
                c.planes
                    .iter()
                    .take(4)
                    .map(|p| {
                        p.separation
                            .map_or("-".into(), |s| format!("{:.1}", s.median_m * 1e3))
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            });
        });
}

/// The perturbation curves of the calibrated extrinsic: translation (mm)
/// and rotation (°), the residual above its minimum.
fn curves_plot(ui: &mut egui::Ui, c: Option<&CandidateReport>) {
    let Some(c) = c else { return };
    ui.strong("Perturbation curves (minimum should sit at 0)");
    let colours = [
        Color32::from_rgb(220, 50, 50),
        Color32::from_rgb(40, 160, 60),
        Color32::from_rgb(40, 90, 220),
    ];
    ui.columns(2, |cols| {
        for (col, rotation) in [(0usize, false), (1, true)] {
            let ui = &mut cols[col];
            Plot::new(("drive_curves", col))
                .height(200.0)
                .legend(Legend::default())
                .x_axis_label(if rotation {
                    "perturbation (°)"
                } else {
                    "perturbation (mm)"
                })
                .y_axis_label("residual above minimum (mm²)")
                .show(ui, |plot_ui| {
                    for (k, curve) in c
                        .curves
                        .iter()
                        .filter(|cv| cv.axis.is_rotation() == rotation)
                        .enumerate()
                    {
                        let scale = if rotation {
                            180.0 / std::f64::consts::PI
                        } else {
                            1e3
                        };
                        let min = curve
                            .points
                            .iter()
                            .map(|p| p.residual_m2)
                            .fold(f64::INFINITY, f64::min);
                        let pts: Vec<[f64; 2]> = curve
                            .points
                            .iter()
                            .map(|p| [p.delta * scale, (p.residual_m2 - min) * 1e6])
                            .collect();
                        let name = match curve.fit {
                            Some(f) => format!(
                                "{}: min {:+.2}, σ {:.2}",
                                curve.axis.name(),
                                f.minimum_at * scale,
                                f.sigma * scale
                            ),
                            None => format!("{}: no minimum (held)", curve.axis.name()),
                        };
                        plot_ui.line(polyline(name, pts, colours[k % 3], 2.0));
                    }
                });
        }
    });
}
