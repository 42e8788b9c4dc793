//! The parameter controls, generated from the one parameter table: a
//! slider (with range, unit and tooltip), a toggle, a colour picker or a
//! choice per row, grouped State / Shape / Look. No parameter is listed here.

use glam::Vec3;

pub use super::keys_ui::KeyFrames;
use super::keys_ui::{curve_ui, key_button};
use crate::params::{
    AirEmitter, PARAMS, ParamGroup, ParamKind, ParamSpec, ParamValue, Params, Rgba,
};
use crate::session::KeyEdit;

fn tooltip(spec: &ParamSpec) -> String {
    let unit = if spec.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", spec.unit)
    };
    format!(
        "{}\n\nkey `{}` · {}{unit}",
        spec.description.trim(),
        spec.key,
        spec.kind.range_text()
    )
}

/// A parameter's slider, clamped to its range, with its unit and tooltip;
/// true when the user moved it.
fn slider_ui<N: egui::emath::Numeric>(
    ui: &mut egui::Ui,
    spec: &ParamSpec,
    tip: &str,
    value: &mut N,
    range: std::ops::RangeInclusive<N>,
    logarithmic: bool,
) -> bool {
    let mut slider = egui::Slider::new(value, range)
        .text(spec.label)
        .logarithmic(logarithmic)
        .clamping(egui::SliderClamping::Always);
    if !spec.unit.is_empty() {
        slider = slider.suffix(format!(" {}", spec.unit));
    }
    ui.add(slider).on_hover_text(tip).changed()
}

/// One control; returns the new value when the user changed it.
fn control_ui(ui: &mut egui::Ui, spec: &ParamSpec, value: ParamValue) -> Option<ParamValue> {
    let tip = tooltip(spec);
    match (spec.kind, value) {
        (
            ParamKind::Float {
                min,
                max,
                logarithmic,
                ..
            },
            ParamValue::Float(mut v),
        ) => slider_ui(ui, spec, &tip, &mut v, min..=max, logarithmic)
            .then_some(ParamValue::Float(v)),
        (ParamKind::Int { min, max, .. }, ParamValue::Int(mut v)) => {
            slider_ui(ui, spec, &tip, &mut v, min..=max, false).then_some(ParamValue::Int(v))
        }
        (ParamKind::Bool { .. }, ParamValue::Bool(mut v)) => ui
            .checkbox(&mut v, spec.label)
            .on_hover_text(tip)
            .changed()
            .then_some(ParamValue::Bool(v)),
        (ParamKind::Color { .. }, ParamValue::Color(c)) => {
            let mut colour = egui::Color32::from_rgba_unmultiplied(c.0[0], c.0[1], c.0[2], c.0[3]);
            let changed = ui
                .horizontal(|ui| {
                    let r = ui
                        .color_edit_button_srgba(&mut colour)
                        .on_hover_text(tip.clone());
                    ui.label(spec.label).on_hover_text(tip);
                    r.changed()
                })
                .inner;
            changed.then(|| ParamValue::Color(Rgba(colour.to_srgba_unmultiplied())))
        }
        (ParamKind::Choice { options, .. }, ParamValue::Choice(mut i)) => {
            let before = i;
            egui::ComboBox::from_label(spec.label)
                .selected_text(options[i])
                .show_ui(ui, |ui| {
                    for (k, name) in options.iter().enumerate() {
                        ui.selectable_value(&mut i, k, *name);
                    }
                });
            (i != before).then_some(ParamValue::Choice(i))
        }
        (ParamKind::Vec3 { min, max, .. }, ParamValue::Vec3(mut v)) => {
            let changed = ui
                .horizontal(|ui| {
                    let mut changed = false;
                    for c in &mut v {
                        changed |= ui
                            .add(egui::DragValue::new(c).range(min..=max).speed(0.05))
                            .on_hover_text(tip.clone())
                            .changed();
                    }
                    ui.label(format!("{} ({})", spec.label, spec.unit))
                        .on_hover_text(tip);
                    changed
                })
                .inner;
            changed.then_some(ParamValue::Vec3(v))
        }
        _ => None,
    }
}

/// What the user did in a group's controls: values changed (in the copy
/// given) and key edits to send.
#[derive(Default)]
pub struct GroupEdits {
    pub changed: bool,
    pub keys: Vec<KeyEdit>,
}

/// One row: its key button, the eyedropper's "pick" where one is armed
/// for colours, the control (of the value at the current frame; a keyed
/// parameter's change keys it there) and, keyed, its curve. K pressed
/// over the row toggles its key.
fn row_ui(
    ui: &mut egui::Ui,
    spec: &ParamSpec,
    params: &mut Params,
    frames: KeyFrames<'_>,
    eyedropper: Option<&mut Option<&'static str>>,
    edits: &mut GroupEdits,
) {
    let value = params
        .value_at(spec.key, frames.current)
        .expect("table key");
    let row = ui.horizontal(|ui| {
        edits.keys.extend(key_button(ui, spec, params, frames));
        if let Some(armed) = eyedropper {
            let on = *armed == Some(spec.key);
            if ui
                .selectable_label(on, "pick")
                .on_hover_text("Then click the reference picture to take this colour from it")
                .clicked()
            {
                *armed = if on { None } else { Some(spec.key) };
            }
        }
        if let Some(v) = control_ui(ui, spec, value) {
            edits.changed |= params.set_at(spec.key, frames.current, v).is_ok();
        }
    });
    let hovered = ui.rect_contains_pointer(row.response.rect);
    if hovered && !ui.ctx().egui_wants_keyboard_input() && ui.input(|i| i.key_pressed(egui::Key::K))
    {
        edits.keys.push(KeyEdit::Toggle(spec.key));
    }
    if let Some(track) = params.keys.track(spec.key) {
        let track = track.clone();
        edits.keys.extend(curve_ui(ui, spec, &track, frames));
    }
}

/// Every parameter of a group, shown at the current frame (`frames`).
/// With a reference picture open (`eyedropper` given), each colour control
/// has a "pick" button that arms the eyedropper for it (or disarms it).
pub fn group_ui(
    ui: &mut egui::Ui,
    group: ParamGroup,
    params: &mut Params,
    filter: &str,
    frames: KeyFrames<'_>,
    mut eyedropper: Option<&mut Option<&'static str>>,
) -> GroupEdits {
    let mut edits = GroupEdits::default();
    let filter = filter.to_lowercase();
    // Effect toggles first, then the rest in table order.
    let rows: Vec<&ParamSpec> = PARAMS
        .iter()
        .filter(|s| s.group == group)
        .filter(|s| {
            filter.is_empty()
                || s.key.contains(&filter)
                || s.label.to_lowercase().contains(&filter)
                || s.description.to_lowercase().contains(&filter)
        })
        .collect();
    let (toggles, others): (Vec<&ParamSpec>, Vec<&ParamSpec>) = rows
        .into_iter()
        .partition(|s| matches!(s.kind, ParamKind::Bool { .. }));
    if !toggles.is_empty() {
        // As many to a line as fit (a wrapping layout would let the rows,
        // each a horizontal of its own, widen the panel).
        let width = ui.available_width();
        let font = egui::TextStyle::Body.resolve(ui.style());
        let extra = 14.0 + ui.spacing().icon_width + 3.0 * ui.spacing().item_spacing.x;
        let mut lines: Vec<Vec<&ParamSpec>> = Vec::new();
        let mut used = f32::INFINITY;
        for spec in toggles {
            let w = ui
                .painter()
                .layout_no_wrap(spec.label.to_string(), font.clone(), egui::Color32::WHITE)
                .size()
                .x
                + extra;
            if used + w > width {
                lines.push(Vec::new());
                used = 0.0;
            }
            used += w;
            lines.last_mut().expect("a line").push(spec);
        }
        for line in lines {
            ui.horizontal(|ui| {
                for spec in line {
                    row_ui(ui, spec, params, frames, None, &mut edits);
                }
            });
        }
        ui.separator();
    }
    for spec in others {
        let is_colour = matches!(spec.kind, ParamKind::Color { .. });
        let armed = eyedropper.as_deref_mut().filter(|_| is_colour);
        row_ui(ui, spec, params, frames, armed, &mut edits);
    }
    edits
}

/// The air emitters of the scene or preset: add, edit, remove.
pub fn emitters_ui(ui: &mut egui::Ui, emitters: &mut Vec<AirEmitter>, centre_hint: Vec3) -> bool {
    let mut changed = false;
    let mut remove = None;
    for (i, e) in emitters.iter_mut().enumerate() {
        ui.push_id(i, |ui| {
            ui.horizontal(|ui| {
                ui.label(format!("emitter {}", i + 1));
                if ui.small_button("remove").clicked() {
                    remove = Some(i);
                }
            });
            ui.horizontal(|ui| {
                ui.label("centre");
                // Each coordinate named by its own label (screen readers, kittest).
                for (axis, c) in [
                    ("x", &mut e.center.x),
                    ("y", &mut e.center.y),
                    ("z", &mut e.center.z),
                ] {
                    let name = ui.label(axis);
                    changed |= ui
                        .add(egui::DragValue::new(c).speed(0.005))
                        .labelled_by(name.id)
                        .changed();
                }
            });
            changed |= ui
                .add(
                    egui::Slider::new(&mut e.radius, 0.005..=1.0)
                        .text("radius")
                        .suffix(" m")
                        .logarithmic(true),
                )
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut e.rate, 0.0..=100.0).text("bubbles per second"))
                .changed();
            changed |= ui
                .add(
                    egui::Slider::new(&mut e.air, 0.05..=4.0)
                        .text("air per bubble")
                        .suffix(" V"),
                )
                .changed();
            ui.horizontal(|ui| {
                let from = ui.label("from");
                changed |= ui
                    .add(
                        egui::DragValue::new(&mut e.start)
                            .speed(0.05)
                            .range(0.0..=1.0e6)
                            .suffix(" s"),
                    )
                    .labelled_by(from.id)
                    .changed();
                let to = ui.label("to");
                let mut end = if e.end >= f32::MAX { 1.0e6 } else { e.end };
                if ui
                    .add(
                        egui::DragValue::new(&mut end)
                            .speed(0.05)
                            .range(0.0..=1.0e6)
                            .suffix(" s"),
                    )
                    .labelled_by(to.id)
                    .changed()
                {
                    e.end = if end >= 1.0e6 { f32::MAX } else { end };
                    changed = true;
                }
            });
            ui.separator();
        });
    }
    if let Some(i) = remove {
        emitters.remove(i);
        changed = true;
    }
    if ui
        .button("add an air emitter")
        .on_hover_text("A region that turns droplets into bubbles at a rate")
        .clicked()
    {
        emitters.push(AirEmitter {
            center: centre_hint,
            ..Default::default()
        });
        changed = true;
    }
    changed
}
