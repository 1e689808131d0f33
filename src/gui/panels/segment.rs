//! Segmentation settings: h0 always in view, the rest folded. Every change
//! re-segments all captures in the background (one job per capture at a
//! time), also while a slider is dragged.

use egui::Slider;

use super::context::ViewContext;
use crate::gui::command::{CommandSink, ModelCommand};
use crate::segment::{SegmentMethod, SegmentParams};

/// The h0 slider's label (its value re-segments while it is dragged).
pub const H0_LABEL: &str = "h0";

pub struct SegmentPanel;

impl SegmentPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
        segment_ui(ui, cx, out);
    }
}

fn segment_ui(ui: &mut egui::Ui, cx: &ViewContext, out: &mut CommandSink) {
    let state = cx.state;
    let old = state.settings.segment;
    let mut p = old;
    ui.spacing_mut().slider_width = 80.0;
    ui.horizontal_wrapped(|ui| {
        ui.label("Segmentation:");
        ui.radio_value(&mut p.method, SegmentMethod::Robust, "robust");
        ui.radio_value(&mut p.method, SegmentMethod::Paper, "paper (h0 rule)");
        if ui.button("Defaults").clicked() {
            p = SegmentParams::default();
        }
    });
    ui.horizontal_wrapped(|ui| {
        let mut h0_mm = p.h0_m * 1e3;
        let r = ui.add(
            Slider::new(&mut h0_mm, 2.0..=150.0)
                .logarithmic(true)
                .text(H0_LABEL)
                .suffix(" mm"),
        );
        if r.changed() {
            p.h0_m = h0_mm * 1e-3;
        }
        r.on_hover_text("distance threshold: the paper's h0, or the robust rule's floor");
        let mut min = p.min_points as u32;
        if ui
            .add(Slider::new(&mut min, 2..=60).text("min points"))
            .changed()
        {
            p.min_points = min as usize;
        }
        let busy = state.captures.iter().any(|c| c.analysis_job.running);
        if busy {
            ui.spinner();
        }
    });
    egui::CollapsingHeader::new("More segmentation settings")
        .id_salt("more_segmentation")
        .show(ui, |ui| {
            egui::Grid::new("segment_grid")
                .num_columns(4)
                .spacing([12.0, 4.0])
                .show(ui, |ui| {
                    let mut jump_mm = p.jump_abs_m * 1e3;
                    ui.label("range jump");
                    if ui
                        .add(Slider::new(&mut jump_mm, 10.0..=500.0).suffix(" mm"))
                        .changed()
                    {
                        p.jump_abs_m = jump_mm * 1e-3;
                    }
                    ui.label("+ per metre");
                    ui.add(Slider::new(&mut p.jump_rel, 0.0..=0.3).fixed_decimals(3));
                    ui.end_row();
                    let mut merge_deg = p.merge_angle_rad.to_degrees();
                    ui.label("merge angle");
                    if ui
                        .add(Slider::new(&mut merge_deg, 0.0..=15.0).suffix("°"))
                        .changed()
                    {
                        p.merge_angle_rad = merge_deg.to_radians();
                    }
                    ui.label("RMS factor");
                    ui.add(Slider::new(&mut p.rms_factor, 1.0..=8.0));
                    ui.end_row();
                    let mut ints = [
                        p.lookahead as u32,
                        p.max_beam_gap as u32,
                        p.refine_passes as u32,
                    ];
                    ui.label("look-ahead");
                    ui.add(Slider::new(&mut ints[0], 1..=10).suffix(" pts"));
                    ui.label("max beam gap");
                    ui.add(Slider::new(&mut ints[1], 0..=20).suffix(" beams"));
                    ui.end_row();
                    ui.label("refine passes");
                    ui.add(Slider::new(&mut ints[2], 0..=20));
                    ui.end_row();
                    p.lookahead = ints[0] as usize;
                    p.max_beam_gap = ints[1] as usize;
                    p.refine_passes = ints[2] as usize;
                });
        });
    if p != old {
        out.push(ModelCommand::SetSegmentParams(p));
    }
}
