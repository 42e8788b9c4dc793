//! The keyframe widgets of a parameter's control: its key button (a
//! diamond, filled where a key is at this frame) and, under a keyed control, a
//! small curve of its value over the sequence with its keys as marks that
//! drag along the frames, and how it interpolates.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

use crate::params::{Interpolation, ParamKind, ParamSpec, ParamValue, Params, Track};
use crate::session::KeyEdit;

/// Where keys are: the current frame's number and the sequence's frame
/// numbers.
#[derive(Clone, Copy)]
pub struct KeyFrames<'a> {
    pub current: i64,
    pub numbers: &'a [i64],
}

impl KeyFrames<'_> {
    fn span(&self) -> (i64, i64) {
        match (self.numbers.first(), self.numbers.last()) {
            (Some(&a), Some(&b)) => (a, b.max(a + 1)),
            _ => (self.current, self.current + 1),
        }
    }
}

/// A diamond of half-size `r` about `centre`, filled or outlined.
pub(crate) fn key_mark(
    painter: &egui::Painter,
    centre: Pos2,
    r: f32,
    fill: Option<Color32>,
    stroke: Stroke,
) {
    let points = vec![
        centre + Vec2::new(0.0, -r),
        centre + Vec2::new(r, 0.0),
        centre + Vec2::new(0.0, r),
        centre + Vec2::new(-r, 0.0),
    ];
    painter.add(egui::Shape::convex_polygon(
        points,
        fill.unwrap_or(Color32::TRANSPARENT),
        stroke,
    ));
}

/// The key button of parameter `spec` (a diamond: filled where a key is at
/// the current frame, outlined where the parameter has keys elsewhere,
/// faint where it has none); a toggle of its key at the current frame when
/// clicked.
pub fn key_button(
    ui: &mut egui::Ui,
    spec: &ParamSpec,
    params: &Params,
    frames: KeyFrames<'_>,
) -> Option<KeyEdit> {
    let keyed = params.keys.is_keyed(spec.key);
    let here = params.keys.has_key(spec.key, frames.current);
    let tip = match (here, keyed) {
        (true, _) => "Remove the key at this frame (K over the control)",
        (false, true) => "Key this value at this frame (K over the control)",
        (false, false) => {
            "Key this parameter at this frame: then it changes over the shot (K over the control)"
        }
    };
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(14.0), Sense::click());
    response.widget_info(|| {
        egui::WidgetInfo::labeled(
            egui::accesskit::Role::Button,
            true,
            format!("key {}", spec.label),
        )
    });
    let visuals = ui.visuals();
    let colour = if keyed {
        visuals.selection.bg_fill
    } else if response.hovered() {
        visuals.strong_text_color()
    } else {
        visuals.weak_text_color()
    };
    key_mark(
        &ui.painter_at(rect.expand(1.0)),
        rect.center(),
        5.0,
        here.then_some(colour),
        Stroke::new(1.5, colour),
    );
    response
        .on_hover_text(tip)
        .clicked()
        .then_some(KeyEdit::Toggle(spec.key))
}

/// A value as up to three numbers for the curve (a colour as its
/// channels, a toggle or a choice as its index).
fn numbers_of(value: ParamValue) -> Vec<f32> {
    match value {
        ParamValue::Float(v) => vec![v],
        ParamValue::Int(v) => vec![v as f32],
        ParamValue::Bool(v) => vec![v as u8 as f32],
        ParamValue::Choice(i) => vec![i as f32],
        ParamValue::Color(c) => c.0[..3].iter().map(|&x| x as f32).collect(),
        ParamValue::Vec3(v) => v.to_vec(),
    }
}

/// The curve of a keyed parameter and its interpolation; the edits the
/// user made (a key dragged to another frame, the interpolation changed).
pub fn curve_ui(
    ui: &mut egui::Ui,
    spec: &ParamSpec,
    track: &Track,
    frames: KeyFrames<'_>,
) -> Vec<KeyEdit> {
    let mut edits = Vec::new();
    ui.horizontal(|ui| {
        let width = (ui.available_width() - 150.0).max(80.0);
        let (rect, _) = ui.allocate_exact_size(Vec2::new(width, 30.0), Sense::hover());
        let painter = ui.painter_at(rect.expand(4.0));
        let visuals = ui.visuals();
        painter.rect_filled(rect, 2.0, visuals.extreme_bg_color);
        let (a, b) = frames.span();
        let x_of = |n: f64| rect.left() + ((n - a as f64) / (b - a) as f64) as f32 * rect.width();
        let n_of = |x: f32| {
            (a as f64 + ((x - rect.left()) / rect.width()) as f64 * (b - a) as f64).round() as i64
        };
        // The values along the sequence, one sample per two points.
        let samples: Vec<(f32, Vec<f32>)> = (0..=(width / 2.0) as usize)
            .map(|i| {
                let x = rect.left() + 2.0 * i as f32;
                let n = n_of(x);
                let v = track
                    .value_at(n, &spec.kind)
                    .map(numbers_of)
                    .unwrap_or_default();
                (x, v)
            })
            .collect();
        let (lo, hi) = samples
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let (lo, hi) = if hi - lo > 1e-9 {
            (lo, hi)
        } else {
            (lo - 1.0, hi + 1.0)
        };
        let y_of = |v: f32| rect.bottom() - 4.0 - (v - lo) / (hi - lo) * (rect.height() - 8.0);
        let line = visuals.selection.bg_fill;
        if let ParamKind::Color { .. } = spec.kind {
            // A strip of the colours.
            for w in samples.windows(2) {
                if let [r, g, b] = w[0].1[..] {
                    let c = Color32::from_rgb(r as u8, g as u8, b as u8);
                    painter.rect_filled(
                        Rect::from_x_y_ranges(
                            w[0].0..=w[1].0,
                            rect.top() + 6.0..=rect.bottom() - 6.0,
                        ),
                        0.0,
                        c,
                    );
                }
            }
        } else {
            let channels = samples.first().map_or(0, |s| s.1.len());
            for c in 0..channels {
                let points: Vec<Pos2> = samples
                    .iter()
                    .filter_map(|(x, v)| v.get(c).map(|&v| Pos2::new(*x, y_of(v))))
                    .collect();
                painter.add(egui::Shape::line(points, Stroke::new(1.5, line)));
            }
        }
        // The current frame.
        let xc = x_of(frames.current as f64);
        painter.line_segment(
            [Pos2::new(xc, rect.top()), Pos2::new(xc, rect.bottom())],
            Stroke::new(1.0, visuals.weak_text_color()),
        );
        // The keys, each dragged along the frames between its neighbours.
        let keys: Vec<(i64, ParamValue)> = track.keys.iter().map(|(&n, &v)| (n, v)).collect();
        for (i, &(n, v)) in keys.iter().enumerate() {
            let y = match spec.kind {
                ParamKind::Color { .. } => rect.center().y,
                _ => numbers_of(v).first().map_or(rect.center().y, |&v| y_of(v)),
            };
            let centre = Pos2::new(x_of(n as f64), y);
            let hit = Rect::from_center_size(centre, Vec2::splat(12.0));
            let id = ui.make_persistent_id((spec.key, "key", i));
            let response = ui
                .interact(hit, id, Sense::drag())
                .on_hover_text(format!("key at frame {n}: {v}; drag along the frames"));
            response.widget_info(|| {
                egui::WidgetInfo::labeled(
                    egui::accesskit::Role::Button,
                    true,
                    format!("key of {} at frame {n}", spec.label),
                )
            });
            let active = response.hovered() || response.dragged();
            let r = if active { 6.0 } else { 4.5 };
            let fill = if n == frames.current {
                line
            } else {
                visuals.strong_text_color()
            };
            key_mark(
                &painter,
                centre,
                r,
                Some(fill),
                Stroke::new(1.0, visuals.extreme_bg_color),
            );
            if response.dragged()
                && let Some(pointer) = response.interact_pointer_pos()
            {
                let low = if i > 0 { keys[i - 1].0 + 1 } else { a };
                let high = keys.get(i + 1).map_or(b, |k| k.0 - 1);
                let to = n_of(pointer.x).clamp(low, high.max(low));
                if to != n {
                    edits.push(KeyEdit::Move {
                        key: spec.key,
                        from: n,
                        to,
                    });
                }
            }
        }
        let mut interpolation = track.interpolation;
        let label = ui.add(egui::Label::new(
            egui::RichText::new("interpolation").small().weak(),
        ));
        egui::ComboBox::from_id_salt((spec.key, "interpolation"))
            .selected_text(interpolation.name())
            .width(72.0)
            .show_ui(ui, |ui| {
                for i in Interpolation::ALL {
                    ui.selectable_value(&mut interpolation, i, i.name());
                }
            })
            .response
            .labelled_by(label.id)
            .on_hover_text("How the value goes from key to key");
        if interpolation != track.interpolation {
            edits.push(KeyEdit::Interpolation {
                key: spec.key,
                interpolation,
            });
        }
    });
    edits
}
