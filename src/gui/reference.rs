//! The reference picture panel (README "A palette from a picture"): the
//! picture, its palette as swatches, a button that takes the palette into
//! the look, and the eyedropper — arm it at a colour control ("pick"),
//! then click the picture.

use crate::params::ParamValue;
use crate::session::Command;

use super::app::EditorApp;

impl EditorApp {
    pub(super) fn reference_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Reference");
        let Some(reference) = self.editor.reference() else {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("reading the picture…");
            });
            return;
        };
        let (path, image, palette) = (
            reference.path.clone(),
            reference.image.clone(),
            reference.palette,
        );
        ui.label(path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        ))
        .on_hover_text(path.display().to_string());
        let stale = self
            .reference_texture
            .as_ref()
            .is_none_or(|(p, _)| *p != path);
        if stale {
            let size = [image.width() as usize, image.height() as usize];
            let colour = egui::ColorImage::from_rgba_unmultiplied(size, image.as_raw());
            let texture =
                ui.ctx()
                    .load_texture("reference picture", colour, egui::TextureOptions::LINEAR);
            self.reference_texture = Some((path.clone(), texture));
        }
        let texture = self
            .reference_texture
            .as_ref()
            .expect("loaded above")
            .1
            .clone();
        let width = ui.available_width().max(32.0);
        let scale = width / image.width() as f32;
        let size = egui::vec2(width, image.height() as f32 * scale);
        let sense = if self.eyedropper.is_some() {
            egui::Sense::click()
        } else {
            egui::Sense::hover()
        };
        let response = ui
            .add(egui::Image::new(egui::load::SizedTexture::new(texture.id(), size)).sense(sense));
        if let Some(key) = self.eyedropper {
            let response = response.on_hover_cursor(egui::CursorIcon::Crosshair);
            if response.clicked()
                && let Some(at) = response.interact_pointer_pos()
            {
                let local = (at - response.rect.min) / scale;
                self.command(Command::PickColour {
                    key,
                    x: local.x.max(0.0) as u32,
                    y: local.y.max(0.0) as u32,
                });
                self.eyedropper = None;
            }
            ui.label(format!("click the picture for `{key}`"));
        }
        ui.horizontal_wrapped(|ui| {
            for (key, colour) in palette.assignments() {
                let [r, g, b, _] = colour.0;
                let (rect, swatch) =
                    ui.allocate_exact_size(egui::vec2(18.0, 18.0), egui::Sense::hover());
                ui.painter()
                    .rect_filled(rect, 2.0, egui::Color32::from_rgb(r, g, b));
                swatch.on_hover_text(format!("{key} {colour}"));
            }
        });
        ui.horizontal(|ui| {
            if ui
                .button("Take its palette")
                .on_hover_text(
                    "Water fill and line, background, foam, crest, bubbles, streak and wall \
                     bands from the picture's colours (k-means in CIELAB, by role); Ctrl+Z undoes it",
                )
                .clicked()
            {
                self.command(Command::ApplyPalette);
            }
            if ui.button("Close").clicked() {
                self.command(Command::CloseReference);
                self.eyedropper = None;
            }
        });
        // The look's colours now, for comparing with the swatches.
        let params = self.editor.params();
        if let Some(ParamValue::Color(c)) = params.get("water_fill") {
            ui.small(format!("water fill now {c}"));
        }
    }
}
