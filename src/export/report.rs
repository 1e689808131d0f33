//! The HTML report: one self-contained file (inline CSS and SVG, no
//! scripts, no external resources) with the pose, its uncertainty, the
//! inputs, the per-placement diagnostics, the notes and the assignment pictures.

use std::fmt::Write;

use super::report_svg::{face_colour, scan_svg};
use super::{convention_lines, num, ExportFormat, ExportPlacements, Frames};
use crate::assign::Role;
use crate::geometry::Pose;
use crate::io::result_file::{ResultFile, SigmaRecord};

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}\
th{background:#f3f3f3}td.n{text-align:right;font-family:monospace}code,.mono{font-family:monospace}\
.warn{background:#fff3cd;border:1px solid #e0b000;padding:.6em 1em;margin:.8em 0}\
.alert{background:#fde2e1;border:2px solid #c0392b;padding:.6em 1em;margin:.8em 0;font-weight:bold}\
.muted{color:#666}.pics{display:flex;flex-wrap:wrap;gap:1em}figure{margin:0}figcaption{font-size:.9em;color:#444}";

/// Escapes text for HTML element content and attribute values.
pub fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// A value of axis `i` (m or rad) in mm or degrees.
fn human(i: usize, v: f64) -> String {
    if i < 3 {
        format!("{:.3} mm", v * 1e3)
    } else {
        format!("{:.4}°", v.to_degrees())
    }
}

fn sigma_cell(i: usize, s: Option<&SigmaRecord>) -> String {
    match s.map(|s| s.to_array()[i]) {
        Some(Some(v)) => human(i, v),
        Some(None) => "held".into(),
        None => "<span class=\"muted\">not estimated</span>".into(),
    }
}

fn mm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.3}", v * 1e3)
    } else {
        "–".into()
    }
}

/// The whole report.
pub fn report(
    result: &ResultFile,
    frames: &Frames,
    pose: &Pose,
    placements: Option<&ExportPlacements>,
) -> String {
    let mut h = String::new();
    let title = format!(
        "Lidar calibration report: {} → {}",
        frames.parent, frames.child
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<!--\n{}-->\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        convention_lines(result, ExportFormat::Report, frames)
            .iter()
            .map(|l| format!("  {l}\n"))
            .collect::<String>(),
        esc(&title),
        esc(&title)
    );
    let _ = writeln!(
        h,
        "<p>Result created <b>{}</b> by {} {}. Estimator: {}. Combination: {}.</p>",
        esc(&result.created),
        esc(&result.software),
        esc(&result.version),
        esc(&result.estimator),
        esc(&result.combination)
    );
    if !result.checks_loosened.is_empty() {
        let _ = writeln!(
            h,
            "<div class=\"alert\">Checks loosened for this result (--allow): {}. The result was written although these checks failed.</div>",
            esc(&result.checks_loosened.join(", "))
        );
    }
    let _ = writeln!(
        h,
        "<p>Transform <code>{p}_from_{c}</code> = <code>positioning_from_acquisition</code>: maps points of the child frame <code>{c}</code> (acquisition lidar) into the parent frame <code>{p}</code> (positioning lidar). REP-103 (x forward, y left, z up); fixed-axis roll, pitch, yaw, R = Rz(yaw)·Ry(pitch)·Rx(roll).</p>",
        p = esc(&frames.parent),
        c = esc(&frames.child)
    );
    if let Some(parent) = &result.parent_frame {
        let _ = writeln!(h, "<p class=\"muted\">Parent frame: {}.</p>", esc(parent));
    }
    pose_section(&mut h, result, pose);
    inputs_section(&mut h, result);
    refinement_section(&mut h, result);
    budget_section(&mut h, result);
    f_cop_section(&mut h, result);
    placements_section(&mut h, result);
    notes_section(&mut h, result);
    pictures_section(&mut h, placements);
    h.push_str("</body>\n</html>\n");
    h
}

fn pose_section(h: &mut String, result: &ResultFile, pose: &Pose) {
    h.push_str("<h2>Pose</h2>\n<table><tr><th>axis</th><th>value</th><th>statistical 1σ</th><th>total 1σ (GUM: statistical + systematic)</th><th>value (SI, full precision)</th></tr>\n");
    let v = pose.to_vector();
    for (i, axis) in AXES.iter().enumerate() {
        let _ = writeln!(
            h,
            "<tr><td>{axis}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{} {}</td></tr>",
            human(i, v[i]),
            sigma_cell(i, result.sigma.as_ref()),
            sigma_cell(i, result.sigma_total.as_ref()),
            num(v[i]),
            if i < 3 { "m" } else { "rad" }
        );
    }
    h.push_str("</table>\n<p>\"held\": the axis was not estimated (kept from the rough pose or a measurement).</p>\n");
    h.push_str("<p>4×4 <code>positioning_from_acquisition</code> (row-major):</p>\n<table class=\"mono\">\n");
    for row in &result.positioning_from_acquisition {
        h.push_str("<tr>");
        for v in row {
            let _ = write!(h, "<td class=\"n\">{}</td>", num(*v));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    let q = result.quaternion_xyzw.map(num);
    let _ = writeln!(
        h,
        "<p>Quaternion (x, y, z, w): <span class=\"mono\">{}</span>. z: {}.</p>",
        q.join(", "),
        esc(&result.z_source)
    );
    let r = &result.rough;
    let _ = writeln!(
        h,
        "<p>Rough pose: xyz <span class=\"mono\">{}</span> m, rpy <span class=\"mono\">{}</span> rad.</p>",
        r.xyz.map(num).join(" "),
        r.rpy.map(num).join(" ")
    );
}

fn inputs_section(h: &mut String, result: &ResultFile) {
    let i = &result.inputs;
    h.push_str("<h2>Inputs</h2>\n<table>\n<tr><th>captures</th><td>");
    let names: Vec<String> = i
        .captures
        .iter()
        .enumerate()
        .map(|(k, c)| format!("{}. <code>{}</code>", k + 1, esc(c)))
        .collect();
    h.push_str(&names.join("<br>"));
    let seg = &i.segmentation;
    let mode = result
        .refinement
        .as_ref()
        .map(|r| match r.mode {
            crate::refine::RefineMode::Level => "level",
            crate::refine::RefineMode::Full6Dof => "full-6dof",
        })
        .unwrap_or("closed form only (no refinement)");
    let _ = writeln!(
        h,
        "</td></tr>\n<tr><th>rough file</th><td><code>{}</code></td></tr>\n\
<tr><th>segmentation</th><td>{} (h0 {} mm, min points {}, jump {} mm + {}·range, merge angle {:.2}°)</td></tr>\n\
<tr><th>z</th><td>{}</td></tr>\n<tr><th>min points per face</th><td>{}</td></tr>\n\
<tr><th>mode</th><td>{}</td></tr>\n<tr><th>estimator</th><td>{}</td></tr>\n</table>",
        esc(i.rough_file.as_deref().unwrap_or("(none recorded)")),
        esc(&format!("{:?}", seg.method).to_lowercase()),
        mm(seg.h0_m),
        seg.min_points,
        mm(seg.jump_abs_m),
        seg.jump_rel,
        seg.merge_angle_rad.to_degrees(),
        match i.z_m {
            Some(z) => format!("measured: {} m", num(z)),
            None => format!("{} (from the rough pose)", esc(&result.z_source)),
        },
        i.min_points_per_face,
        mode,
        esc(&result.estimator)
    );
}

fn budget_section(h: &mut String, result: &ResultFile) {
    h.push_str("<h2>Uncertainty budget</h2>\n");
    match &result.uncertainty_budget {
        None => {
            h.push_str("<p class=\"muted\">No budget (the joint refinement did not run).</p>\n")
        }
        Some(b) => {
            h.push_str("<table><tr><th>source</th><th>GUM type</th><th>prior 1σ</th>");
            for a in AXES {
                let _ = write!(h, "<th>{a}</th>");
            }
            h.push_str("</tr>\n");
            let row = |h: &mut String, name: &str, kind: &str, prior: &str, v: [f64; 6]| {
                let _ = write!(
                    h,
                    "<tr><td>{name}</td><td>{kind}</td><td class=\"n\">{prior}</td>"
                );
                for (i, x) in v.iter().enumerate() {
                    let _ = write!(h, "<td class=\"n\">{}</td>", human(i, *x));
                }
                h.push_str("</tr>\n");
            };
            for line in &b.sources {
                let angular = line.source.contains("level") || line.source.contains("angle");
                let prior = match line.prior_sigma {
                    Some(v) if angular => format!("{:.4}°", v.to_degrees()),
                    Some(v) => format!("{} mm", mm(v)),
                    None => "–".into(),
                };
                row(
                    h,
                    &esc(&line.source),
                    &esc(&line.gum_type),
                    &prior,
                    line.contribution.to_array(),
                );
            }
            row(h, "<b>total</b>", "", "", b.total.to_array());
            let _ = writeln!(h, "</table>\n<p class=\"muted\">{}</p>", esc(&b.method));
        }
    }
    h.push_str("<h2>Range offsets</h2>\n");
    match &result.range_offset_m {
        None => h.push_str("<p class=\"muted\">Not recorded.</p>\n"),
        Some(r) => {
            h.push_str("<table><tr><th>lidar</th><th>value</th><th>1σ</th><th>total 1σ</th><th>source</th></tr>\n");
            for (name, o) in [
                ("positioning", &r.positioning),
                ("acquisition", &r.acquisition),
            ] {
                let _ = writeln!(
                    h,
                    "<tr><td>{name}</td><td class=\"n\">{} mm</td><td class=\"n\">{} mm</td><td class=\"n\">{} mm</td><td>{}</td></tr>",
                    mm(o.value),
                    mm(o.sigma),
                    mm(o.sigma_total),
                    esc(&o.source)
                );
            }
            h.push_str("</table>\n");
        }
    }
}

fn f_cop_section(h: &mut String, result: &ResultFile) {
    let f = &result.f_cop_m;
    let _ = writeln!(
        h,
        "<h2>Coplanarity f_cop (mean distance of the acquisition points to the faces, mm)</h2>\n\
<table><tr><th></th><th>A</th><th>B</th><th>C</th><th>all</th></tr>\n\
<tr><td>before (rough pose)</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>\n\
<tr><td>after (result)</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>\n</table>",
        mm(f.before.a),
        mm(f.before.b),
        mm(f.before.c),
        mm(f.before.all),
        mm(f.after.a),
        mm(f.after.b),
        mm(f.after.c),
        mm(f.after.all)
    );
}

fn placements_section(h: &mut String, result: &ResultFile) {
    h.push_str("<h2>Placements</h2>\n<table><tr><th>#</th><th>capture</th><th>points per face</th><th>line rms (mm)</th><th>refined residual rms (mm): positioning, acquisition</th><th>outlier</th><th>warnings</th></tr>\n");
    let refined = result.refinement.as_ref().map(|r| &r.placements);
    if !result.placements.is_empty() {
        for (k, p) in result.placements.iter().enumerate() {
            let points: Vec<String> = p
                .points
                .iter()
                .map(|(r, n)| format!("{} {n}", esc(r)))
                .collect();
            let rms: Vec<String> = p
                .line_rms_m
                .iter()
                .map(|(r, v)| format!("{} {}", esc(r), mm(*v)))
                .collect();
            let (res, outlier) = match &p.refined {
                Some(d) => (
                    format!("{}, {}", mm(d.residual_rms_m[0]), mm(d.residual_rms_m[1])),
                    if d.outlier { "<b>yes</b>" } else { "no" },
                ),
                None => ("–".into(), "–"),
            };
            let warnings: Vec<String> = p.warnings.iter().map(|w| esc(w)).collect();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td class=\"n\">{res}</td><td>{outlier}</td><td>{}</td></tr>",
                k + 1,
                esc(p.capture.as_deref().unwrap_or("(in memory)")),
                points.join("<br>"),
                rms.join("<br>"),
                warnings.join("<br>")
            );
        }
    } else if let Some(list) = refined {
        // 6-DoF results have no closed form per placement: the refinement's rows.
        for (k, d) in list.iter().enumerate() {
            let name = result
                .inputs
                .captures
                .get(k)
                .map(String::as_str)
                .unwrap_or("?");
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td><code>{}</code></td><td>{} observations</td><td>–</td><td class=\"n\">{}, {}</td><td>{}</td><td></td></tr>",
                k + 1,
                esc(name),
                d.observations,
                mm(d.residual_rms_m[0]),
                mm(d.residual_rms_m[1]),
                if d.outlier { "<b>yes</b>" } else { "no" }
            );
        }
    }
    h.push_str("</table>\n");
    if let Some(r) = &result.refinement {
        if !r.excluded.is_empty() {
            let list: Vec<String> = r.excluded.iter().map(|n| n.to_string()).collect();
            let _ = writeln!(
                h,
                "<p>Left out of the solve: placement {}.</p>",
                list.join(", ")
            );
        }
    }
}

fn notes_section(h: &mut String, result: &ResultFile) {
    h.push_str("<h2>Warnings and notes</h2>\n");
    let mut any = false;
    if !result.checks_loosened.is_empty() {
        any = true;
        let _ = writeln!(
            h,
            "<div class=\"alert\">Checks loosened: {}</div>",
            esc(&result.checks_loosened.join(", "))
        );
    }
    for (k, p) in result.placements.iter().enumerate() {
        for w in &p.warnings {
            any = true;
            let _ = writeln!(
                h,
                "<div class=\"warn\">Placement {}: {}</div>",
                k + 1,
                esc(w)
            );
        }
    }
    if let Some(r) = &result.refinement {
        if !r.converged {
            any = true;
            h.push_str("<div class=\"alert\">The joint refinement did not converge.</div>\n");
        }
        if !r.notes.is_empty() {
            any = true;
            h.push_str("<ul>\n");
            for n in &r.notes {
                let _ = writeln!(h, "<li>{}</li>", esc(n));
            }
            h.push_str("</ul>\n");
        }
    }
    if !any {
        h.push_str("<p>None.</p>\n");
    }
}

fn pictures_section(h: &mut String, placements: Option<&ExportPlacements>) {
    h.push_str("<h2>Assignments</h2>\n");
    let legend: Vec<String> = [("A", Role::LA), ("B", Role::LB), ("C", Role::LC)]
        .iter()
        .map(|(n, r)| {
            format!(
                "<span style=\"color:{}\">■</span> face {n}",
                face_colour(*r)
            )
        })
        .collect();
    let _ = writeln!(
        h,
        "<p>Top views of each lidar's averaged scan (its own frame, metres; x up the page, y to the left): {}; grey: other beams.</p>",
        legend.join(", ")
    );
    let Some(placements) = placements else {
        h.push_str("<div class=\"warn\">Captures not given: pictures left out.</div>\n");
        return;
    };
    if !placements.missing.is_empty() {
        let list: Vec<String> = placements.missing.iter().map(|m| esc(m)).collect();
        let _ = writeln!(
            h,
            "<div class=\"warn\">Captures not found: pictures left out for<br>{}</div>",
            list.join("<br>")
        );
    }
    for p in &placements.placements {
        let name = esc(&p.name);
        let f = &p.faces;
        let pos = scan_svg(
            &format!("placement {} positioning lidar", p.number),
            &p.positioning,
            &[(Role::HA, &f.h_a), (Role::HB, &f.h_b)],
        );
        let acq = scan_svg(
            &format!("placement {} acquisition lidar", p.number),
            &p.acquisition,
            &[(Role::LA, &f.l_a), (Role::LB, &f.l_b), (Role::LC, &f.l_c)],
        );
        let _ = writeln!(
            h,
            "<h3>Placement {}: <code>{name}</code></h3>\n<div class=\"pics\">\n<figure>{pos}<figcaption>Positioning lidar: H_A, H_B</figcaption></figure>\n<figure>{acq}<figcaption>Acquisition lidar: L_A, L_B, L_C</figcaption></figure>\n</div>",
            p.number
        );
    }
}

fn refinement_section(h: &mut String, result: &ResultFile) {
    let Some(r) = &result.refinement else {
        return;
    };
    let correlation = match &r.strongest_correlation {
        Some((a, b, c)) => format!("{} – {}: {c:.3}", esc(a), esc(b)),
        None => "–".into(),
    };
    let _ = writeln!(
        h,
        "<h2>Joint refinement</h2>\n<table>\n<tr><th>estimated</th><td>{}</td></tr>\n<tr><th>held</th><td>{}</td></tr>\n\
<tr><th>converged</th><td>{} ({} iterations)</td></tr>\n<tr><th>residual scale</th><td>{:.3} (≈ 1 when the noise model fits)</td></tr>\n\
<tr><th>condition number</th><td>{:.3e}</td></tr>\n<tr><th>weakest direction</th><td>{}</td></tr>\n\
<tr><th>strongest correlation</th><td>{correlation}</td></tr>\n</table>",
        esc(&r.estimated.join(", ")),
        esc(&r.held.join(", ")),
        if r.converged { "yes" } else { "<b>no</b>" },
        r.iterations,
        r.residual_scale,
        r.condition_number,
        esc(&r.weakest_direction)
    );
    if let Some(angles) = &r.target_angles_rad {
        h.push_str("<p>Target face angles (estimated): ");
        let parts: Vec<String> = ["A|B", "A|C", "B|C"]
            .iter()
            .zip(angles)
            .map(|(n, [v, s])| format!("{n} {:.4}° ± {:.4}°", v.to_degrees(), s.to_degrees()))
            .collect();
        let _ = writeln!(h, "{}.</p>", parts.join(", "));
    }
}
