//! Inspection: overlay toggles and the plot along the timeline of the
//! particles per state and the water area or volume.

use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use crate::sequence::Dimension;
use crate::session::{FrameStats, Overlay};
use crate::state::ParticleState;

/// Colours of the states in overlays and the plot.
pub fn state_colour(state: ParticleState) -> egui::Color32 {
    match state {
        ParticleState::Droplet => egui::Color32::from_rgb(90, 170, 255),
        ParticleState::Concave => egui::Color32::from_rgb(240, 80, 60),
        ParticleState::Bubble => egui::Color32::from_rgb(250, 220, 70),
        ParticleState::Foam => egui::Color32::from_rgb(120, 230, 140),
    }
}

pub fn overlay_ui(ui: &mut egui::Ui, overlay: &mut Overlay) -> bool {
    let mut changed = false;
    ui.horizontal_wrapped(|ui| {
        changed |= ui
            .checkbox(&mut overlay.particles, "particles by state")
            .on_hover_text(
                "Dots coloured by state: droplet blue, concave red, bubble yellow, foam green",
            )
            .changed();
        changed |= ui
            .checkbox(&mut overlay.skeletons, "droplet skeletons")
            .changed();
        changed |= ui
            .checkbox(&mut overlay.streak, "streak field")
            .on_hover_text("The streak field W as a magenta tint")
            .changed();
    });
    changed
}

/// The plots: particles per state (droplets left out, they dwarf the
/// rest) and the water area or volume relative to the first frame. Returns
/// a frame to seek to when the user clicks in one.
pub fn plot_ui(
    ui: &mut egui::Ui,
    stats: &[FrameStats],
    current: usize,
    dimension: Dimension,
) -> Option<usize> {
    let mut seek = None;
    let height = ui.available_height().max(90.0);
    let width = (ui.available_width() - 8.0) / 2.0;
    let water_name = if dimension == Dimension::Two {
        "water area, % of frame 1"
    } else {
        "water volume, % of frame 1"
    };
    let first = stats.first().and_then(|s| s.water).filter(|w| *w > 0.0);
    ui.horizontal(|ui| {
        Plot::new("states-plot")
            .height(height)
            .width(width)
            .legend(Legend::default())
            .allow_scroll(false)
            .show(ui, |plot| {
                for state in [
                    ParticleState::Concave,
                    ParticleState::Bubble,
                    ParticleState::Foam,
                ] {
                    let points: PlotPoints = stats
                        .iter()
                        .enumerate()
                        .map(|(k, s)| [k as f64, s.counts[state.index()] as f64])
                        .collect();
                    plot.line(Line::new(state.name(), points).color(state_colour(state)));
                }
                plot.vline(VLine::new("frame", current as f64).color(egui::Color32::GRAY));
                if plot.response().clicked()
                    && let Some(p) = plot.pointer_coordinate()
                {
                    seek = Some(p.x.round().max(0.0) as usize);
                }
            });
        Plot::new("water-plot")
            .height(height)
            .width(width)
            .legend(Legend::default())
            .allow_scroll(false)
            .show(ui, |plot| {
                if let Some(first) = first {
                    let points: PlotPoints = stats
                        .iter()
                        .enumerate()
                        .filter_map(|(k, s)| s.water.map(|w| [k as f64, 100.0 * w / first]))
                        .collect();
                    plot.line(
                        Line::new(water_name, points).color(egui::Color32::from_rgb(120, 190, 255)),
                    );
                }
                plot.vline(VLine::new("frame", current as f64).color(egui::Color32::GRAY));
                if plot.response().clicked()
                    && let Some(p) = plot.pointer_coordinate()
                {
                    seek = Some(p.x.round().max(0.0) as usize);
                }
            });
    });
    seek
}

impl super::app::EditorApp {
    /// The inspector: overlay toggles, what the simulation is, what the
    /// reader noted, and the shown frame's particles per state.
    pub(super) fn inspect_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Inspect");
        let mut overlay = self.editor.overlay();
        if overlay_ui(ui, &mut overlay) {
            self.command(crate::session::Command::SetOverlay(overlay));
        }
        let Some(session) = self.editor.session() else {
            return;
        };
        let info = session.simulation().info();
        ui.separator();
        ui.label(format!(
            "{} frames, {} fps",
            session.simulation().len(),
            info.fps
        ));
        ui.label(format!(
            "{} · radius {}",
            info.dimension.name(),
            info.radius
        ));
        // What the reader set aside or guessed (a scene.json it could not
        // use, frames without ids, the folder it used).
        for note in &info.warnings {
            ui.label(egui::RichText::new(format!("note: {note}")).weak());
        }
        if let Some(stats) = session.stats().get(self.editor.current_frame()) {
            ui.separator();
            for state in ParticleState::ALL {
                ui.colored_label(
                    state_colour(state),
                    format!("{}: {}", state.name(), stats.counts[state.index()]),
                );
            }
            ui.label(format!("air: {:.2}", stats.air));
            if let Some(w) = stats.water {
                ui.label(format!("water: {w:.5}"));
            }
        }
    }
}
