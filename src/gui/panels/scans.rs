//! Each lidar's averaged scan in its own frame (top view, metres, equal
//! axes): points by segment, fitted lines, labels, the sensor origin and
//! its field of view, role windows whose edges can be dragged. Hovering a
//! segment highlights it and shows its fit; clicking selects it. Side by
//! side when there is room, one above the other in a narrow window.

use egui::RichText;
use egui_plot::{Legend, Plot, PlotPoint};
use nalgebra::Point2;

use super::context::ViewContext;
use super::scan_items::{fov_items, points_items, segment_items, window_items};
use crate::assign::{bearing_of, distance_to_ray_m, nearest_segment, Role, RoleWindow};
use crate::gui::command::{CommandSink, ModelCommand};
use crate::gui::model::CaptureEntry;
use crate::pipeline::SensorView;
use crate::scan::SensorRole;

/// Pointer reach for picking a segment or a window edge (points).
const PICK_PX: f64 = 8.0;

/// Narrower than this per view, the two views stack.
const MIN_SIDE_BY_SIDE: f32 = 300.0;

/// The scan views' own state.
#[derive(Debug)]
pub struct ScansPanel {
    /// A window edge being dragged: role, which edge (0 min, 1 max).
    dragging: Option<(Role, usize)>,
    /// Views start zoomed on the assigned faces (else the whole scan).
    pub zoom_target: bool,
    /// Reset the views' bounds on the next frame.
    reset: bool,
}

impl Default for ScansPanel {
    fn default() -> Self {
        ScansPanel {
            dragging: None,
            zoom_target: true,
            reset: false,
        }
    }
}

impl ScansPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        scans_ui(ui, cx, self, out);
    }
}

/// Both scan views of the shown capture.
fn scans_ui(ui: &mut egui::Ui, cx: &ViewContext, panel: &mut ScansPanel, out: &mut CommandSink) {
    let state = cx.state;
    let Some(c) = state.shown() else {
        ui.centered_and_justified(|ui| {
            ui.label("Open a capture directory (left panel, drag and drop, or the command line) to see its scans.");
        });
        return;
    };
    if let Some(e) = c.load_error() {
        ui.colored_label(
            ui.visuals().error_fg_color,
            format!("{}: could not be loaded", c.name),
        );
        ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
        return;
    }
    let Some(views) = c.views().cloned() else {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(match &c.load {
                crate::gui::model::LoadState::Loading(p) => p.clone(),
                _ => "segmenting".into(),
            });
        });
        return;
    };
    ui.horizontal(|ui| {
        let help = "drag: pan, Ctrl+wheel: zoom, double-click: reset, drag a window edge to move it, hover a segment for its fit, click to select";
        if ui.checkbox(&mut panel.zoom_target, "zoom to the target").on_hover_text(help).changed() {
            panel.reset = true;
        }
        if ui.button("Reset views").on_hover_text(help).clicked() {
            panel.reset = true;
        }
    });
    let reset = std::mem::take(&mut panel.reset);
    let gap = ui.spacing().item_spacing.x;
    let avail = ui.available_size();
    let side_by_side = (avail.x - gap) / 2.0 >= MIN_SIDE_BY_SIDE;
    let title = 34.0;
    let (width, height) = if side_by_side {
        ((avail.x - gap) / 2.0, (avail.y - title).max(160.0))
    } else {
        (
            avail.x.max(150.0),
            ((avail.y - gap) / 2.0 - title).max(140.0),
        )
    };
    let zoom = panel.zoom_target;
    let mut one = |ui: &mut egui::Ui, sensor: SensorRole| {
        ui.allocate_ui_with_layout(
            egui::vec2(width, height + title),
            egui::Layout::top_down(egui::Align::Min),
            |ui| {
                ui.set_width(width);
                scan_plot_ui(
                    ui,
                    c,
                    views.get(sensor),
                    sensor,
                    cx.dark,
                    &mut panel.dragging,
                    out,
                    [width, height],
                    reset,
                    zoom,
                );
            },
        );
    };
    if side_by_side {
        ui.horizontal_top(|ui| {
            one(ui, SensorRole::Positioning);
            one(ui, SensorRole::Acquisition);
        });
    } else {
        one(ui, SensorRole::Positioning);
        one(ui, SensorRole::Acquisition);
    }
}

/// The pointer's state over one view, remembered between frames so a press
/// on a window edge starts an edge drag rather than a pan.
#[derive(Debug, Clone, Copy, Default)]
struct Hover {
    segment: Option<usize>,
    edge: Option<(Role, usize)>,
}

#[allow(clippy::too_many_arguments)]
fn scan_plot_ui(
    ui: &mut egui::Ui,
    c: &CaptureEntry,
    view: &SensorView,
    sensor: SensorRole,
    dark: bool,
    dragging_edge: &mut Option<(Role, usize)>,
    out: &mut CommandSink,
    [width, height]: [f32; 2],
    reset: bool,
    zoom: bool,
) {
    let title = match sensor {
        SensorRole::Positioning => "Positioning lidar P (level)",
        SensorRole::Acquisition => "Acquisition lidar A (pitched)",
    };
    ui.horizontal_wrapped(|ui| {
        ui.strong(title);
        ui.weak(format!(
            "{} points, {} segments",
            view.points.len(),
            view.segments.len()
        ));
    });
    let plot_id = egui::Id::unique(("scan_plot", sensor));
    let previous: Hover = ui.data(|d| d.get_temp(plot_id)).unwrap_or_default();
    let dragging = dragging_edge.filter(|_| ui.input(|i| i.pointer.primary_down()));
    let windows: Vec<(Role, RoleWindow)> = Role::ALL
        .into_iter()
        .filter_map(|r| c.draft.get(r).map(|w| (r, w)))
        .filter(|(_, w)| w.sensor == sensor)
        .collect();
    let selected = c
        .selected_segment
        .filter(|(s, _)| *s == sensor)
        .map(|(_, id)| id);
    let reach = view.points.iter().map(|p| p.range_m).fold(1.0, f64::max) * 1.05;
    let mut plot = Plot::new(plot_id)
        .data_aspect(1.0)
        .width(width)
        .height(height)
        .x_axis_label("x (m)")
        .y_axis_label("y (m)")
        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
        .allow_drag(previous.edge.is_none() && dragging.is_none())
        .allow_scroll(false)
        .allow_double_click_reset(true);
    if zoom {
        // The assigned faces and the sensor, with a margin.
        let (mut lo, mut hi) = ([0.0f64, 0.0], [0.0f64, 0.0]);
        for (_, w) in &windows {
            for p in w.window.select(&view.points) {
                lo = [lo[0].min(p.xy.x), lo[1].min(p.xy.y)];
                hi = [hi[0].max(p.xy.x), hi[1].max(p.xy.y)];
            }
        }
        if !windows.is_empty() {
            // The box with a margin, widened on one axis to the plot's
            // aspect so that equal axes never crop it.
            let (lo, hi) = ([lo[0] - 0.5, lo[1] - 0.5], [hi[0] + 0.5, hi[1] + 0.5]);
            let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
            let (w, h) = (f64::from(width.max(1.0)), f64::from(height.max(1.0)));
            let m_per_px = ((hi[0] - lo[0]) / w).max((hi[1] - lo[1]) / h);
            let (half_x, half_y) = (m_per_px * w / 2.0, m_per_px * h / 2.0);
            plot = plot
                .default_x_bounds(centre[0] - half_x, centre[0] + half_x)
                .default_y_bounds(centre[1] - half_y, centre[1] + half_y);
        }
    }
    if reset {
        plot = plot.reset();
    }
    let response = plot.show(ui, |plot_ui| {
        fov_items(plot_ui, view, reach, dark);
        points_items(plot_ui, view, dark);
        let hover_query = plot_ui.pointer_coordinate().map(|p| Point2::new(p.x, p.y));
        let m_per_px = plot_ui.transform().dvalue_dpos()[0].abs();
        let hovered = hover_query
            .and_then(|q| nearest_segment(&view.segments, &view.points, &q, PICK_PX * m_per_px));
        segment_items(plot_ui, c, view, sensor, dark, hovered, selected);
        let edge = hover_query.and_then(|q| {
            windows
                .iter()
                .flat_map(|(r, w)| [(*r, 0, w.window.min_rad), (*r, 1, w.window.max_rad)])
                .map(|(r, e, b)| (r, e, distance_to_ray_m(&q, b)))
                .filter(|(_, _, d)| *d <= PICK_PX * m_per_px)
                .min_by(|a, b| a.2.total_cmp(&b.2))
                .map(|(r, e, _)| (r, e))
        });
        window_items(plot_ui, &windows, reach, edge.or(dragging));
        (
            Hover {
                segment: hovered,
                edge,
            },
            hover_query,
        )
    });
    let (hover, query) = response.inner;
    ui.data_mut(|d| {
        d.insert_temp(plot_id, hover);
        d.insert_temp(plot_id.with("transform"), response.transform);
    });
    let r = &response.response;
    if r.drag_started() {
        *dragging_edge = previous.edge.or(hover.edge);
    }
    if let (Some((role, edge)), Some(q)) = (*dragging_edge, query) {
        if r.dragged() {
            if let Some(rw) = c.draft.get(role) {
                let mut rw = rw;
                let b = bearing_of(&q);
                if edge == 0 {
                    rw.window.min_rad = b;
                } else {
                    rw.window.max_rad = b;
                }
                if rw.window.min_rad < rw.window.max_rad && c.draft.get(role) != Some(rw) {
                    out.push(ModelCommand::SetWindow(role, rw));
                }
            }
        }
    }
    if r.drag_stopped() {
        *dragging_edge = None;
    }
    if r.clicked() {
        out.push(ModelCommand::SelectSegment(
            hover.segment.map(|id| (sensor, id)),
        ));
    }
    if hover.edge.is_some() || dragging_edge.is_some() {
        ui.ctx().set_cursor_icon(egui::CursorIcon::ResizeHorizontal);
    }
    if let Some(id) = hover.segment {
        if let Some(s) = view.segments.iter().find(|s| s.id == id) {
            let roles = c.draft.roles_of_segment(sensor, s, &view.points);
            let roles: Vec<&str> = roles.iter().map(|r| r.name()).collect();
            r.clone().on_hover_ui_at_pointer(|ui| {
                ui.strong(format!("segment #{id}"));
                ui.label(format!("{} points, {:.3} m long", s.n_points(), s.length_m));
                ui.label(format!("fit residual (RMS): {:.1} mm", s.fit.rms_m * 1e3));
                ui.label(format!(
                    "bearings {:.1}° … {:.1}°",
                    s.bearing_min_rad.to_degrees(),
                    s.bearing_max_rad.to_degrees()
                ));
                if !roles.is_empty() {
                    ui.label(format!("role: {}", roles.join(", ")));
                }
                ui.weak("click to select, then 1–5 for a role");
            });
        }
    }
}

/// Where (in screen points) the middle point of a segment was drawn in the
/// last frame: what a click on that segment would hit.
pub fn segment_screen_pos(
    ctx: &egui::Context,
    c: &CaptureEntry,
    sensor: SensorRole,
    id: usize,
) -> Option<egui::Pos2> {
    let plot_id = egui::Id::unique(("scan_plot", sensor));
    let transform: egui_plot::PlotTransform =
        ctx.data(|d| d.get_temp(plot_id.with("transform")))?;
    let view = c.views()?.get(sensor).clone();
    let s = view.segments.iter().find(|s| s.id == id)?;
    let p = view.points.get((s.first + s.last) / 2)?.xy;
    Some(transform.position_from_point(&PlotPoint::new(p.x, p.y)))
}
