//! Each lidar's averaged scan in its own frame (top view, metres, equal
//! axes): points by segment, fitted lines, labels, the sensor origin and
//! its field of view, role windows whose edges can be dragged. Hovering a
//! segment highlights it and shows its fit; clicking selects it.

use egui::{Align2, Color32, RichText};
use egui_plot::{Legend, LineStyle, MarkerShape, Plot, PlotPoint, Points, Text};
use nalgebra::Point2;

use super::app::UiState;
use super::command::Command;
use super::plot::{decimate, loose_color, polyline, role_color, segment_color};
use super::state::{AppState, CaptureEntry};
use crate::assign::{bearing_of, distance_to_ray_m, nearest_segment, Role, RoleWindow};
use crate::pipeline::SensorView;
use crate::scan::SensorRole;

/// Pointer reach for picking a segment or a window edge (points).
const PICK_PX: f64 = 8.0;
/// At most this many points are drawn per view.
const MAX_DRAWN: usize = 6000;

/// Both scan views of the shown capture, side by side.
pub fn scans_ui(ui: &mut egui::Ui, state: &AppState, ui_state: &mut UiState, commands: &mut Vec<Command>) {
    let Some(c) = state.shown() else {
        ui.centered_and_justified(|ui| {
            ui.label("Open a capture directory (left panel, drag and drop, or the command line) to see its scans.");
        });
        return;
    };
    if let Some(e) = &c.load_error {
        ui.colored_label(ui.visuals().error_fg_color, format!("{}: could not be loaded", c.name));
        ui.label(RichText::new(e).color(ui.visuals().error_fg_color));
        return;
    }
    let Some(views) = c.views.clone() else {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(c.progress.clone().unwrap_or_else(|| "loading".into()));
        });
        return;
    };
    let height = (ui.available_height() - 40.0).max(200.0);
    ui.columns(2, |cols| {
        let sensors = [SensorRole::Positioning, SensorRole::Acquisition];
        for (col, sensor) in cols.iter_mut().zip(sensors) {
            scan_plot_ui(col, c, views.get(sensor), sensor, state.dark, ui_state, commands, height);
        }
    });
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
    ui_state: &mut UiState,
    commands: &mut Vec<Command>,
    height: f32,
) {
    let title = match sensor {
        SensorRole::Positioning => "Positioning lidar P (level)",
        SensorRole::Acquisition => "Acquisition lidar A (pitched)",
    };
    ui.horizontal(|ui| {
        ui.strong(title);
        ui.label(format!("{} points, {} segments", view.points.len(), view.segments.len()));
    });
    let plot_id = egui::Id::unique(("scan_plot", sensor));
    let previous: Hover = ui.data(|d| d.get_temp(plot_id)).unwrap_or_default();
    let dragging = ui_state.dragging.filter(|_| ui.input(|i| i.pointer.primary_down()));
    let windows: Vec<(Role, RoleWindow)> = Role::ALL
        .into_iter()
        .filter_map(|r| c.draft.get(r).map(|w| (r, w)))
        .filter(|(_, w)| w.sensor == sensor)
        .collect();
    let selected = c.selected_segment.filter(|(s, _)| *s == sensor).map(|(_, id)| id);
    let reach = view.points.iter().map(|p| p.range_m).fold(1.0, f64::max) * 1.05;
    let plot = Plot::new(plot_id)
        .data_aspect(1.0)
        .height(height)
        .x_axis_label("x (m)")
        .y_axis_label("y (m)")
        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
        .allow_drag(previous.edge.is_none() && dragging.is_none())
        .allow_double_click_reset(true);
    let response = plot.show(ui, |plot_ui| {
        fov_items(plot_ui, view, reach, dark);
        points_items(plot_ui, view, dark);
        let hover_query = plot_ui.pointer_coordinate().map(|p| Point2::new(p.x, p.y));
        let m_per_px = plot_ui.transform().dvalue_dpos()[0].abs();
        let hovered = hover_query.and_then(|q| nearest_segment(&view.segments, &view.points, &q, PICK_PX * m_per_px));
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
        (Hover { segment: hovered, edge }, hover_query)
    });
    let (hover, query) = response.inner;
    ui.data_mut(|d| {
        d.insert_temp(plot_id, hover);
        d.insert_temp(plot_id.with("transform"), response.transform);
    });
    let r = &response.response;
    if r.drag_started() {
        ui_state.dragging = previous.edge.or(hover.edge);
    }
    if let (Some((role, edge)), Some(q)) = (ui_state.dragging, query) {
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
                    commands.push(Command::SetWindow(role, rw));
                }
            }
        }
    }
    if r.drag_stopped() {
        ui_state.dragging = None;
    }
    if r.clicked() {
        commands.push(Command::SelectSegment(hover.segment.map(|id| (sensor, id))));
    }
    if hover.edge.is_some() || ui_state.dragging.is_some() {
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
pub fn segment_screen_pos(ctx: &egui::Context, c: &CaptureEntry, sensor: SensorRole, id: usize) -> Option<egui::Pos2> {
    let plot_id = egui::Id::unique(("scan_plot", sensor));
    let transform: egui_plot::PlotTransform = ctx.data(|d| d.get_temp(plot_id.with("transform")))?;
    let view = c.views.as_ref()?.get(sensor).clone();
    let s = view.segments.iter().find(|s| s.id == id)?;
    let p = view.points.get((s.first + s.last) / 2)?.xy;
    Some(transform.position_from_point(&PlotPoint::new(p.x, p.y)))
}

fn fov_items(plot_ui: &mut egui_plot::PlotUi<'_>, view: &SensorView, reach: f64, dark: bool) {
    let a = &view.averaged;
    let n = a.mean_ranges_m.len();
    let grey = if dark { Color32::from_gray(140) } else { Color32::from_gray(110) };
    if n > 0 {
        let ends = [a.angle_min_rad, a.bearing_rad(n - 1)];
        for (k, b) in ends.into_iter().enumerate() {
            let name = if k == 0 { "field of view" } else { "" };
            let line = polyline(name, vec![[0.0, 0.0], [reach * b.cos(), reach * b.sin()]], grey, 1.0)
                .style(LineStyle::dashed_loose());
            plot_ui.line(line.allow_hover(false));
        }
    }
    plot_ui.line(polyline("", vec![[0.0, 0.0], [0.3, 0.0]], grey, 2.0).allow_hover(false));
    plot_ui.points(
        Points::new("sensor origin", vec![[0.0, 0.0]])
            .shape(MarkerShape::Diamond)
            .radius(6.0)
            .color(grey)
            .filled(true),
    );
}

fn points_items(plot_ui: &mut egui_plot::PlotUi<'_>, view: &SensorView, dark: bool) {
    let mut in_segment = vec![false; view.points.len()];
    for s in &view.segments {
        for flag in in_segment.iter_mut().take(s.last + 1).skip(s.first) {
            *flag = true;
        }
    }
    let loose: Vec<[f64; 2]> = view
        .points
        .iter()
        .zip(&in_segment)
        .filter(|(_, inside)| !**inside)
        .map(|(p, _)| [p.xy.x, p.xy.y])
        .collect();
    let loose = decimate(&loose, MAX_DRAWN / 2);
    plot_ui.points(Points::new("", loose).radius(1.5).color(loose_color(dark)).allow_hover(false));
}

fn segment_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    c: &CaptureEntry,
    view: &SensorView,
    sensor: SensorRole,
    dark: bool,
    hovered: Option<usize>,
    selected: Option<usize>,
) {
    let text_color = if dark { Color32::from_gray(230) } else { Color32::from_gray(20) };
    let budget = MAX_DRAWN / view.segments.len().max(1);
    for s in &view.segments {
        let roles = c.draft.roles_of_segment(sensor, s, &view.points);
        let color = roles.first().map(|r| role_color(*r)).unwrap_or_else(|| segment_color(s.id, dark));
        let pts: Vec<[f64; 2]> = s.points(&view.points).iter().map(|p| [p.xy.x, p.xy.y]).collect();
        let highlight = hovered == Some(s.id) || selected == Some(s.id);
        plot_ui.points(
            Points::new("", decimate(&pts, budget))
                .radius(if highlight { 3.0 } else { 2.0 })
                .color(color.gamma_multiply(0.8))
                .allow_hover(false),
        );
        let line = &s.fit.line;
        let foot = |k: usize| {
            let q = line.point + line.direction.into_inner() * line.along_m(&view.points[k].xy);
            [q.x, q.y]
        };
        let (a, b) = (foot(s.first), foot(s.last));
        let width = if roles.is_empty() { 1.5 } else { 3.0 } + if highlight { 2.5 } else { 0.0 };
        let line_color = if selected == Some(s.id) { text_color } else { color };
        plot_ui.line(polyline("", vec![a, b], line_color, width).allow_hover(false));
        let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let role_text: Vec<&str> = roles.iter().map(|r| r.name()).collect();
        let mut label = format!("#{} · {:.2} m · {} pts", s.id, s.length_m, s.n_points());
        if !role_text.is_empty() {
            label = format!("{} {label}", role_text.join("+"));
        }
        let rich = RichText::new(label).size(if highlight { 13.0 } else { 11.0 }).color(if roles.is_empty() {
            text_color.gamma_multiply(0.75)
        } else {
            color
        });
        let rich = if roles.is_empty() { rich } else { rich.strong() };
        plot_ui.text(Text::new("", PlotPoint::new(mid[0], mid[1]), rich).anchor(Align2::LEFT_BOTTOM));
    }
}

fn window_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    windows: &[(Role, RoleWindow)],
    reach: f64,
    active: Option<(Role, usize)>,
) {
    for (role, w) in windows {
        let color = role_color(*role);
        for (edge, b) in [(0, w.window.min_rad), (1, w.window.max_rad)] {
            let hot = active == Some((*role, edge));
            let name = if edge == 0 { format!("{role} window") } else { String::new() };
            let line = polyline(name, vec![[0.0, 0.0], [reach * b.cos(), reach * b.sin()]], color, if hot { 3.0 } else { 1.0 })
                .style(if hot { LineStyle::Solid } else { LineStyle::dashed_dense() });
            plot_ui.line(line.allow_hover(false));
        }
        let mid = 0.5 * (w.window.min_rad + w.window.max_rad);
        let at = PlotPoint::new(reach * mid.cos(), reach * mid.sin());
        plot_ui.text(Text::new("", at, RichText::new(role.name()).strong().color(color).size(14.0)));
    }
}
