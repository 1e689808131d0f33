//! The plot items of a scan view: field of view and origin, loose points,
//! segments (points, fitted line, label) and role windows.

use egui::{Align2, Color32, RichText};
use egui_plot::{LineStyle, MarkerShape, PlotPoint, PlotUi, Points, Text};

use crate::assign::{Role, RoleWindow};
use crate::gui::model::CaptureEntry;
use crate::gui::plot::{decimate, loose_color, polyline, role_color, segment_color};
use crate::pipeline::SensorView;
use crate::scan::SensorRole;

/// At most this many points are drawn per view (drawing only).
const MAX_DRAWN: usize = 6000;

pub fn fov_items(plot_ui: &mut PlotUi<'_>, view: &SensorView, reach: f64, dark: bool) {
    let a = &view.averaged;
    let n = a.mean_ranges_m.len();
    let grey = if dark {
        Color32::from_gray(140)
    } else {
        Color32::from_gray(110)
    };
    if n > 0 {
        let ends = [a.angle_min_rad, a.bearing_rad(n - 1)];
        for (k, b) in ends.into_iter().enumerate() {
            let name = if k == 0 { "field of view" } else { "" };
            let line = polyline(
                name,
                vec![[0.0, 0.0], [reach * b.cos(), reach * b.sin()]],
                grey,
                1.0,
            )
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

pub fn points_items(plot_ui: &mut PlotUi<'_>, view: &SensorView, dark: bool) {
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
    plot_ui.points(
        Points::new("", loose)
            .radius(1.5)
            .color(loose_color(dark))
            .allow_hover(false),
    );
}

pub fn segment_items(
    plot_ui: &mut PlotUi<'_>,
    c: &CaptureEntry,
    view: &SensorView,
    sensor: SensorRole,
    dark: bool,
    hovered: Option<usize>,
    selected: Option<usize>,
) {
    let text_color = if dark {
        Color32::from_gray(230)
    } else {
        Color32::from_gray(20)
    };
    let budget = MAX_DRAWN / view.segments.len().max(1);
    for s in &view.segments {
        let roles = c.draft.roles_of_segment(sensor, s, &view.points);
        let color = roles
            .first()
            .map(|r| role_color(*r))
            .unwrap_or_else(|| segment_color(s.id, dark));
        let pts: Vec<[f64; 2]> = s
            .points(&view.points)
            .iter()
            .map(|p| [p.xy.x, p.xy.y])
            .collect();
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
        let line_color = if selected == Some(s.id) {
            text_color
        } else {
            color
        };
        plot_ui.line(polyline("", vec![a, b], line_color, width).allow_hover(false));
        let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let role_text: Vec<&str> = roles.iter().map(|r| r.name()).collect();
        let mut label = format!("#{} · {:.2} m · {} pts", s.id, s.length_m, s.n_points());
        if !role_text.is_empty() {
            label = format!("{} {label}", role_text.join("+"));
        }
        let rich = RichText::new(label)
            .size(if highlight { 13.0 } else { 11.0 })
            .color(if roles.is_empty() {
                text_color.gamma_multiply(0.75)
            } else {
                color
            });
        let rich = if roles.is_empty() {
            rich
        } else {
            rich.strong()
        };
        // Toward the sensor side, where the room is empty.
        let anchor = if mid[0] >= 0.0 {
            Align2::RIGHT_BOTTOM
        } else {
            Align2::LEFT_BOTTOM
        };
        plot_ui.text(Text::new("", PlotPoint::new(mid[0], mid[1]), rich).anchor(anchor));
    }
}

pub fn window_items(
    plot_ui: &mut PlotUi<'_>,
    windows: &[(Role, RoleWindow)],
    reach: f64,
    active: Option<(Role, usize)>,
) {
    for (role, w) in windows {
        let color = role_color(*role);
        for (edge, b) in [(0, w.window.min_rad), (1, w.window.max_rad)] {
            let hot = active == Some((*role, edge));
            let name = if edge == 0 {
                format!("{role} window")
            } else {
                String::new()
            };
            let line = polyline(
                name,
                vec![[0.0, 0.0], [reach * b.cos(), reach * b.sin()]],
                color,
                if hot { 3.0 } else { 1.0 },
            )
            .style(if hot {
                LineStyle::Solid
            } else {
                LineStyle::dashed_dense()
            });
            plot_ui.line(line.allow_hover(false));
        }
        let mid = 0.5 * (w.window.min_rad + w.window.max_rad);
        let at = PlotPoint::new(reach * mid.cos(), reach * mid.sin());
        plot_ui.text(Text::new(
            "",
            at,
            RichText::new(role.name()).strong().color(color).size(14.0),
        ));
    }
}
