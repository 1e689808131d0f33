//! What the drive check window draws of an outcome: the top views binned
//! by thickness colour and the section points, built once per outcome (the
//! plots borrow them every frame), the thickness legend, the crispness
//! table and the perturbation curves.

use egui::{Color32, RichText};
use egui_plot::{Legend, Plot, PlotPoint, Points};

use crate::gui::plot::{decimate, polyline};
use crate::reconstruct::drive::{CandidateReport, DriveReport};
use crate::reconstruct::export::{thickness_colour, THICKNESS_SCALE_M};
use crate::reconstruct::files::DriveOutcome;
use crate::reconstruct::planes::most_separated;

/// At most this many points per top view, and per section (drawing only).
const MAX_DRAWN: usize = 40_000;
const MAX_SECTION_DRAWN: usize = 8_000;
/// Colour bins of the thickness scale (plus one for "no local plane").
const BINS: usize = 10;

/// The plot points of one outcome.
#[derive(Debug, Clone)]
pub struct DriveViews {
    /// The outcome (its address) and the drive job generation they were built for.
    pub key: (usize, u64),
    /// Per candidate: its top view's points, binned by colour.
    top: Vec<Vec<(Color32, Vec<PlotPoint>)>>,
    /// Per candidate: its section's points (across, z).
    sections: Vec<Vec<PlotPoint>>,
}

impl DriveViews {
    pub fn build(key: (usize, u64), outcome: &DriveOutcome) -> DriveViews {
        let candidates = &outcome.report.candidates;
        DriveViews {
            key,
            top: candidates.iter().map(top_bins).collect(),
            sections: candidates
                .iter()
                .map(|c| {
                    let pts: Vec<PlotPoint> = c.section.as_ref().map_or(Vec::new(), |s| {
                        s.points
                            .iter()
                            .map(|p| PlotPoint::new(p.across_m, p.z_m))
                            .collect()
                    });
                    decimate(&pts, MAX_SECTION_DRAWN)
                })
                .collect(),
        }
    }
}

/// One top view's points, binned by colour, lowest first.
fn top_bins(c: &CandidateReport) -> Vec<(Color32, Vec<PlotPoint>)> {
    let mut bins: Vec<Vec<PlotPoint>> = vec![Vec::new(); BINS + 1];
    for p in decimate(&c.cloud, MAX_DRAWN) {
        let t = f64::from(p.thickness_m);
        let b = if t.is_finite() {
            ((t / THICKNESS_SCALE_M * BINS as f64) as usize).min(BINS - 1)
        } else {
            BINS
        };
        bins[b].push(PlotPoint::new(p.position_m[0], p.position_m[1]));
    }
    bins.into_iter()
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
        .collect()
}

/// Candidate `k`'s cloud from above, with the section's cut across it.
pub fn top_plot(ui: &mut egui::Ui, k: usize, width: f32, c: &CandidateReport, views: &DriveViews) {
    let Some(bins) = views.top.get(k) else { return };
    Plot::new(("drive_top", k))
        .data_aspect(1.0)
        .width(width)
        .height((ui.ctx().content_rect().height() * 0.36).clamp(220.0, 420.0))
        .x_axis_label("x (m)")
        .y_axis_label("y (m)")
        .show(ui, |plot_ui| {
            for (colour, pts) in bins {
                if !pts.is_empty() {
                    plot_ui.points(
                        Points::new("", &pts[..])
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

/// The shown candidates' section points (across, z) and the walls found.
pub fn section_plot(ui: &mut egui::Ui, report: &DriveReport, shown: &[usize], views: &DriveViews) {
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
                let (Some(c), Some(pts)) = (report.candidates.get(k), views.sections.get(k)) else {
                    continue;
                };
                let colour = colours[k.min(1)];
                plot_ui.points(
                    Points::new(c.candidate.label.clone(), &pts[..])
                        .radius(1.5)
                        .color(colour),
                );
                if let Some(Ok(w)) = c.section.as_ref().map(|s| &s.width) {
                    for x in [w.left_m, w.right_m] {
                        plot_ui.line(polyline(
                            "",
                            vec![[x, 0.0], [x, 2.5]],
                            colour.gamma_multiply(0.6),
                            1.0,
                        ));
                    }
                }
            }
        });
}

/// The thickness colour scale, in words and colours.
pub fn legend_bar(ui: &mut egui::Ui) {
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

pub fn quality_table(ui: &mut egui::Ui, report: &DriveReport) {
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
pub fn curves_plot(ui: &mut egui::Ui, c: Option<&CandidateReport>) {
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
