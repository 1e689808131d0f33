//! The report's assignment pictures: one lidar's scan as an inline SVG, top
//! view (x forward = up, y left = left), metres, with its faces coloured.

use nalgebra::Point2;

use crate::assign::Role;

const WIDTH: f64 = 420.0;
const HEIGHT: f64 = 360.0;
const MARGIN: f64 = 28.0;

/// The colour of a face (A red, B blue, C green).
pub fn face_colour(role: Role) -> &'static str {
    match role {
        Role::HA | Role::LA => "#d62728",
        Role::HB | Role::LB => "#1f77b4",
        Role::LC => "#2ca02c",
    }
}

/// A "nice" length (1, 2 or 5 × 10^k) near a fifth of `span`.
fn nice_step(span: f64) -> f64 {
    let raw = (span / 5.0).max(1e-3);
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// One scan: every beam grey, each role's points in its face colour, the
/// sensor's axes at the origin, a grid in metres, a scale bar and a legend.
pub fn scan_svg(title: &str, all: &[Point2<f64>], faces: &[(Role, &[Point2<f64>])]) -> String {
    // Bounds in (screen-right = -y, screen-up = x) around the faces (all
    // the beams when no face has points), with the sensor's origin inside.
    let (mut lo_u, mut hi_u, mut lo_v, mut hi_v) = (-0.5f64, 0.5f64, -0.2f64, 0.5f64);
    let face_points: Vec<&Point2<f64>> = faces.iter().flat_map(|(_, f)| f.iter()).collect();
    let framed: Vec<&Point2<f64>> = if face_points.is_empty() {
        all.iter().collect()
    } else {
        face_points
    };
    for p in framed {
        if p.x.is_finite() && p.y.is_finite() {
            lo_u = lo_u.min(-p.y);
            hi_u = hi_u.max(-p.y);
            lo_v = lo_v.min(p.x);
            hi_v = hi_v.max(p.x);
        }
    }
    let span = (hi_u - lo_u).max(hi_v - lo_v);
    let pad = 0.05 * span;
    let (lo_u, hi_u, lo_v, hi_v) = (lo_u - pad, hi_u + pad, lo_v - pad, hi_v + pad);
    let scale =
        ((WIDTH - 2.0 * MARGIN) / (hi_u - lo_u)).min((HEIGHT - 2.0 * MARGIN) / (hi_v - lo_v));
    let cu = (lo_u + hi_u) / 2.0;
    let cv = (lo_v + hi_v) / 2.0;
    let sx = |u: f64| WIDTH / 2.0 + (u - cu) * scale;
    let sy = |v: f64| HEIGHT / 2.0 - (v - cv) * scale;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" role=\"img\">\n<title>{title}</title>\n<rect x=\"0\" y=\"0\" width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"#fff\" stroke=\"#999\"/>\n"
    );
    // Grid every `step` metres, labelled.
    let step = nice_step(span);
    let grid = |lo: f64, hi: f64| {
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect::<Vec<_>>()
    };
    for u in grid(lo_u, hi_u) {
        let x = sx(u);
        s.push_str(&format!(
            "<line x1=\"{x:.1}\" y1=\"0\" x2=\"{x:.1}\" y2=\"{HEIGHT}\" stroke=\"#eee\"/>\n<text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"9\" fill=\"#888\" text-anchor=\"middle\">y {} m</text>\n",
            HEIGHT - 4.0,
            trim(-u)
        ));
    }
    for v in grid(lo_v, hi_v) {
        let y = sy(v);
        s.push_str(&format!(
            "<line x1=\"0\" y1=\"{y:.1}\" x2=\"{WIDTH}\" y2=\"{y:.1}\" stroke=\"#eee\"/>\n<text x=\"3\" y=\"{:.1}\" font-size=\"9\" fill=\"#888\">x {} m</text>\n",
            y - 2.0,
            trim(v)
        ));
    }
    // The sensor's axes: x up the page, y to the left.
    let (ox, oy) = (sx(0.0), sy(0.0));
    let axis = 0.6 * step * scale;
    s.push_str(&format!(
        "<line x1=\"{ox:.1}\" y1=\"{oy:.1}\" x2=\"{ox:.1}\" y2=\"{:.1}\" stroke=\"#000\" stroke-width=\"1.5\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">x</text>\n\
<line x1=\"{ox:.1}\" y1=\"{oy:.1}\" x2=\"{:.1}\" y2=\"{oy:.1}\" stroke=\"#000\" stroke-width=\"1.5\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">y</text>\n\
<circle cx=\"{ox:.1}\" cy=\"{oy:.1}\" r=\"3\" fill=\"#000\"/>\n",
        oy - axis,
        ox + 3.0,
        oy - axis,
        ox - axis,
        ox - axis - 4.0,
        oy - 4.0
    ));
    let dot = |p: &Point2<f64>, colour: &str, r: f64| {
        format!(
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r}\" fill=\"{colour}\"/>",
            sx(-p.y),
            sy(p.x)
        )
    };
    s.push_str("<g>");
    let inside = |p: &&Point2<f64>| {
        let (x, y) = (sx(-p.y), sy(p.x));
        x.is_finite() && y.is_finite() && (0.0..=WIDTH).contains(&x) && (0.0..=HEIGHT).contains(&y)
    };
    for p in all.iter().filter(inside) {
        s.push_str(&dot(p, "#bbb", 1.2));
    }
    s.push_str("</g>\n");
    for (role, points) in faces {
        s.push_str(&format!("<g data-face=\"{}\">", role.name()));
        for p in points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
            s.push_str(&dot(p, face_colour(*role), 1.8));
        }
        s.push_str("</g>\n");
    }
    // Scale bar (bottom right) and legend (top right).
    let bar = step * scale;
    let (bx, by) = (WIDTH - MARGIN - bar, HEIGHT - 18.0);
    s.push_str(&format!(
        "<line x1=\"{bx:.1}\" y1=\"{by:.1}\" x2=\"{:.1}\" y2=\"{by:.1}\" stroke=\"#000\" stroke-width=\"2\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{} m</text>\n",
        bx + bar,
        bx + bar / 2.0,
        by - 4.0,
        trim(step)
    ));
    let mut ly = 16.0;
    let lx = WIDTH - 118.0;
    s.push_str(&format!(
        "<rect x=\"{:.1}\" y=\"2\" width=\"114\" height=\"{:.1}\" fill=\"#fff\" fill-opacity=\"0.85\" stroke=\"#ccc\"/>\n",
        lx - 8.0,
        15.0 * (faces.len() + 1) as f64 + 4.0
    ));
    for (role, points) in faces {
        s.push_str(&format!(
            "<circle cx=\"{lx}\" cy=\"{:.1}\" r=\"4\" fill=\"{}\"/><text x=\"{}\" y=\"{ly:.1}\" font-size=\"11\">{} ({} points)</text>\n",
            ly - 4.0,
            face_colour(*role),
            lx + 8.0,
            role.name(),
            points.len()
        ));
        ly += 15.0;
    }
    s.push_str(&format!(
        "<circle cx=\"{lx}\" cy=\"{:.1}\" r=\"3\" fill=\"#bbb\"/><text x=\"{}\" y=\"{ly:.1}\" font-size=\"11\">other beams</text>\n</svg>\n",
        ly - 4.0,
        lx + 8.0
    ));
    s
}

/// A grid label: the step's multiple without float noise (`0.30000000000000004` → `0.3`).
fn trim(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}
