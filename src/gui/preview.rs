//! The viewport's renders (request, poll) and the export dialog's job. The
//! viewport is progressive: coarse images (a quarter of the resolution,
//! scaled up with linear filtering) while the input is active, the full
//! image once it rests.

use std::path::PathBuf;

use super::dialogs::DialogPurpose;
use super::export_ui::ExportAction;
use crate::sequence::Dimension;
use crate::session::{Detail, Framing, RenderRequest};

use super::app::{EditorApp, RenderKey, SETTLE_S};

impl EditorApp {
    /// The export target: the viewport's framing (2D, widened to the
    /// export's aspect) or the 3D camera.
    pub(super) fn export_target(&self) -> Option<Framing> {
        match (self.doc.dimension(), &self.view, self.space_bounds) {
            (Dimension::Three, _, Some((min, max))) => Some(Framing::Space { min, max }),
            (Dimension::Two, Some(view), _) => {
                let seen = view.world_rect(self.viewport_size);
                let e = &self.saved.export;
                Some(Framing::Plane(crate::render::View2D::fit(
                    seen.min, seen.max, 0.0, e.width, e.height,
                )))
            }
            _ => None,
        }
    }

    pub(super) fn export_ui(&mut self, ctx: &egui::Context) {
        let numbers = self
            .session
            .as_ref()
            .map(|s| s.simulation().info().frame_numbers.clone())
            .unwrap_or_default();
        if let Some(job) = &self.saved.export.job
            && let Some(result) = job.poll()
        {
            self.saved.export.job = None;
            self.saved.export.message = Some(match result {
                Ok(r) => format!(
                    "wrote {} frames to {} ({} kB)",
                    r.frames,
                    r.path.display(),
                    r.bytes / 1000
                ),
                Err(e) => e.to_string(),
            });
        }
        match self.saved.export.ui(ctx, &numbers) {
            ExportAction::None => {}
            ExportAction::Browse => {
                let start = Some(PathBuf::from(self.saved.export.path.clone()));
                self.dialogs.open(DialogPurpose::ExportTarget, start, ctx);
            }
            ExportAction::Start { overwrite } => {
                let (Some(session), Some(target)) = (&self.session, self.export_target()) else {
                    return;
                };
                match self.saved.export.request(
                    &numbers,
                    overwrite,
                    &self.doc.params,
                    &self.doc.emitters,
                    target,
                ) {
                    Ok(mut request) => {
                        request.state_budget = self.saved.state_memory_mb.max(1) << 20;
                        let wake = ctx.clone();
                        self.saved.export.job = Some(crate::session::ExportJob::start_in(
                            session.simulation().clone(),
                            request,
                            move || wake.request_repaint(),
                            &self.workers,
                        ));
                    }
                    Err(e) => self.saved.export.message = Some(e.to_string()),
                }
            }
        }
    }

    pub(super) fn poll_render(&mut self, ctx: &egui::Context) {
        let Some(session) = &self.session else { return };
        let Some(result) = session.poll_render() else {
            return;
        };
        match &result.on_device {
            Some(image) => {
                self.show_native_texture(image);
                self.displayed = None;
            }
            None => {
                let image = egui::ColorImage::from_rgba_unmultiplied(
                    [result.image.width as usize, result.image.height as usize],
                    &result.image.pixels,
                );
                match &mut self.texture {
                    Some(t) => t.set(image, egui::TextureOptions::LINEAR),
                    None => {
                        self.texture =
                            Some(ctx.load_texture("viewport", image, egui::TextureOptions::LINEAR))
                    }
                }
                self.release_native_texture();
                self.displayed = Some(result.image.clone());
            }
        }
        self.displayed_count += 1;
        self.shown = Some(result);
    }

    /// The texture the viewport draws: the GPU's image on the device when
    /// the last result was one, else the uploaded pixels.
    pub(super) fn viewport_texture(&self) -> Option<egui::TextureId> {
        match (&self.shown, &self.native) {
            (Some(shown), Some((id, _))) if shown.on_device.is_some() => Some(*id),
            _ => self.texture.as_ref().map(|t| t.id()),
        }
    }

    /// Points the native texture at the GPU's new image (registering it
    /// with egui's wgpu renderer the first time); the image is not copied.
    #[cfg(feature = "gpu")]
    fn show_native_texture(&mut self, image: &crate::pipeline::DeviceImage) {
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
    fn show_native_texture(&mut self, image: &crate::pipeline::DeviceImage) {
        match *image {}
    }

    /// Frees the native texture (a new simulation, or pixels shown again).
    pub(super) fn release_native_texture(&mut self) {
        if let (Some((id, _)), Some(state)) = (self.native.take(), &self.wgpu_state) {
            state.renderer.write().free_texture(&id);
        }
    }

    /// Asks for the viewport's image when its key changed: coarse while
    /// the input is active (`dragging`: a widget or the viewport is dragged
    /// or the pointer is down; or the render's values changed within
    /// [`SETTLE_S`]), then the full image of the same key once it rested.
    /// The full image already asked for is not asked for again; playback
    /// asks for the next frame once the last one is shown.
    pub(super) fn request_render(
        &mut self,
        ctx: &egui::Context,
        rect: egui::Rect,
        now: f64,
        dragging: bool,
    ) {
        if self.session.is_none() {
            return;
        }
        let target = match (self.doc.dimension(), &self.view, self.space_bounds) {
            (Dimension::Three, _, Some((min, max))) => Framing::Space { min, max },
            (Dimension::Two, Some(view), _) => Framing::Plane(view.world_rect(rect.size())),
            _ => return,
        };
        let scale = self.saved.preview_scale.clamp(0.1, 1.0) * ctx.pixels_per_point();
        let width = ((rect.width() * scale).round() as u32).clamp(16, 4096);
        let height = ((rect.height() * scale).round() as u32).clamp(16, 4096);
        let renderer = self.preview_renderer();
        let Some(session) = &mut self.session else {
            return;
        };
        let key = RenderKey {
            frame: self.playback.frame,
            params: self.doc.params.clone(),
            target,
            width,
            height,
            overlay: self.overlay,
            renderer,
        };
        // Input: a drag, or a change of anything but the frame (playback
        // alone shows full images).
        let edited = self.last_key.as_ref().is_some_and(|k| {
            RenderKey {
                frame: key.frame,
                ..k.clone()
            } != key
        });
        if dragging || edited {
            self.input_at = Some(now);
        }
        let resting_for = self.input_at.map_or(f64::INFINITY, |t| now - t);
        let detail = if resting_for < SETTLE_S {
            Detail::Coarse
        } else {
            Detail::Full
        };
        let ready = session.ready_frames();
        // A frame shown in place of one still being computed is asked for
        // again once more of the state is ready.
        let stale = self.shown.as_ref().is_some_and(|s| {
            s.shown_frame != s.requested_frame || s.generation != session.generation()
        });
        let fresh_frames = ready != self.last_ready_when_sent;
        let refine = detail == Detail::Full && self.last_detail == Detail::Coarse;
        // Playback asks for its next frame once the last one is shown (a
        // newer request would stop a render that takes longer than a frame,
        // and none would ever be shown).
        // (A request the worker drops for want of ready frames is sent
        // again when more are ready.)
        let waiting = self
            .shown
            .as_ref()
            .is_some_and(|s| s.request_id != self.last_request);
        let paced = self.playback.playing && !edited && !dragging && waiting && !fresh_frames;
        if paced {
            return;
        }
        if self.last_key.as_ref() != Some(&key)
            || refine
            || (stale && fresh_frames)
            || (self.shown.is_none() && fresh_frames)
        {
            self.last_request = session.request_render(RenderRequest {
                id: 0,
                frame: key.frame,
                params: key.params.clone(),
                target: key.target,
                width,
                height,
                detail,
                overlay: key.overlay,
                renderer: key.renderer,
            });
            self.last_key = Some(key);
            self.last_detail = detail;
            self.last_ready_when_sent = ready;
        }
        if self.last_detail == Detail::Coarse {
            // Wake up to ask for the full image once the input rests.
            let left = (SETTLE_S - resting_for).max(0.0) + 0.01;
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(left));
        }
    }
}
