//! The viewport's image on screen: the editor's newest render uploaded as
//! a texture, or the GPU's image drawn where it was rendered (a native
//! texture on the device, nothing read back). Which render is asked for,
//! and when, is the editor's ([`crate::session::editor`]'s scheduler).

use super::app::EditorApp;
use crate::render::RgbaImage;

/// `pixels` into the texture in `slot` (made, named `name`, the first
/// time), filtered linearly (a coarse image is scaled up smoothly).
pub(super) fn upload(
    ctx: &egui::Context,
    slot: &mut Option<egui::TextureHandle>,
    name: &str,
    pixels: &RgbaImage,
) {
    let image = egui::ColorImage::from_rgba_unmultiplied(
        [pixels.width as usize, pixels.height as usize],
        &pixels.pixels,
    );
    match slot {
        Some(t) => t.set(image, egui::TextureOptions::LINEAR),
        None => *slot = Some(ctx.load_texture(name, image, egui::TextureOptions::LINEAR)),
    }
}

impl EditorApp {
    /// Shows the editor's newest render: its device image, or its pixels
    /// uploaded (a coarse one is scaled up with linear filtering).
    pub(super) fn show_render(&mut self, ctx: &egui::Context) {
        let Some(result) = self.editor.shown() else {
            return;
        };
        match result.on_device.clone() {
            Some(image) => {
                self.show_native_texture(&image);
                self.displayed = None;
            }
            None => {
                let pixels = result.image.clone();
                upload(ctx, &mut self.texture, "viewport", &pixels);
                self.release_native_texture();
                self.displayed = Some(pixels);
            }
        }
        self.displayed_count += 1;
    }

    /// The texture the viewport draws: the GPU's image on the device when
    /// the last result was one, else the uploaded pixels.
    pub(super) fn viewport_texture(&self) -> Option<egui::TextureId> {
        match (self.editor.shown(), &self.native) {
            (Some(shown), Some((id, _))) if shown.on_device.is_some() => Some(*id),
            _ => self.texture.as_ref().map(|t| t.id()),
        }
    }

    /// Points the native texture at the GPU's new image (registering it
    /// with egui's wgpu renderer the first time); the image is not copied.
    #[cfg(feature = "gpu")]
    fn show_native_texture(&mut self, image: &crate::render::DeviceImage) {
        let Some(state) = &self.wgpu_state else {
            return;
        };
        let view = image
            .texture
            .create_view(&eframe::wgpu::TextureViewDescriptor::default());
        let mut renderer = state.renderer.write();
        let filter = eframe::wgpu::FilterMode::Linear;
        let id = match &self.native {
            Some((id, _)) => {
                renderer.update_egui_texture_from_wgpu_texture(&state.device, &view, filter, *id);
                *id
            }
            None => renderer.register_native_texture(&state.device, &view, filter),
        };
        self.native = Some((id, image.clone()));
    }

    #[cfg(not(feature = "gpu"))]
    fn show_native_texture(&mut self, image: &crate::render::DeviceImage) {
        match *image {}
    }

    /// Frees the native texture (a new simulation, or pixels shown again).
    pub(super) fn release_native_texture(&mut self) {
        if let (Some((id, _)), Some(state)) = (self.native.take(), &self.wgpu_state) {
            state.renderer.write().free_texture(&id);
        }
    }
}
